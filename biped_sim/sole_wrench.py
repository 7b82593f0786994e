"""Ground reaction on a foot, as a 6-axis sole force/torque sensor would measure it.

Pure numpy; the simulator feeds it PyBullet's contact points. Convention: the wrench is the one the
ground exerts on the foot, expressed in the sole frame (origin at the sole centre, z up out of the
sole), torque taken about the sole origin. On flat ground under a standing robot Fz > 0.
"""

from typing import Tuple

from biped_sim.robot_state import RobotState
from biped_sim.transforms import rotation_from_quat
import numpy as np


def contact_wrench_in_sole(points_world_m: np.ndarray, forces_world_n: np.ndarray,
                           sole_origin_world_m: np.ndarray,
                           sole_rotation_world: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Sum point contact forces into one wrench at the sole origin, in sole axes.

    Args:
        points_world_m: (N, 3) contact positions in world [m].
        forces_world_n: (N, 3) force of the ground on the foot at each point, world axes [N].
        sole_origin_world_m: (3,) sole frame origin in world [m].
        sole_rotation_world: (3, 3) rotation world <- sole.

    Returns:
        (force_sole_n, torque_sole_nm): each (3,), in sole axes.
    """
    pts = np.asarray(points_world_m, dtype=float).reshape(-1, 3)
    f = np.asarray(forces_world_n, dtype=float).reshape(-1, 3)
    if pts.shape[0] == 0:
        return np.zeros(3), np.zeros(3)
    lever = pts - np.asarray(sole_origin_world_m, dtype=float)
    force_w = f.sum(axis=0)
    # Sum of lever x force, written out: np.cross costs more than the physics for 4 points.
    lx, ly, lz = lever.T
    fx, fy, fz = f.T
    torque_w = np.array([(ly * fz - lz * fy).sum(), (lz * fx - lx * fz).sum(),
                         (lx * fy - ly * fx).sum()])
    rot_t = np.asarray(sole_rotation_world, dtype=float).T
    return rot_t @ force_w, rot_t @ torque_w


def cop_in_sole(force_sole_n: np.ndarray, torque_sole_nm: np.ndarray,
                min_normal_force_n: float = 1e-6) -> np.ndarray:
    """Centre of pressure (x, y) [m] in the sole frame, or NaNs below `min_normal_force_n`.

    The sensor origin lies in the sole plane, so p_x = -tau_y / f_z and p_y = tau_x / f_z
    (Kajita et al., Introduction to Humanoid Robotics, 2014, ch. 3, with sensor height d = 0).
    """
    fz = float(force_sole_n[2])
    if not fz > min_normal_force_n:
        return np.array([np.nan, np.nan])
    return np.array([-torque_sole_nm[1] / fz, torque_sole_nm[0] / fz])


def measured_zmp_world_m(state: RobotState, min_fz_n: float = 20.0) -> np.ndarray:
    """Return the ZMP (x, y) in world from both sole wrenches, NaN when no sole is loaded."""
    num, fz_sum = np.zeros(3), 0.0
    for w in state.sole_wrenches.values():
        fz = w.force_n[2]
        if fz > min_fz_n:
            cop = np.array([-w.torque_nm[1] / fz, w.torque_nm[0] / fz, 0.0])
            rot = rotation_from_quat(w.sole_quat_world_xyzw)
            num += fz * (w.sole_position_world_m + rot @ cop)
            fz_sum += fz
    return num[:2] / fz_sum if fz_sum > 0 else np.full(2, np.nan)
