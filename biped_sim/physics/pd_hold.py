"""A joint-space PD law that holds a pose: the simulator's known load in tests, demo and bench.

Not part of the walking stack. Gains: legs and waist Kp = 1500 N m/rad, Kd = 10 N m s/rad; arms
200 and 5 (the light feet and forearms stay stable at a 2 ms control period with these).
"""

import numpy as np

KP_NM_PER_RAD = np.array([1500.0] * 14 + [200.0] * 4)
KD_NM_S_PER_RAD = np.array([10.0] * 14 + [5.0] * 4)


def pd_hold_torque(q_ref_rad: np.ndarray, q_rad: np.ndarray, qd_rad_s: np.ndarray) -> np.ndarray:
    """Return tau = Kp (q_ref - q) - Kd qd [N m], all arrays in `JOINT_NAMES` order."""
    return KP_NM_PER_RAD * (q_ref_rad - q_rad) - KD_NM_S_PER_RAD * qd_rad_s
