"""Plain data records that the simulator core returns (no ROS types)."""

from dataclasses import dataclass
from typing import Dict

import numpy as np


@dataclass
class SoleWrench:
    """Ground reaction on one foot at the sole centre, in sole axes, plus the sole's pose."""

    force_n: np.ndarray
    torque_nm: np.ndarray
    sole_position_world_m: np.ndarray
    sole_quat_world_xyzw: np.ndarray


@dataclass
class RobotState:
    """Everything the simulator publishes for one instant `t_s` [s of sim time]."""

    t_s: float
    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    tau_applied_nm: np.ndarray
    base_position_world_m: np.ndarray
    base_quat_world_xyzw: np.ndarray
    base_linear_velocity_world_m_s: np.ndarray
    base_angular_velocity_world_rad_s: np.ndarray
    trunk_quat_world_xyzw: np.ndarray
    trunk_angular_velocity_trunk_rad_s: np.ndarray
    trunk_specific_force_trunk_m_s2: np.ndarray
    sole_wrenches: Dict[str, SoleWrench]
    fallen: bool
