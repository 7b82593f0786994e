"""Small rotation and vector helpers (quaternions are x, y, z, w as in ROS and PyBullet)."""

from typing import Sequence

import numpy as np


def rotation_from_quat(q_xyzw: Sequence[float]) -> np.ndarray:
    """Return the 3x3 rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in q_xyzw)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def quat_from_rotation(rot: np.ndarray) -> np.ndarray:
    """Return the unit quaternion (x, y, z, w), w >= 0, of a 3x3 rotation matrix."""
    m = np.asarray(rot, dtype=float)
    tr = np.trace(m)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = s / 4
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def pose_matrix(position: Sequence[float], q_xyzw: Sequence[float]) -> np.ndarray:
    """Return the 4x4 homogeneous transform of a position and quaternion."""
    t = np.eye(4)
    t[:3, :3] = rotation_from_quat(q_xyzw)
    t[:3, 3] = np.asarray(position, dtype=float)
    return t


def slope_rotation(sagittal_deg: float, frontal_deg: float) -> np.ndarray:
    """Return the rotation world <- ground plane of a plane rising along +x and +y.

    The plane rises by `sagittal_deg` along +x and by `frontal_deg` along +y.

    R = R_y(-sagittal) R_x(frontal): the plane's x axis climbs in the sagittal (x-z) plane, and its
    y axis climbs in the frontal (y-z) plane.
    """
    a, b = np.radians(sagittal_deg), np.radians(frontal_deg)
    r_y = np.array([[np.cos(a), 0, -np.sin(a)], [0, 1, 0], [np.sin(a), 0, np.cos(a)]])
    r_x = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return r_y @ r_x


def cross3(a: Sequence[float], b: Sequence[float]) -> np.ndarray:
    """Return the cross product a x b of two 3-vectors.

    The same arithmetic as `np.cross` (bit for bit), without its checks and axis handling for
    arbitrary shapes, which cost ten times the product in the controllers' per-period loops.
    """
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def clip_scalar(x: float, lo: float, hi: float) -> float:
    """Return float(np.clip(x, lo, hi)) for lo <= hi (a NaN or -0.0 x too), at a tenth the cost.

    Args:
        x: the value.
        lo: the lower bound.
        hi: the upper bound (>= lo).
    """
    x = float(x)
    return lo if x < lo else hi if x > hi else x
