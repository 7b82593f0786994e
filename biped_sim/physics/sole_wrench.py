"""Ground reaction on a foot, as a 6-axis sole force/torque sensor would measure it.

Pure numpy; the simulator feeds it PyBullet's contact points. Convention: the wrench is the one the
ground exerts on the foot, expressed in the sole frame (origin at the sole centre, z up out of the
sole), torque taken about the sole origin. On flat ground under a standing robot Fz > 0.

The CoP of a sole and the ZMP of both (Kajita et al., Introduction to Humanoid Robotics, 2014,
ch. 3) are computed here once, for the `zmp_estimator` node (sole poses from the joint states)
and the in-process study (sole poses from the simulator) alike: in double support the ZMP is
the normal-force weighted mean of both CoPs, and a sole counts only above one threshold,
`CONTACT_THRESHOLD_N` (the shared parameter `contact_threshold_n`: the stance and the tracking
law's contacts use the same one, so a state has a ZMP exactly when it has a stance).
"""

from dataclasses import dataclass
from typing import Dict, Optional, Tuple

from biped_sim.model.transforms import rotation_from_quat
from biped_sim.physics.robot_state import RobotState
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


#: A sole counts as loaded above this normal force [N] (the default of `contact_threshold_n`).
CONTACT_THRESHOLD_N = 30.0
Pose = Tuple[np.ndarray, np.ndarray]     # (origin (3,), rotation (3, 3)) of a sole in a frame


def foot_cop_m(force_sole_n: np.ndarray, torque_sole_nm: np.ndarray,
               min_normal_force_n: float = CONTACT_THRESHOLD_N) -> Optional[np.ndarray]:
    """Return the CoP (x, y) [m] in the sole frame, or None at or below `min_normal_force_n`.

    The sensor origin lies on the sole (d = 0): p_x = -tau_y / f_z, p_y = tau_x / f_z.
    """
    fz = float(force_sole_n[2])
    if not fz > max(min_normal_force_n, 0.0) or not np.isfinite(fz):
        return None
    return np.array([-torque_sole_nm[1] / fz, torque_sole_nm[0] / fz])


@dataclass
class ZmpEstimate:
    """The ZMP of one instant (None where no sole is loaded)."""

    in_contact: Dict[str, bool]
    normal_force_n: Dict[str, float]
    zmp_m: Optional[np.ndarray]          # (3,) in the frame of `sole_poses`
    stance: Optional[str]                # the more loaded foot
    zmp_stance_m: Optional[np.ndarray]   # (2,) in the stance sole frame


def estimate_zmp(wrenches: Dict[str, Tuple[np.ndarray, np.ndarray]],
                 sole_poses: Dict[str, Pose],
                 min_normal_force_n: float = CONTACT_THRESHOLD_N) -> ZmpEstimate:
    """Combine the feet's CoPs into the ZMP, in the frame the sole poses are given in."""
    points, weights = {}, {}
    fz = {s: float(w[0][2]) for s, w in wrenches.items()}
    for side, (force, torque) in wrenches.items():
        cop = foot_cop_m(force, torque, min_normal_force_n)
        if cop is not None:
            origin, rot = sole_poses[side]
            points[side] = origin + rot @ np.array([cop[0], cop[1], 0.0])
            weights[side] = fz[side]
    contact = {s: s in points for s in wrenches}
    if not points:
        return ZmpEstimate(contact, fz, None, None, None)
    total = sum(weights.values())
    zmp = sum(weights[s] * points[s] for s in points) / total
    stance = max(weights, key=weights.get)
    origin, rot = sole_poses[stance]
    return ZmpEstimate(contact, fz, zmp, stance, (rot.T @ (zmp - origin))[:2])


def measured_zmp_world_m(state: RobotState,
                         min_normal_force_n: float = CONTACT_THRESHOLD_N) -> np.ndarray:
    """Return the ZMP (x, y) in world of a simulator state, NaN when no sole is loaded."""
    wrenches = {s: (w.force_n, w.torque_nm) for s, w in state.sole_wrenches.items()}
    poses = {s: (np.asarray(w.sole_position_world_m, float),
                 rotation_from_quat(w.sole_quat_world_xyzw))
             for s, w in state.sole_wrenches.items()}
    est = estimate_zmp(wrenches, poses, min_normal_force_n)
    return np.full(2, np.nan) if est.zmp_m is None else est.zmp_m[:2]
