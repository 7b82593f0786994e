"""The measured ZMP of one state: the zmp_estimator node's step, also the study's.

The sole poses come from the kinematics (Pinocchio, the base pose and the joint angles of the
state), the CoPs and their weighted mean from
`biped_sim.physics.sole_wrench.estimate_zmp`. The node
calls `ZmpEstimator.estimate` with the values of its messages, the in-process study with the
simulator's state (`estimate_state`): the same floats in, the same ZMP out.
"""

from typing import Dict, Sequence, Tuple

from biped_control.dynamics import robot_model as dyn
from biped_sim.physics.robot_state import RobotState
from biped_sim.physics.sole_wrench import CONTACT_THRESHOLD_N, estimate_zmp, Pose, ZmpEstimate
import numpy as np

Wrench = Tuple[np.ndarray, np.ndarray]     # (force (3,), torque (3,)) in the sole frame


class ZmpEstimator:
    """Sole poses from the kinematics, then the ZMP of both soles' wrenches (no ROS)."""

    def __init__(self, contact_threshold_n: float = CONTACT_THRESHOLD_N):
        """Keep a Pinocchio model and its data; a sole counts above `contact_threshold_n`."""
        self.rm = dyn.RobotModel()
        self.data = self.rm.new_data()
        self.contact_threshold_n = contact_threshold_n

    def sole_poses(self, base_position_world_m: Sequence[float],
                   base_quat_world_xyzw: Sequence[float],
                   q_joints_rad: Sequence[float]) -> Dict[str, Pose]:
        """Return each sole's (origin (3,), rotation (3, 3)) in world."""
        quat = np.asarray(base_quat_world_xyzw, float)
        q = dyn.configuration(base_position_world_m, quat / np.linalg.norm(quat), q_joints_rad)
        return {side: (sole.translation, sole.rotation)
                for side, sole in dyn.sole_placements(self.rm, self.data, q).items()}

    def estimate(self, base_position_world_m: Sequence[float],
                 base_quat_world_xyzw: Sequence[float], q_joints_rad: Sequence[float],
                 wrenches: Dict[str, Wrench]) -> ZmpEstimate:
        """Return the ZMP in world of the sole wrenches (ground on foot, sole frames)."""
        poses = self.sole_poses(base_position_world_m, base_quat_world_xyzw, q_joints_rad)
        return estimate_zmp(wrenches, poses, self.contact_threshold_n)

    def estimate_state(self, state: RobotState) -> ZmpEstimate:
        """Return `estimate` for a simulator state (what its messages carry)."""
        wrenches = {s: (np.asarray(w.force_n, float), np.asarray(w.torque_nm, float))
                    for s, w in state.sole_wrenches.items()}
        return self.estimate(state.base_position_world_m, state.base_quat_world_xyzw,
                             state.q_rad, wrenches)


def zmp_xy_or_nan(estimate: ZmpEstimate) -> np.ndarray:
    """Return the estimate's ZMP (x, y) [m], NaN where no sole is loaded."""
    return np.full(2, np.nan) if estimate.zmp_m is None else np.asarray(estimate.zmp_m[:2])
