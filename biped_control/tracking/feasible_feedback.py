"""The tracking law's ZMP-feasible feedback: eq. 2's PD limited to what the soles can take.

Our addition (docs/design.md). The stance-foot model assumes the sole stays flat, but its ground
reaction can only act inside the sole. In single support, when the model ZMP of the full law
leaves the sole shrunk by the margin, or P1 passes the effort limits, the feedback acceleration
Kp (q0 - q) + Kv (q0_dot - q_dot) is replaced by the nearest one (least squares over the 18
joints) whose model ZMP is inside, whose model sole carries at least `MIN_NORMAL_FORCE_N` and
whose P1 is within the effort limits (`zmp_feasible.feasible_correction`; torques and sole
wrench are affine in the accelerations, `robot_model.stance_affine_dynamics`). It gives up only
the directions the sole and the motors cannot take, so a bent swing knee is still corrected;
the floor keeps a solution where the nominal's own accelerations would lift the sole, and the
limits keep the torques the motors give consistent with the model's CoP (P1 only: the mux clips
P1 + P2). Where the limits cannot hold the sole they are dropped (`unlimited`). Method 'scale'
scales the whole feedback by the largest factor in [0, 1] instead
(`zmp_feasible.feasible_fraction`), also the fallback if no feasible correction exists. When
feasible, this is eq. 2 unchanged; without it a 0.25 deg error at the stance knee demands an
ankle torque that tips the foot (README).

In double support the feedback is projected the same way for the total wrench about the share
point (without the effort limits: the shares depend on the ZMP, so the torques are not affine
in the accelerations; and always by projection, 'scale' is single support's only).

Pure numpy + Pinocchio, no ROS.
"""

from dataclasses import dataclass
from typing import Optional

from biped_control.dynamics import double_support as ds
from biped_control.dynamics import robot_model as dyn
from biped_control.dynamics.zmp_feasible import cop_inside, feasible_correction, feasible_fraction
from biped_sim.physics.sole_wrench import CONTACT_THRESHOLD_N
import numpy as np

METHODS = ('project', 'scale')
#: The least normal force [N] the ZMP-feasible correction leaves the model's sole (or soles):
#: the default load above which a sole counts as loaded (fixed: it does not follow the nodes'
#: `contact_threshold_n` parameter).
MIN_NORMAL_FORCE_N = CONTACT_THRESHOLD_N


@dataclass(frozen=True)
class LimitedFeedback:
    """The torques of one period and whether the feedback was limited to get them."""

    tau_nm: Optional[np.ndarray]     # None: eq. 2's torques, as the caller has them
    #: The limit was active: the model CoP left the sole or P1 passed the effort limits.
    limited: bool = False
    unlimited: bool = False          # ... and the effort limits could not hold the sole
    #: Double support: the soles' wrenches the torques hold them with (None: not computed).
    wrenches: Optional[dict] = None


#: Eq. 2 as it is (no limit active).
NOT_LIMITED = LimitedFeedback(None)


def single_support(rm: dyn.RobotModel, data, q: np.ndarray, v: np.ndarray,
                   qdd_nominal: np.ndarray, feedback: np.ndarray, full: dyn.StanceDynamics,
                   stance: str, sole_half_m, effort_nm: np.ndarray,
                   method: str = 'project') -> LimitedFeedback:
    """Return single-support torques with the feedback limited to keep the model ZMP inside.

    Args:
        rm: the robot model.
        data: its Pinocchio data.
        q: Pinocchio configuration of the measured state.
        v: its velocity.
        qdd_nominal: (18,) the reference's joint accelerations [rad/s^2].
        feedback: (18,) eq. 2's feedback acceleration [rad/s^2].
        full: the stance-foot model's inverse dynamics of eq. 2 as it is.
        stance: the stance foot ('left' or 'right').
        sole_half_m: (half length, half width) [m] the model ZMP must stay within.
        effort_nm: (18,) the motors' effort limits [N m].
        method: 'project' (the nearest feasible feedback) or 'scale' (eq. 2's, scaled).

    Returns:
        The torques (18,) [N m] and whether the limit was active (and the effort limits were
        dropped) to get them.
    """
    w_full = np.concatenate([full.force_sole_n, full.torque_sole_nm])
    inside = cop_inside(w_full, *sole_half_m)
    within = np.all(np.abs(full.tau_nm) <= effort_nm)
    if inside and (within or method != 'project'):
        return LimitedFeedback(full.tau_nm)
    if method == 'project':
        h_s, nle_s, w_jac, w0 = dyn.stance_affine_dynamics(rm, data, q, v, stance)
        w_ff = w_jac @ qdd_nominal + w0
        tau_ff = h_s @ qdd_nominal + nle_s
        a = feasible_correction(w_ff, w_jac, feedback, *sole_half_m, MIN_NORMAL_FORCE_N,
                                (tau_ff, h_s, effort_nm))
        unlimited = a is None
        if unlimited:
            if inside:                  # only the limits were passed: the mux clips
                return LimitedFeedback(full.tau_nm, True, True)
            a = feasible_correction(w_ff, w_jac, feedback, *sole_half_m, MIN_NORMAL_FORCE_N)
        if a is not None:
            return LimitedFeedback(tau_ff + h_s @ a, True, unlimited)
    ff = dyn.stance_inverse_dynamics(rm, data, q, v, qdd_nominal, stance)
    a = feasible_fraction(np.concatenate([ff.force_sole_n, ff.torque_sole_nm]), w_full,
                          *sole_half_m)
    return LimitedFeedback(ff.tau_nm + a * (full.tau_nm - ff.tau_nm), True,
                           method == 'project')


def double_support(rm: dyn.RobotModel, data, q: np.ndarray, v: np.ndarray,
                   qdd_nominal: np.ndarray, feedback: np.ndarray, share_point: np.ndarray,
                   base_from: str, tau_full: np.ndarray, sole_half_m) -> LimitedFeedback:
    """Return double-support torques with the feedback projected so both CoPs stay on.

    For the full law's total wrench whose CoP about the share point is outside the sole. The
    shares' CoPs are the sole centres plus that common offset (`dynamics.double_support`):
    keeping it inside one sole (less the margin) keeps both.

    Args:
        rm: the robot model.
        data: its Pinocchio data.
        q: Pinocchio configuration of the measured state.
        v: its velocity.
        qdd_nominal: (18,) the reference's joint accelerations [rad/s^2].
        feedback: (18,) eq. 2's feedback acceleration [rad/s^2].
        share_point: the point the ground reaction is shared about [m, world].
        base_from: the foot the model's base is computed from ('left' or 'right').
        tau_full: (18,) eq. 2's double-support torques [N m].
        sole_half_m: (half length, half width) [m] the common CoP offset must stay within.

    Returns:
        The projected torques, limited; `tau_full`, not limited, without a feasible correction.
    """
    w_jac, w0 = ds.wrench_map(rm, data, q, v, base_from, share_point)
    a = feasible_correction(w_jac @ qdd_nominal + w0, w_jac, feedback, *sole_half_m,
                            MIN_NORMAL_FORCE_N)
    if a is None:
        return LimitedFeedback(tau_full)
    tau, wrenches = ds.inverse_dynamics(rm, data, q, v, qdd_nominal + a, share_point,
                                        base_from=base_from)
    return LimitedFeedback(tau, True, wrenches=wrenches)
