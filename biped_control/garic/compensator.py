"""The GARIC ZMP compensator for the biped (P2): deviation of the ground moment in, torques out.

Per control period, with Delta = ZMP - nominal ZMP [m] (world x, y) and F_z the total normal
force [N]:
- Delta M, the deviation of the ground reaction's moment about the nominal ZMP from its nominal
  value (zero, by definition of the ZMP): Delta M_x = F_z Delta_y, Delta M_y = -F_z Delta_x
  [N m], and its rate [N m/s] by finite difference.
- The ASN of each axis maps (Delta M, its rate) to a recommended ground moment change; the SAM
  perturbs it; the AEN judges the state from the ZMP error and the position and velocity
  tracking errors of the six compensation joints (normalised).
- External reinforcement: R = -1 (a failure) when |Delta| exceeds `zmp_error_limit_m` on either
  axis; the learner's trial then restarts. Variant `continuous`: R = -min(1, (|Delta|/limit)^2)
  every step, failure only beyond the limit.
- Mode `additive` (the paper's P = P1 + P2): the moment about x is spread uniformly over the
  stance ankle roll, hip roll and waist roll, about y over the pitch joints
  (`biped_sim.model.description.COMPENSATION_JOINTS`), each joint with the sign that makes its
  torque
  change the ground moment in the commanded direction (see `moment_signs`).
- Mode `posture` (the default): the moment command drives a pelvis shift through a damping law,
  held as leg-joint reference offsets dq0, and P2 is the torque that makes the tracking loop
  converge to q0 + dq0 (`biped_control.garic.posture`). The critic then sees the errors to
  q0 + dq0.

Pure numpy + Pinocchio, no ROS.
"""

from dataclasses import dataclass
from functools import lru_cache
from typing import Dict, Optional, Tuple

from biped_control.garic.asn import RuleBase
from biped_control.garic.learner import Garic, Rates
from biped_control.garic.posture import (hold_torque_nm, PostureCompensation, PostureOffset,
                                         PostureParams)
from biped_control.tracking.computed_torque import TrackingController
from biped_sim.model.description import (COMPENSATION_JOINTS, compensation_joints, JOINT_NAMES,
                                         standing_pose)
from biped_sim.physics.sole_wrench import CONTACT_THRESHOLD_N
import numpy as np

AXES = ('x', 'y')
CRITIC_INPUT_LIMIT = 1.0       # the critic's inputs, each divided by its scale, saturate here
REINFORCEMENTS = ('failure', 'continuous')
COMPENSATIONS = ('posture', 'additive')
#: The rule base each mode starts from (config/), when no file is named.
RULES_FILES = {'posture': 'garic_posture.yaml', 'additive': 'garic_biped.yaml'}


@dataclass(frozen=True)
class CompensatorParams:
    """Limits and scales of the compensator (the node's parameters)."""

    zmp_error_limit_m: float = 0.05
    reinforcement: str = 'failure'
    moment_limit_nm: float = 40.0          # |recommended moment| per axis, after the SAM
    joint_error_scale_rad: float = np.radians(10.0)
    joint_rate_scale_rad_s: float = 2.0
    control_period_s: float = 0.002
    rate_filter_s: float = 0.02            # time constant of the first-order filter on dM/dt
    contact_threshold_n: float = CONTACT_THRESHOLD_N   # a sole counts as loaded above this
    compensation: str = 'posture'          # posture | additive
    posture: PostureParams = PostureParams()


@dataclass
class TrackingInputs:
    """What the tracking loop computed P1 from, for one state (posture mode's holding torque)."""

    t_s: float                             # trial time (the tracking law's clock)
    q_rad: np.ndarray                      # (18,) measured
    qd_rad_s: np.ndarray
    q_nominal_rad: np.ndarray              # (18,) the nominal (without offsets)
    qd_nominal_rad_s: np.ndarray
    trunk_quat_world_xyzw: np.ndarray
    in_contact: Dict[str, bool]
    p1_nm: np.ndarray                      # (18,) the tracking loop's torque for this state
    #: The IMU's gyro [rad/s, trunk axes], as the tracking loop had it (None: without).
    trunk_angular_velocity_trunk_rad_s: Optional[np.ndarray] = None
    #: The offsets (dq0, dq0_dot) the tracking loop's step recovery took as part of its plan
    #: for this state (the previous period's, `TrackingController.torque`).
    recovery_offset: Optional[Tuple[np.ndarray, np.ndarray]] = None


@dataclass
class CompensatorOutput:
    """One step's result: torques by joint name, and what the learner saw."""

    tau_nm: Dict[str, float]
    moment_nm: np.ndarray                  # (2,) applied ground-moment command, x and y
    delta_m_nm: np.ndarray                 # (2,)
    reinforcement: float
    internal_reinforcement: float
    value: float
    failure: bool
    offset: Optional[PostureOffset] = None     # posture mode: the reference offsets

    @property
    def recovery_offset(self) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """Return (dq0, dq0_dot), what P2's message carries for the step recovery, or None."""
        return None if self.offset is None else (self.offset.dq_rad, self.offset.dqd_rad_s)


@lru_cache(maxsize=2)
def moment_signs(stance: str) -> Dict[str, float]:
    """Return +1/-1 per compensation joint: the sign of d(ground moment)/d(joint torque).

    Computed once from the stance-foot model at the standing pose, as the instantaneous change
    of the ground reaction's moment (about the axis of the joint's group) when a unit torque
    is added at that joint alone: ankle joints act on the foot directly (sign -1 with this
    URDF's axes), hip and waist joints through the body's accelerations.
    """
    from biped_control.dynamics import robot_model as dyn
    rm = dyn.RobotModel()
    data = rm.new_data()
    q = dyn.configuration([0.0, 0.0, 0.9], [0.0, 0.0, 0.0, 1.0], standing_pose())
    v = np.zeros(rm.model.nv)
    h_s, _ = dyn.stance_mass_matrix(rm, data, q, v, stance)
    rest = dyn.stance_inverse_dynamics(rm, data, q, v, np.zeros(len(JOINT_NAMES)), stance)
    signs = {}
    for k, axis in enumerate(AXES):
        for name in COMPENSATION_JOINTS[stance][axis]:
            unit = np.zeros(len(JOINT_NAMES))
            unit[JOINT_NAMES.index(name)] = 1.0
            s = dyn.stance_inverse_dynamics(rm, data, q, v, np.linalg.solve(h_s, unit), stance)
            signs[name] = 1.0 if s.torque_sole_nm[k] - rest.torque_sole_nm[k] >= 0 else -1.0
    return signs


def delta_moment_nm(zmp_error_m: np.ndarray, normal_force_n: float) -> np.ndarray:
    """Return (Delta M_x, Delta M_y) [N m] of a ZMP error (x, y) [m] under normal force F_z [N]."""
    return np.array([normal_force_n * zmp_error_m[1], -normal_force_n * zmp_error_m[0]])


def distribute(moment_nm: np.ndarray, stance: str) -> Dict[str, float]:
    """Return joint torques [N m] that share the (x, y) moment uniformly over the stance joints."""
    signs = moment_signs(stance)
    return {name: signs[name] * float(moment_nm[k]) / len(COMPENSATION_JOINTS[stance][axis])
            for k, axis in enumerate(AXES) for name in COMPENSATION_JOINTS[stance][axis]}


def stance_from_normal_forces(fz_n: Dict[str, float], threshold_n: float) -> Optional[str]:
    """Return the loaded sole ('left'/'right'; the more loaded of two), or None if neither is."""
    loaded = [side for side, f in fz_n.items() if f > threshold_n]
    return max(loaded, key=fz_n.get) if loaded else None


def compensation_indices(stance: str) -> np.ndarray:
    """Return the indices in `JOINT_NAMES` of the stance side's six compensation joints."""
    return np.array([JOINT_NAMES.index(n) for n in compensation_joints(stance)])


class ZmpCompensator:
    """GARIC around the ZMP: one critic, one fuzzy controller per axis."""

    N_CRITIC_INPUTS = 14       # ZMP error (2), joint errors (6), joint rate errors (6)

    def __init__(self, rules_x: RuleBase, rules_y: RuleBase, rates: Rates = Rates(),
                 params: CompensatorParams = CompensatorParams(), seed: int = 0,
                 learning: bool = True, controller: Optional[TrackingController] = None):
        """Build the learner; `seed` draws the critic's initial weights and the exploration.

        Posture mode needs `controller`, a copy of the tracking loop's core (same nominal,
        gains and limits as the graph's tracking_controller), for the holding torque; it may
        be set later (`controller` attribute), before the first step.
        """
        if params.reinforcement not in REINFORCEMENTS:
            raise ValueError(f'reinforcement must be one of {REINFORCEMENTS}, '
                             f'not {params.reinforcement!r}')
        if params.compensation not in COMPENSATIONS:
            raise ValueError(f'compensation must be one of {COMPENSATIONS}, '
                             f'not {params.compensation!r}')
        self.params = params
        self.posture = None
        if params.compensation == 'posture':
            self.posture = PostureCompensation(params.posture, params.control_period_s)
        self.controller = controller
        self.garic = Garic([rules_x, rules_y], self.N_CRITIC_INPUTS, rates, seed, learning)
        self.start_trial()

    def start_trial(self) -> None:
        """Forget the previous step and return to the nominal posture (a new episode)."""
        if self.posture is not None:
            self.posture.reset()
        self._tracking_saturated = False
        self._last_delta_m: Optional[np.ndarray] = None
        self._rate = np.zeros(2)
        self._restart_learner()

    def _restart_learner(self) -> None:
        """Start the learner's next trial (after a failure).

        Only the learner's: the posture and the filter of dM's rate are the robot's and run
        on, so that the rule base commands the same with learning off whatever the limit.
        """
        self.garic.start_trial()
        self._restart = False

    def reinforcement(self, zmp_error_m: np.ndarray) -> Tuple[float, bool]:
        """Return (R, failure) for a ZMP error (x, y) [m]."""
        ratio = float(np.max(np.abs(zmp_error_m))) / self.params.zmp_error_limit_m
        failure = ratio > 1.0
        if self.params.reinforcement == 'failure':
            return (-1.0 if failure else 0.0), failure
        return -min(1.0, ratio**2), failure

    def step_state(self, zmp_error_m: np.ndarray, normal_forces_n: Dict[str, float], t_s: float,
                   q_rad: np.ndarray, qd_rad_s: np.ndarray, q_nominal_rad: np.ndarray,
                   qd_nominal_rad_s: np.ndarray, trunk_quat_world_xyzw: np.ndarray,
                   p1_nm: np.ndarray,
                   trunk_angular_velocity_trunk_rad_s: Optional[np.ndarray] = None,
                   recovery_offset: Optional[Tuple[np.ndarray, np.ndarray]] = None
                   ) -> Optional[CompensatorOutput]:
        """Advance one control period from one state's measurements (the node's step).

        The stance is the loaded sole (the more loaded of two), the tracking law's contacts the
        soles above `params.contact_threshold_n`; None (nothing learned) when no sole is loaded.

        Args:
            zmp_error_m: measured ZMP - nominal ZMP (x, y) [m, world].
            normal_forces_n: side -> the sole's normal force [N].
            t_s: trial time [s] (the tracking law's clock).
            q_rad: (18,) measured joint positions [rad].
            qd_rad_s: (18,) their rates [rad/s].
            q_nominal_rad: (18,) the tracking reference [rad].
            qd_nominal_rad_s: (18,) its rates [rad/s].
            trunk_quat_world_xyzw: the trunk's orientation (the IMU's).
            p1_nm: (18,) the tracking loop's torque for this state.
            trunk_angular_velocity_trunk_rad_s: the IMU's gyro [rad/s, trunk axes], as the
                tracking loop had it (None: without).
            recovery_offset: (dq0, dq0_dot) the tracking loop's step recovery had for this
                state: the offsets of the previous period's P2 (None: none).
        """
        threshold = self.params.contact_threshold_n
        stance = stance_from_normal_forces(normal_forces_n, threshold)
        if stance is None:
            self._tracking_saturated = False     # no sole: nothing of the last one holds
            return None
        contact = {side: f > threshold for side, f in normal_forces_n.items()}
        return self.step(zmp_error_m, sum(normal_forces_n.values()), stance, TrackingInputs(
            t_s, q_rad, qd_rad_s, q_nominal_rad, qd_nominal_rad_s, trunk_quat_world_xyzw,
            contact, p1_nm, trunk_angular_velocity_trunk_rad_s, recovery_offset))

    def _recovering(self, t_s: float) -> bool:
        """Return whether the tracking copy's step recovery has a shift under way at `t_s`."""
        rec = getattr(self.controller, 'recovery', None)
        return rec is not None and rec.active_at(t_s)

    def step(self, zmp_error_m: np.ndarray, normal_force_n: float, stance: str,
             tracking: TrackingInputs) -> CompensatorOutput:
        """Advance one control period: ZMP error (x, y) [m, world], total F_z [N], stance sole."""
        p = self.params
        if self.posture is not None and self.controller is None:
            raise ValueError('posture compensation needs a tracking controller')
        if self._restart:
            self._restart_learner()
        zmp_error_m = np.asarray(zmp_error_m, float)
        if self._recovering(tracking.t_s):
            # A step recovery's plan moves the ZMP nominal faster than the posture loop
            # answers (its shift peaks 0.75 s after a push, bench/push_response.py): it sees
            # no error until the plan is the nominal's again (bench/RESULTS.md, pushes).
            zmp_error_m = np.zeros(2)
        delta_m = delta_moment_nm(zmp_error_m, normal_force_n)
        if self._last_delta_m is None:
            rate = np.zeros(2)
        else:
            # ZMP samples jump at every contact change: a raw difference would saturate the
            # rate labels; filter it (first order, time constant rate_filter_s).
            alpha = p.control_period_s / (p.rate_filter_s + p.control_period_s)
            raw = (delta_m - self._last_delta_m) / p.control_period_s
            rate = alpha * raw + (1.0 - alpha) * self._rate
        self._last_delta_m = delta_m
        self._rate = rate
        idx = compensation_indices(stance)
        joint_error_rad = tracking.q_nominal_rad - tracking.q_rad
        joint_rate_error_rad_s = tracking.qd_nominal_rad_s - tracking.qd_rad_s
        if self.posture is not None:
            # The loop tracks q0 + dq0: the critic judges the errors to that reference.
            dq, dqd = self.posture.last_offset()
            joint_error_rad = joint_error_rad + dq
            joint_rate_error_rad_s = joint_rate_error_rad_s + dqd
        # Saturated at the scales: a falling robot's errors reach ten times them, and with
        # |x|^2 in the hundreds the critic's TD step (beta |x|^2 > 2) diverges.
        x_critic = np.clip(np.concatenate([
            zmp_error_m / p.zmp_error_limit_m,
            joint_error_rad[idx] / p.joint_error_scale_rad,
            joint_rate_error_rad_s[idx] / p.joint_rate_scale_rad_s]),
            -CRITIC_INPUT_LIMIT, CRITIC_INPUT_LIMIT)
        r, failure = self.reinforcement(zmp_error_m)
        actors = [np.array([delta_m[0], rate[0]]), np.array([delta_m[1], rate[1]])]
        moment = np.clip(self.garic.step(x_critic, actors, r, failed=failure),
                         -p.moment_limit_nm, p.moment_limit_nm)
        if failure:
            # The failed state's action is not learned from; act on it with the rule base.
            moment = np.clip([asn.forward(a) for asn, a in zip(self.garic.asns, actors)],
                             -p.moment_limit_nm, p.moment_limit_nm)
            self._restart = True
        moment = np.asarray(moment, float)
        if self.posture is None:
            return CompensatorOutput(distribute(moment, stance), moment, delta_m, r,
                                     self.garic.r_hat, self.garic.v, failure)
        # The tracking copy's saturation of the last period this stepped (consumed: a hold
        # that raises leaves none behind).
        saturated, self._tracking_saturated = self._tracking_saturated, False
        offset = self.posture.step(moment, tracking.q_nominal_rad, saturated)
        t = tracking
        tau, self._tracking_saturated = hold_torque_nm(
            self.controller, offset, t.t_s, t.q_rad, t.qd_rad_s, t.trunk_quat_world_xyzw,
            t.in_contact, t.p1_nm, t.trunk_angular_velocity_trunk_rad_s, t.recovery_offset)
        return CompensatorOutput(dict(zip(JOINT_NAMES, tau.tolist())), moment, delta_m, r,
                                 self.garic.r_hat, self.garic.v, failure, offset)


def from_config(config: dict, params: CompensatorParams = CompensatorParams(), seed: int = 0,
                learning: bool = True, output_scale: float = 1.0,
                controller: Optional[TrackingController] = None) -> ZmpCompensator:
    """Build the compensator from a rule-base file's content (config/garic_biped.yaml).

    The file's rule base serves both axes (each gets its own copy); `output_scale` multiplies
    every consequent label (a study knob; 1 is the file as written).
    """
    axes = []
    for _ in AXES:
        rules = RuleBase.from_dict(config)
        rules.output_labels = rules.output_labels * float(output_scale)
        axes.append(rules)
    return ZmpCompensator(axes[0], axes[1], Rates(**config.get('rates', {})), params, seed,
                          learning, controller)
