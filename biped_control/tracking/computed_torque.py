"""Trajectory tracking by computed torque in joint space (the paper's P1, its eq. 2).

    P1 = H(q) [q0_ddot + Kp (q0 - q) + Kv (q0_dot - q_dot)] + h(q, q_dot)

with H and h those of the stance-foot model (`dynamics.stance_inverse_dynamics`): the stance sole
is the base link. The error sign is the one that makes each decoupled joint
e_ddot + Kv e_dot + Kp e = 0 stable (the paper writes it with q - q0 inside negative gains).

State as on a real robot: joint angles and rates from the encoders, the base orientation from the
trunk IMU through the waist joints, the base twist from the stance-sole constraint (the stance foot
does not move), its rotation from the IMU's gyro where the stance sole's kinematics disagree with
it (`dynamics/base_velocity.py`). The base position does not enter the dynamics.

ZMP-feasible feedback (our addition, `zmp_margin_m`; `feasible_feedback.py`, docs/design.md):
where eq. 2's model ZMP would leave the sole (or, in single support, P1 would pass the effort
limits), its feedback is replaced by the nearest one the soles and motors can take; the output
says so (`feedback_limited`).

Support: the nominal schedule says which foot stands. A stance foot that is not loaded (a late
touchdown, or a foot lifted early) hands over to the loaded one. A planned double support whose
landing sole is unloaded and still more than `landing_clearance_m` above the other sole's plane
(kinematics) stays single support on the loaded foot: sharing the reaction with a foot in the
air would push it down and lift the loaded one. In double support the ground reaction is shared
between the feet as `double_support_share` says (`double_support_law`), the feedback projected
as in single support (without the effort limits), with its own gains if configured.
"""

from dataclasses import dataclass
from typing import Dict, Optional, Tuple

from biped_control.dynamics import robot_model as dyn
from biped_control.dynamics.base_velocity import base_velocity
from biped_control.gait import footsteps as fs
from biped_control.gait.nominal import NominalGait
from biped_control.gait.step_recovery import RecoveryParams, StepRecovery
from biped_control.tracking import double_support_law, feasible_feedback
from biped_control.tracking.gains import TrackingGains
from biped_control.tracking.reference import Reference, reference_at
from biped_sim.model import description as desc
from biped_sim.model.transforms import quat_from_rotation
import numpy as np
import pinocchio as pin


ZMP_FEASIBLE_METHODS = feasible_feedback.METHODS


@dataclass
class TrackingOutput:
    """Torques and what they were computed with."""

    tau_nm: np.ndarray
    support: str                 # 'left', 'right', 'double' or 'none'
    reference: Reference
    #: The ZMP-feasible limit was active: the model CoP left the sole or, in single support, P1
    #: passed the effort limits (eq. 2 goes out unchanged only where no motion within the limits
    #: holds the sole and the CoP was inside).
    feedback_limited: bool = False


class TrackingController:
    """Computed-torque tracking of a nominal gait; pure math on arrays (no ROS)."""

    def __init__(self, gait: NominalGait, gains: TrackingGains = TrackingGains(),
                 zmp_margin_m: Optional[float] = 0.01,
                 landing_clearance_m: Optional[float] = 0.01,
                 zmp_feasible_method: str = 'project',
                 double_support_share: str = double_support_law.DEFAULT_SHARE,
                 recovery: Optional[RecoveryParams] = None,
                 double_support_min_load_n: float = double_support_law.DEFAULT_MIN_LOAD_N):
        """Keep the nominal and build the Pinocchio model.

        `zmp_margin_m`: the ZMP-feasible feedback keeps the model ZMP this far inside the sole
        edges; None applies eq. 2 as it is. `landing_clearance_m`: an unloaded landing sole
        higher than this above the loaded sole's plane keeps single support (None: a planned
        double support is always shared). `double_support_share` and
        `double_support_min_load_n`: how double support shares the reaction
        (`double_support_law`). `recovery`: balance recovery by stepping with these parameters
        (`gait.step_recovery`; None: the nominal's footsteps, always).
        """
        self.gait = gait
        self.gains = gains
        self.zmp_margin_m = zmp_margin_m
        length, width = desc.sole_size_m()
        margin = zmp_margin_m or 0.0
        self._sole_half_m = (length / 2 - margin, width / 2 - margin)   # where the ZMP may go
        self.landing_clearance_m = landing_clearance_m
        if zmp_feasible_method not in ZMP_FEASIBLE_METHODS:
            raise ValueError(f'zmp_feasible_method must be one of {ZMP_FEASIBLE_METHODS}, '
                             f'not {zmp_feasible_method!r}')
        self.zmp_feasible_method = zmp_feasible_method
        if double_support_share not in double_support_law.SHARES:
            raise ValueError(f'double_support_share must be one of {double_support_law.SHARES}, '
                             f'not {double_support_share!r}')
        self.double_support_share = double_support_share
        if not (np.isfinite(double_support_min_load_n) and double_support_min_load_n >= 0.0):
            raise ValueError('double_support_min_load_n must be a finite force >= 0 N, '
                             f'not {double_support_min_load_n!r}')
        self.double_support_min_load_n = float(double_support_min_load_n)
        self.feedback_scaled = 0             # control periods with a limited (projected/scaled) PD
        # ... of them, single support projected without the effort limits (too small to hold it)
        self.torque_unlimited = 0
        self.redistributed = 0               # double-support periods with the split moved
        self.gyro_twists = 0                 # periods the base twist's rotation was the gyro's
        self._effort_nm = np.asarray(desc.effort_limits_nm(), float)
        self.rm = dyn.RobotModel()
        self.data = self.rm.new_data()
        self.trunk_frame = self.rm.model.getFrameId(desc.TRUNK_LINK)
        self.recovery = None if recovery is None else StepRecovery(gait, recovery, self.rm)
        self._last_t_s = None

    def base_state(self, q_joints: np.ndarray, qd_joints: np.ndarray,
                   trunk_quat_world_xyzw: np.ndarray, stance: str,
                   trunk_angular_velocity_trunk_rad_s: Optional[np.ndarray] = None):
        """Return Pinocchio (q, v): base orientation from the trunk IMU, twist from the stance.

        With the gyro's reading, a stance sole whose kinematics disagree with it is taken not
        to be at rest (`base_velocity.py`; counted in `gyro_twists`).
        """
        model, data = self.rm.model, self.data
        q = dyn.configuration(np.zeros(3), [0.0, 0.0, 0.0, 1.0], q_joints)
        pin.framesForwardKinematics(model, data, q)
        rot_trunk_in_base = data.oMf[self.trunk_frame].rotation
        quat = np.asarray(trunk_quat_world_xyzw, float)
        # Normalised here, once for every caller: PyBullet's are unit only to ~1e-8, and
        # toRotationMatrix assumes a unit quaternion.
        rot_trunk = pin.Quaternion(quat / np.linalg.norm(quat)).toRotationMatrix()
        # Not pin.Quaternion(matrix): that constructor leaks ~60 B per call in the Pinocchio
        # wheels here (bench/soak.py saw the tracking node grow 18 MiB in 10 min).
        q[3:7] = quat_from_rotation(rot_trunk @ rot_trunk_in_base.T)
        v, from_gyro = base_velocity(self.rm, data, q, qd_joints, self.rm.sole_frame[stance],
                                     self.trunk_frame, trunk_angular_velocity_trunk_rad_s)
        self.gyro_twists += int(from_gyro)
        return q, v

    def torque(self, t_s: float, q_joints: np.ndarray, qd_joints: np.ndarray,
               trunk_quat_world_xyzw: np.ndarray,
               in_contact: Optional[Dict[str, bool]] = None,
               offset: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None,
               trunk_angular_velocity_trunk_rad_s: Optional[np.ndarray] = None,
               recovery_offset: Optional[Tuple[np.ndarray, np.ndarray]] = None
               ) -> TrackingOutput:
        """Return P1 at trial time `t_s` for the measured state.

        Args:
            t_s: trial time [s]: the nominal's clock (with `recovery`, the nominal is read at
                its plan's clock, ahead of it once a touchdown came early).
            q_joints: measured joint angles [rad] (18).
            qd_joints: measured joint rates [rad/s] (18).
            trunk_quat_world_xyzw: trunk orientation from the IMU.
            in_contact: per side, whether the sole is loaded (None: trust the schedule).
            offset: (dq0, dq0_dot, dq0_ddot), added to the nominal's q, qd and qdd (the
                posture compensation's reference; the returned reference includes it).
            trunk_angular_velocity_trunk_rad_s: the IMU's gyro [rad/s, trunk axes] (None: the
                base twist from the stance sole's kinematics alone, `base_velocity.py`).
            recovery_offset: (dq0, dq0_dot) the step recovery takes as part of the plan: the
                posture compensator's offsets of the previous period, which P2 makes the robot
                follow (None: none; unused without `recovery`).
        """
        if self.recovery is not None:
            # A clock that goes back (a new episode) starts the plan over from the nominal,
            # before the plan's clock (ahead once a touchdown came early) is read.
            if self._last_t_s is not None and t_s < self._last_t_s - 1e-9:
                self.recovery.reset()
            self._last_t_s = t_s
        t_n = t_s if self.recovery is None else self.recovery.nominal_time(t_s)
        ref = reference_at(self.gait, t_n)
        support, stance = self._support(ref, in_contact)
        q, v = self.base_state(q_joints, qd_joints, trunk_quat_world_xyzw, stance,
                               trunk_angular_velocity_trunk_rad_s)
        if self.recovery is not None:
            ref = self._recovered(ref, t_s, t_n, q, v, support, stance, recovery_offset)
        if offset is not None:
            ref = Reference(ref.index, ref.q + offset[0], ref.qd + offset[1],
                            ref.qdd + offset[2], ref.stance_code, ref.left_share,
                            ref.zmp_nominal_m)
        # How far the unloaded sole of a planned double support is above the loaded one's plane
        # (only where a rule needs it: the kinematics cost).
        height_m = None
        if (support == 'double' and in_contact is not None
                and sum(map(bool, in_contact.values())) == 1
                and (self.landing_clearance_m is not None
                     or self.double_support_share == 'distributed')):
            height_m = self.sole_height_m(q, stance)
        if (height_m is not None and self.landing_clearance_m is not None
                and height_m > self.landing_clearance_m):
            support = stance
        kp, kv = self.gains.for_support(support)
        qdd = ref.qdd + kp * (ref.q - q_joints) + kv * (ref.qd - qd_joints)
        limited = feasible_feedback.NOT_LIMITED
        if support == 'none':
            tau = dyn.floating_inverse_dynamics(self.rm, self.data, q, v, qdd)
        elif support == 'double':
            landing = height_m is not None and height_m > double_support_law.LANDING_HEIGHT_M
            tau, limited, moved = double_support_law.torque(
                self.rm, self.data, q, v, ref.qdd, qdd, ref.left_share, stance, in_contact,
                self.double_support_share, self._sole_half_m,
                self.zmp_margin_m is not None and self.zmp_feasible_method == 'project',
                self.double_support_min_load_n, landing)
            self.redistributed += int(moved)
        else:
            full = dyn.stance_inverse_dynamics(self.rm, self.data, q, v, qdd, support)
            tau = full.tau_nm
            if self.zmp_margin_m is not None:
                limited = feasible_feedback.single_support(
                    self.rm, self.data, q, v, ref.qdd, qdd - ref.qdd, full, support,
                    self._sole_half_m, self._effort_nm, self.zmp_feasible_method)
        if limited.limited:
            tau = limited.tau_nm
            self.feedback_scaled += 1
            self.torque_unlimited += int(limited.unlimited)
        return TrackingOutput(tau, support, ref, limited.limited)

    def _recovered(self, ref: Reference, t_s: float, t_n: float, q: np.ndarray,
                   v: np.ndarray, support: str, stance: str,
                   offset: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> Reference:
        """Return the reference of the recovery's plan (the nominal's until a step moves).

        `t_n` is the nominal's time at trial time `t_s` (a step decided now starts its warp
        now, so it does not move it); `offset` as `torque`'s `recovery_offset`.
        """
        if support != 'none':
            self.recovery.update(t_s, q, v, stance, single=support in ('left', 'right'),
                                 offset=offset, q_ref=ref.q)
        plan = self.recovery.reference_at(t_s)
        if plan is None:
            return ref
        q0, qd0, qdd0, zmp, share = plan
        if t_n > self.gait.t[-1] + 1e-9:
            qd0, qdd0 = np.zeros_like(qd0), np.zeros_like(qdd0)
        return Reference(ref.index, q0, qd0, qdd0, ref.stance_code, share, zmp)

    def sole_height_m(self, q: np.ndarray, stance: str) -> float:
        """Return how far the other sole is above the `stance` sole's plane [m] (Pinocchio q)."""
        pin.framesForwardKinematics(self.rm.model, self.data, q)
        other = 'right' if stance == 'left' else 'left'
        base = self.data.oMf[self.rm.sole_frame[stance]]
        return float(base.actInv(self.data.oMf[self.rm.sole_frame[other]].translation)[2])

    @staticmethod
    def _support(ref: Reference, in_contact: Optional[Dict[str, bool]]):
        """Return (support, model stance foot): support is 'left', 'right' or 'double'.

        In planned double support the reaction stays shared even if a foot has not touched down
        yet (its share presses it onto the ground); the model's base foot is then the loaded one.
        (`torque` then keeps single support while that foot is more than `landing_clearance_m`
        up, which needs the kinematics.)
        A planned stance foot that carries nothing while the other does hands over to it. No
        loaded foot at all (a bounce, a fall): 'none', the floating-base dynamics.
        """
        planned = fs.STANCE_NAME.get(ref.stance_code, 'double')
        by_share = 'left' if ref.left_share >= 0.5 else 'right'
        loaded = [s for s in ('left', 'right') if in_contact is None or in_contact.get(s)]
        if not loaded:
            return 'none', by_share if planned == 'double' else planned
        if planned == 'double':
            return 'double', (loaded[0] if len(loaded) == 1 else by_share)
        if in_contact is not None and planned not in loaded and loaded:
            return loaded[0], loaded[0]
        return planned, planned
