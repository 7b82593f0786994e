"""Posture compensation: a ground-moment command held as a pelvis shift, and the torque to hold it.

In the paper's additive structure the tracking loop's PD feedback pulls the joints back to the
nominal against any steady compensation torque (bench/compensator_authority.py). Here the
compensation acts on the posture instead, as the damping (admittance) controls of walking
stabilizers do (Kajita et al., "Biped walking stabilization based on linear inverted pendulum
tracking", IROS 2010; Caron et al., "Stair climbing stabilization of the HRP-4 humanoid robot
using whole-body admittance control", ICRA 2019):

1. The moment command M = (M_x, M_y) [N m] (the ground-moment change the compensator asks for,
   about the world x and y axes), low-passed in two stages over `command_filter_s` (a step in
   M would be a step in ds/dt, an infinite dq0_ddot, and the measured ZMP answers a shift's
   acceleration at once, p = c - c_ddot z / g, so an unfiltered loop rings), drives a
   horizontal pelvis shift s = (s_x, s_y) [m, pelvis axes] through a first-order damping law
   with a leak,

       ds/dt = (-M_y, M_x) / D - s / T,

   so that a constant command settles at s = T (-M_y, M_x) / D: moving the centre of mass by s
   changes gravity's moment about a ground point by m g (s_y, -s_x), the sign of M.
2. The shift becomes reference offsets dq0 of the leg joints by the legs' inverse kinematics:
   each sole stays where the nominal puts it relative to the ground while the pelvis translates
   by s with its orientation unchanged. Both legs move together, so in double support the
   offsets are consistent with the closed chain (equal offsets of single joints fight each
   other through it).
3. P2 is what eq. 2 of the tracking loop needs so that it converges to q0 + dq0 instead of
   q0: the tracking law's torque for the offset reference less P1 (`hold_torque_nm`). In
   single support, with the ZMP-feasible limit inactive, that is
   H_s(q) (Kp dq0 + Kv dq0_dot + dq0_ddot) (H_s the stance-foot model's joint-space inertia);
   in double support the closed-chain model of P1 applies, so the extra torque does not load
   the other foot with a wrench it cannot take, and under the limit the feedback stays
   projected into the sole for the offset reference too.
4. Anti-windup (`anti_windup`, conditional integration): while the tracking law, in single
   support, cannot follow the offset reference as eq. 2 would (its ZMP-feasible limit is
   active: the sole's CoP or a motor is at its limit), the command is held out of the shift
   (zero into the filter; the leak goes on). The measured ZMP then sits at the sole's edge,
   its error no longer says what moment the sole could still give, and a shift that kept
   integrating it asked the limited feedback for more than it had: held-out half-steps then
   fell in the steps after the window (bench/heldout_full_walk.py,
   docs/posture_compensation.md). In double support the shift moves the load between the
   feet, with the limit active where a frontal slope's lean needs it (5 deg frontal needs
   8 cm before the first step and falls if it is held there): it integrates.

Limits: |s| <= `shift_limit_m` per axis; every |dq0| <= `joint_offset_limit_deg` and
q0 + dq0 inside the URDF joint limits less `joint_limit_margin_deg`: where the legs' offsets
would pass a limit, the shift (the law's state) is scaled down until none does, so the offsets
stay consistent and the state does not wind up. |P2| <= each joint's effort limit, and the mux
clips P1 + P2 to the same limits.

Pure numpy + Pinocchio, no ROS.
"""

from dataclasses import dataclass
from typing import Dict, NamedTuple, Optional, Tuple

from biped_control.dynamics import robot_model as dyn
from biped_control.tracking.computed_torque import TrackingController
from biped_sim.model import description as desc
import numpy as np
import pinocchio as pin

#: Damping of the legs' inverse kinematics (damped least squares) [m].
IK_DAMPING = 1e-3
#: Joints of each leg, in `JOINT_NAMES` order (the inverse kinematics' unknowns).
LEG_INDICES = {side: np.array([desc.JOINT_NAMES.index(f'{p}_{j}') for j in desc.LEG_JOINTS])
               for side, p in (('left', 'l'), ('right', 'r'))}


@dataclass(frozen=True)
class PostureParams:
    """The damping law and its limits (the garic_compensator node's `posture_*` parameters)."""

    damping_n_s: float = 1000.0            # D: N m of (small) command per m/s of pelvis shift
    time_constant_s: float = 4.0           # T: the leak back to the nominal posture
    shift_limit_m: float = 0.12            # |s| per axis
    joint_offset_limit_deg: float = 15.0   # |dq0| per joint
    joint_limit_margin_deg: float = 2.0    # q0 + dq0 stays this far inside the URDF limits
    command_filter_s: float = 0.4          # low-pass of the moment command (two stages)
    damping_knee_nm: float = 3.0           # M_k: the damping falls as D / (1 + |M| / M_k)
    anti_windup: bool = True               # hold the command while tracking cannot follow

    def __post_init__(self):
        """Reject values the law cannot run with."""
        for name in ('damping_n_s', 'time_constant_s', 'shift_limit_m',
                     'joint_offset_limit_deg', 'command_filter_s'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be a positive finite number, not {value!r}')
        if not self.damping_knee_nm > 0.0:      # inf: the linear law, D for every command
            raise ValueError(f'damping_knee_nm must be > 0, not {self.damping_knee_nm!r}')


@dataclass
class PostureOffset:
    """The reference offsets of one control period (all 18 joints, zero off the legs)."""

    shift_m: np.ndarray          # (2,) pelvis shift, pelvis x and y
    dq_rad: np.ndarray           # (18,) dq0
    dqd_rad_s: np.ndarray        # (18,) its rate
    dqdd_rad_s2: np.ndarray      # (18,) its acceleration
    limited: bool                # the shift was scaled down by a limit this period
    held: bool = False           # the command was held out of the shift (anti-windup)


def effective_moment_nm(moment_nm: np.ndarray, params: PostureParams) -> np.ndarray:
    """Return M (1 + |M| / M_k) per axis [N m]: the command as the damping law divides it by D.

    Dividing this by D is dividing M by the command-dependent damping D / (1 + |M| / M_k).
    """
    m = np.asarray(moment_nm, float)
    return m * (1.0 + np.abs(m) / params.damping_knee_nm)


def effective_moment_slope(moment_nm: np.ndarray, params: PostureParams) -> np.ndarray:
    """Return d/dM of `effective_moment_nm` per axis, 1 + 2 |M| / M_k."""
    return 1.0 + 2.0 * np.abs(np.asarray(moment_nm, float)) / params.damping_knee_nm


def shift_rate_m_s(moment_nm: np.ndarray, shift_m: np.ndarray,
                   params: PostureParams) -> np.ndarray:
    """Return ds/dt [m/s] of the damping law for a moment command (M_x, M_y) [N m]."""
    m = effective_moment_nm(moment_nm, params)
    return (np.array([-m[1], m[0]]) / params.damping_n_s
            - np.asarray(shift_m) / params.time_constant_s)


def steady_shift_m(moment_nm: np.ndarray, params: PostureParams) -> np.ndarray:
    """Return the shift [m] the law settles at under a constant moment command [N m]."""
    m = effective_moment_nm(moment_nm, params)
    return params.time_constant_s * np.array([-m[1], m[0]]) / params.damping_n_s


class PostureCompensation:
    """The damping law's state, the legs' inverse kinematics and the holding torque."""

    def __init__(self, params: PostureParams = PostureParams(), control_period_s: float = 0.002):
        """Keep the law's parameters and the period [s] it is stepped with."""
        self.params = params
        self.dt = float(control_period_s)
        self.rm = dyn.RobotModel()
        self.data = self.rm.new_data()
        lower, upper = desc.position_limits_rad()
        margin = np.radians(params.joint_limit_margin_deg)
        self._offset_limit_rad = np.radians(params.joint_offset_limit_deg)
        self._lower, self._upper = np.asarray(lower) + margin, np.asarray(upper) - margin
        self.reset()

    def reset(self) -> None:
        """Return to the nominal posture (a new trial)."""
        self.shift_m = np.zeros(2)
        self.moment_nm = np.zeros(2)          # the filtered command
        self._stage1 = np.zeros(2)
        self._lmap: Optional[np.ndarray] = None
        self._dq: Optional[np.ndarray] = None
        self._dqd = np.zeros(desc.NUM_JOINTS)

    def last_offset(self):
        """Return (dq0, dq0_dot) of the last period (zeros before the first)."""
        if self._dq is None:
            return np.zeros(desc.NUM_JOINTS), np.zeros(desc.NUM_JOINTS)
        return self._dq, self._dqd

    def shift_map(self, q0_rad: np.ndarray) -> np.ndarray:
        """Return L (18 x 2): dq0 = L s keeps both soles in place while the pelvis moves by s.

        Linearised at the nominal joint angles `q0_rad`: per leg, J dq = (-s, 0) with J the
        sole's 6-D Jacobian relative to the pelvis (pelvis axes), solved by damped least
        squares (`IK_DAMPING`; the same as J^-1 s to 1e-5 with the knees bent, bounded with
        them straight).
        """
        model, data = self.rm.model, self.data
        q = dyn.configuration(np.zeros(3), [0.0, 0.0, 0.0, 1.0], q0_rad)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        out = np.zeros((desc.NUM_JOINTS, 2))
        for side, idx in LEG_INDICES.items():
            jac = pin.getFrameJacobian(model, data, self.rm.sole_frame[side], dyn.LWA)
            jac_leg = jac[:, dyn.BASE_DOF + idx]
            rhs = np.zeros((6, 2))
            rhs[0, 0] = rhs[1, 1] = -1.0
            # Damped least squares: a stretched knee makes the leg's Jacobian singular.
            out[idx] = jac_leg.T @ np.linalg.solve(
                jac_leg @ jac_leg.T + IK_DAMPING ** 2 * np.eye(6), rhs)
        return out

    def step(self, moment_nm: np.ndarray, q0_rad: np.ndarray,
             tracking_saturated: bool = False) -> PostureOffset:
        """Advance the damping law one period under `moment_nm` and return the offsets.

        `tracking_saturated`: the tracking law could not follow the last period's offset
        reference (`PostureHold.saturated`); with `anti_windup` the command is then held out
        (point 4 of the module's description). The command passes two first-order stages of
        `command_filter_s` / 2 each, so that the shift's acceleration is continuous; the
        offsets' rate and acceleration are those of dq0 = L(q0) s: L s_dot + L_dot s and
        L s_ddot + 2 L_dot s_dot (the L_ddot s term, a second difference of the kinematics, is
        left out).
        """
        p = self.params
        held = bool(tracking_saturated and p.anti_windup)
        moment = np.zeros(2) if held else np.where(np.isfinite(moment_nm), moment_nm, 0.0)
        alpha = self.dt / (0.5 * p.command_filter_s + self.dt)
        stage1 = self._stage1 + alpha * (moment - self._stage1)
        filtered = self.moment_nm + alpha * (stage1 - self.moment_nm)
        filtered_rate = (filtered - self.moment_nm) / self.dt
        self._stage1, self.moment_nm = stage1, filtered
        rate = shift_rate_m_s(filtered, self.shift_m, p)
        shift = np.clip(self.shift_m + self.dt * rate, -p.shift_limit_m, p.shift_limit_m)
        q0 = np.asarray(q0_rad, float)
        lmap = self.shift_map(q0)
        scale = self._limit_scale(q0, lmap @ shift)
        limited = scale < 1.0
        if limited:
            shift = shift * scale
        rate = (shift - self.shift_m) / self.dt
        m_rate = effective_moment_slope(filtered, p) * filtered_rate
        accel = np.array([-m_rate[1], m_rate[0]]) / p.damping_n_s - rate / p.time_constant_s
        if limited:
            accel = np.zeros(2)
        lmap_rate = np.zeros_like(lmap) if self._lmap is None else (lmap - self._lmap) / self.dt
        self.shift_m, self._lmap = shift, lmap
        dq = lmap @ shift
        dqd = lmap @ rate + lmap_rate @ shift
        dqdd = lmap @ accel + 2.0 * lmap_rate @ rate
        self._dq, self._dqd = dq, dqd
        return PostureOffset(shift.copy(), dq, dqd, dqdd, limited, held)

    def _limit_scale(self, q0: np.ndarray, dq: np.ndarray) -> float:
        """Return the largest factor in [0, 1] that keeps every offset within its limits."""
        scale = 1.0
        big = np.abs(dq) > self._offset_limit_rad
        if np.any(big):
            scale = min(scale, float(np.min(self._offset_limit_rad / np.abs(dq[big]))))
        for room, side in ((self._upper - q0, dq > 0), (q0 - self._lower, dq < 0)):
            if np.any(side):
                scale = min(scale, float(np.min(np.maximum(room[side], 0.0)
                                                / np.abs(dq[side]))))
        return max(0.0, scale)

    def model_hold_torque_nm(self, offset: PostureOffset, q_rad: np.ndarray, stance: str,
                             kp: float, kv: float) -> np.ndarray:
        """Return H_s(q) (Kp dq0 + Kv dq0_dot + dq0_ddot) (18,) [N m], single support on `stance`.

        `kp` [1/s^2] and `kv` [1/s] are the tracking loop's gains.

        What eq. 2 adds for the offset reference when its ZMP-feasible limit is inactive; the
        compensator uses `hold_torque_nm`, which also holds in double support and under the
        limit, and equals this there (a test checks it).
        """
        q = dyn.configuration(np.zeros(3), [0.0, 0.0, 0.0, 1.0], q_rad)
        h_s, _ = dyn.stance_mass_matrix(self.rm, self.data, q, np.zeros(self.rm.model.nv),
                                        stance)
        return h_s @ (kp * offset.dq_rad + kv * offset.dqd_rad_s + offset.dqdd_rad_s2)


class PostureHold(NamedTuple):
    """P2 that holds the offsets, and whether the tracking law could follow them as eq. 2 does."""

    tau_nm: np.ndarray           # (18,) P2 [N m]
    saturated: bool              # single support with the law's ZMP-feasible limit active


def hold_torque_nm(controller: TrackingController, offset: PostureOffset, t_s: float,
                   q_rad: np.ndarray, qd_rad_s: np.ndarray, trunk_quat_world_xyzw: np.ndarray,
                   in_contact: Dict[str, bool], p1_nm: np.ndarray,
                   trunk_angular_velocity_trunk_rad_s: Optional[np.ndarray] = None,
                   recovery_offset: Optional[Tuple[np.ndarray, np.ndarray]] = None
                   ) -> PostureHold:
    """Return P2 (18,) [N m], eq. 2's torque for q0 + dq0 less P1 for q0, and the saturation.

    `controller` is a copy of the tracking loop's core (same nominal, gains and limits) and
    `p1_nm` the P1 it computed for this state, so P1 + P2 is exactly the tracking law for the
    offset reference: in single support with the limit inactive that is
    H_s (Kp dq0 + Kv dq0_dot + dq0_ddot); in double support the closed chain's share of the
    ground reaction, and under the limit the feedback projected for the offset reference.
    Non-finite entries are zero; |P2| is within each joint's effort limit. `saturated`: the
    copy's ZMP-feasible limit was active for the offset reference in single support. The
    gyro's reading `trunk_angular_velocity_trunk_rad_s` and the step recovery's
    `recovery_offset` go to the copy as to the loop (its recovery decides as the loop's).
    """
    out = controller.torque(t_s, q_rad, qd_rad_s, trunk_quat_world_xyzw, in_contact,
                            (offset.dq_rad, offset.dqd_rad_s, offset.dqdd_rad_s2),
                            trunk_angular_velocity_trunk_rad_s, recovery_offset)
    tau = out.tau_nm - np.asarray(p1_nm, float)
    tau = np.where(np.isfinite(tau), tau, 0.0)
    effort = np.asarray(desc.effort_limits_nm())
    saturated = out.feedback_limited and out.support in ('left', 'right')
    return PostureHold(np.clip(tau, -effort, effort), saturated)
