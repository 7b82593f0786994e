"""The GARIC compensator node: publishes P2 for every state.

``ros2 run biped_garic garic_compensator`` (parameters: config/biped.yaml, its
garic_compensator keys and the shared ones; the rule base and rates: config/garic_posture.yaml
or, with ``compensation:=additive``, config/garic_biped.yaml).
Per state it waits for /joint_states, /tracking/reference, /zmp, /zmp/nominal and both sole
wrenches of the same stamp, and in posture mode (the default) also /imu and /tracking/torque
(P1): the holding torque is the tracking law's for the offset reference less that P1, computed
with a copy of the tracking core (the tracking law's parameters are shared keys). The stance
foot is the loaded sole (the more loaded in double support). GARIC answers every state it
sees: with no loaded sole (known from the sole wrenches alone: such a state has no /zmp),
before the first episode, or on a malformed input or a model error it publishes an empty
/garic/torque (no joints: P2 = 0 for that state) and counts the reason on /diagnostics, so that
a lockstep mux never waits in vain.
Published, stamped with the state: /garic/torque (JointState effort: the 6 compensation
joints in additive mode, all 18 in posture mode), /garic/reinforcement (Vector3Stamped:
x = R, y = r_hat, z = v), /garic/moment (Vector3Stamped: x, y = applied moment command [N m])
and /garic/delta_m (Vector3Stamped: x, y = Delta M [N m]).
Each episode (/biped_sim/episode_start) is a new trial of the learner.
"""

from pathlib import Path
import sys

from biped_control.gait.scenarios import from_params
from biped_control.garic import compensator as comp
from biped_control.garic import weights as garic_weights
from biped_control.garic.posture import PostureParams
from biped_control.nodes.stamp_sync import StampSync
from biped_control.tracking.law_params import controller_from_params, TRACKING_LAW_PARAMS
from biped_sim.model.description import config_path, JOINT_NAMES
from biped_sim.ros import messages as rm
from biped_sim.ros import topics, wire
from biped_sim.ros.declare import declare_validated
from biped_sim.ros.node_main import info_at_exit, run_node
from biped_sim.ros.param_specs import ParameterError, ParamSpec, SHARED_PARAMS
from biped_sim.ros.pubsub import latched_qos, make_publisher, make_subscription, make_timer
from biped_sim.ros.sim_params import CONTROL_PERIOD_PARAM
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, Vector3Stamped, WrenchStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
import yaml

_DEFAULT = comp.CompensatorParams()
_POSTURE = _DEFAULT.posture
GARIC_PARAMS = SHARED_PARAMS + TRACKING_LAW_PARAMS + (
    ParamSpec('compensation', _DEFAULT.compensation, 'str',
              'posture: P2 holds a posture offset driven by the moment command; additive: '
              "the paper's P2, the moment spread as torques over the compensation joints.",
              choices=comp.COMPENSATIONS),
    ParamSpec('rules_file', '', 'str',
              "Rule base and rates (a bare name is looked up in the package config; '': "
              "the mode's, garic_posture.yaml or garic_biped.yaml)."),
    ParamSpec('learning', True, 'bool', 'Update the AEN and ASN online.'),
    ParamSpec('output_scale', 1.0, 'float', 'Multiplies every consequent label.', 0.0, 10.0),
    ParamSpec('weights_in', '', 'str', 'Weights file to start from (empty: the rule base).'),
    ParamSpec('weights_out', '', 'str',
              'Weights file written at shutdown, every save_every_trials episodes and every '
              'save_period_s (empty: none).'),
    ParamSpec('save_every_trials', 1, 'int',
              'Also save at the start of every N-th episode (0: never on episodes).', 0, 100000),
    ParamSpec('save_period_s', 30.0, 'float',
              'Also save every this many seconds of wall time, so that a killed node loses at '
              'most that much learning (0: never on time) [s].', 0.0, 86400.0),
    ParamSpec('zmp_error_limit_m', _DEFAULT.zmp_error_limit_m, 'float',
              'A ZMP error beyond this on either axis is a failure [m].', 0.005, 0.5),
    ParamSpec('reinforcement', _DEFAULT.reinforcement, 'str', 'External reinforcement signal.',
              choices=comp.REINFORCEMENTS),
    ParamSpec('moment_limit_nm', _DEFAULT.moment_limit_nm, 'float',
              'Clip of the moment command per axis [N m].',
              0.0, 500.0),
    CONTROL_PERIOD_PARAM,
    ParamSpec('posture_damping_n_s', _POSTURE.damping_n_s, 'float',
              'Posture: D of the damping law ds/dt = (-M_y, M_x) / D(M) - s / T [N s].',
              1.0, 1e5),
    ParamSpec('posture_damping_knee_nm', _POSTURE.damping_knee_nm, 'float',
              'Posture: M_k of D(M) = D / (1 + |M| / M_k), per axis [N m].', 0.01, 1e6),
    ParamSpec('posture_time_constant_s', _POSTURE.time_constant_s, 'float',
              'Posture: T, the leak of the pelvis shift back to the nominal posture [s].',
              0.01, 1000.0),
    ParamSpec('posture_command_filter_s', _POSTURE.command_filter_s, 'float',
              'Posture: low-pass of the moment command, two stages [s].', 0.004, 10.0),
    ParamSpec('posture_shift_limit_m', _POSTURE.shift_limit_m, 'float',
              'Posture: |pelvis shift| per axis [m].', 0.001, 0.3),
    ParamSpec('posture_joint_offset_limit_deg', _POSTURE.joint_offset_limit_deg, 'float',
              'Posture: |reference offset| per joint [deg].', 0.1, 45.0),
    ParamSpec('posture_anti_windup', _POSTURE.anti_windup, 'bool',
              'Posture: hold the command out of the shift while the tracking law, in single '
              'support, cannot follow the offsets (its ZMP-feasible limit is active; '
              'never with zmp_feasible_feedback false).'),
)
COUNTERS = ('published', 'no_episode', 'no_stance', 'malformed', 'model_error', 'failures',
            'trials', 'posture_held')


def rules_path(name: str) -> Path:
    """Return the rule-base file: `name` itself if it is a path, else the package config's."""
    p = Path(name)
    return p if p.parent != Path('.') or p.is_file() else config_path(name)


class GaricNode(Node):
    """Thin ROS wrapper around `ZmpCompensator`."""

    def __init__(self, **kwargs):
        """Declare parameters, build (or load) the learner and wire the topics."""
        super().__init__('garic_compensator', **kwargs)
        self.p = p = declare_validated(self, GARIC_PARAMS)
        path = rules_path(p['rules_file'] or comp.RULES_FILES[p['compensation']])
        if not path.is_file():
            raise ParameterError(f"parameter 'rules_file': no file {path}")
        params = comp.CompensatorParams(
            zmp_error_limit_m=p['zmp_error_limit_m'], reinforcement=p['reinforcement'],
            moment_limit_nm=p['moment_limit_nm'], control_period_s=p['control_period_s'],
            contact_threshold_n=p['contact_threshold_n'], compensation=p['compensation'],
            posture=PostureParams(
                damping_n_s=p['posture_damping_n_s'],
                damping_knee_nm=p['posture_damping_knee_nm'],
                time_constant_s=p['posture_time_constant_s'],
                command_filter_s=p['posture_command_filter_s'],
                shift_limit_m=p['posture_shift_limit_m'],
                joint_offset_limit_deg=p['posture_joint_offset_limit_deg'],
                anti_windup=p['posture_anti_windup']))
        self.scenario = from_params(p)
        controller = (controller_from_params(self.scenario.gait, p)
                      if p['compensation'] == 'posture' else None)
        self.core = comp.from_config(yaml.safe_load(path.read_text(encoding='utf-8')), params,
                                     p['seed'], p['learning'], p['output_scale'], controller)
        self.episode_start_ns = None
        self.before_episode = None    # (stamp, messages) of a state older than any episode start
        self.answered = None          # (stamp, [(publisher, message)]) of the last state answered
        # (dq0, dq0_dot) of the last P2 published (None: it had none): the tracking node's step
        # recovery takes them for the next state, and so does the core's copy of the law.
        self.last_offset = None
        if p['weights_in']:
            try:
                garic_weights.load(self.core.garic, Path(p['weights_in']))
            except garic_weights.WeightsError as err:
                raise ParameterError(f"parameter 'weights_in': {err}") from err
            self.get_logger().info(f"loaded GARIC weights from {p['weights_in']}")
        self.counters = dict.fromkeys(COUNTERS, 0)
        keys = ('joints', 'reference', 'zmp', 'nominal', 'left', 'right')
        if controller is not None:
            keys += ('imu', 'p1')
        self.sync = StampSync(keys)
        self.pub_torque = make_publisher(self, JointState, topics.GARIC_TORQUE, 10)
        self.pub_learning = make_publisher(self, Vector3Stamped, topics.GARIC_REINFORCEMENT, 10)
        self.pub_moment = make_publisher(self, Vector3Stamped, topics.GARIC_MOMENT, 10)
        self.pub_delta = make_publisher(self, Vector3Stamped, topics.GARIC_DELTA_M, 10)
        self.pub_diag = make_publisher(self, DiagnosticArray, topics.DIAGNOSTICS, 10)
        inputs = {'joints': (JointState, topics.JOINT_STATES),
                  'reference': (JointState, topics.TRACKING_REFERENCE),
                  'zmp': (PointStamped, topics.ZMP), 'nominal': (PointStamped, topics.ZMP_NOMINAL),
                  'left': (WrenchStamped, topics.FOOT_WRENCH['left']),
                  'right': (WrenchStamped, topics.FOOT_WRENCH['right']),
                  'imu': (Imu, topics.IMU), 'p1': (JointState, topics.TRACKING_TORQUE)}
        inputs = {k: v for k, v in inputs.items() if k in keys}
        for key, (kind, name) in inputs.items():
            make_subscription(self, kind, name, lambda m, k=key: self._on(k, m), 10, view=True)
        latched = latched_qos()
        make_subscription(self, Time, topics.EPISODE_START, self._on_episode, latched)
        make_timer(self, 1.0, self._publish_diagnostics)
        if p['weights_out'] and p['save_period_s'] > 0.0 and p['learning']:
            make_timer(self, p['save_period_s'], self.save)
        self.get_logger().info(f"GARIC compensator ({p['compensation']}), rules {path}, "
                               f"learning {p['learning']}")

    def _on_episode(self, msg: Time) -> None:
        self.episode_start_ns = rm.stamp_ns(msg)
        self.core.start_trial()
        self.last_offset = None
        self.counters['trials'] += 1
        every = self.p['save_every_trials']
        if every and self.counters['trials'] % every == 0:
            self.save()
        early, self.before_episode = self.before_episode, None
        if early is not None and early[0] >= self.episode_start_ns:
            # The episode's first state came before its start message: answer it now.
            self._compensate(*early)

    def save(self) -> None:
        """Write the weights to `weights_out` (if set)."""
        if self.p['weights_out']:
            garic_weights.save(self.core.garic, Path(self.p['weights_out']))
            info_at_exit(self, f"saved GARIC weights to {self.p['weights_out']}")

    def _answer(self, stamp_ns: int, messages) -> None:
        """Publish this state's answer, (publisher, message) pairs, and remember it."""
        for pub, out in messages:
            pub.publish(out)
        self.answered = (stamp_ns, messages)

    def _answer_none(self, stamp_ns: int, reason: str) -> None:
        """Publish an empty P2 for this state (nothing to add) and count why."""
        self.counters[reason] += 1
        self.last_offset = None
        self._answer(stamp_ns, [(self.pub_torque, wire.efforts(stamp_ns, (), ()))])

    def _on(self, key: str, msg) -> None:
        stamp_ns = rm.stamp_ns(msg.header.stamp)
        full = self.sync.add(stamp_ns, key, msg)
        if full is None:
            part = self.sync.partial(stamp_ns)
            if 'left' in part and 'right' in part and comp.stance_from_normal_forces(
                    {s: part[s].wrench.force.z for s in ('left', 'right')},
                    self.core.params.contact_threshold_n) is None:
                # No loaded sole: the ZMP estimator publishes nothing for this state.
                self.sync.discard(stamp_ns)
                self._answer_none(stamp_ns, 'no_stance')
            return
        if self.answered is not None and self.answered[0] == stamp_ns:
            # The same state again (lockstep sends an unanswered state again): the same answer,
            # and no second learning step.
            for pub, out in self.answered[1]:
                pub.publish(out)
            return
        if self.episode_start_ns is None:
            # The nominal's time (posture mode's holding torque) needs the episode's start: the
            # state waits for it (counted, in case it never comes).
            self.counters['no_episode'] += 1
            self.before_episode = (stamp_ns, full)
            self.get_logger().warning(f'no {topics.EPISODE_START} yet: the state waits for it',
                                      throttle_duration_sec=1.0)
            return
        self._compensate(stamp_ns, full)

    def _compensate(self, stamp_ns: int, full: dict) -> None:
        js, ref = full['joints'], full['reference']
        arrays = [np.asarray(a, float) for a in (js.position, js.velocity, ref.position,
                                                 ref.velocity)]
        names = [list(js.name), list(ref.name)]
        # Posture mode's holding torque also needs P1 and the trunk orientation of the state.
        p1, quat = np.zeros(len(JOINT_NAMES)), np.array([0.0, 0.0, 0.0, 1.0])
        gyro = None
        if 'p1' in full:
            o, w = full['imu'].orientation, full['imu'].angular_velocity
            p1, quat = np.asarray(full['p1'].effort, float), np.array([o.x, o.y, o.z, o.w])
            gyro = np.array([w.x, w.y, w.z])
            # As the tracking node does: a non-finite rate leaves the sole's kinematics alone.
            gyro = gyro if np.all(np.isfinite(gyro)) else None
            arrays.append(p1)
            names.append(list(full['p1'].name))
        zmp = np.array([full['zmp'].point.x - full['nominal'].point.x,
                        full['zmp'].point.y - full['nominal'].point.y])
        fz = {s: full[s].wrench.force.z for s in ('left', 'right')}
        if (any(n != list(JOINT_NAMES) for n in names)
                or any(a.shape != (len(JOINT_NAMES),) for a in arrays)
                or not all(np.all(np.isfinite(a)) for a in arrays + [zmp, quat])
                or not np.linalg.norm(quat) > 0.5 or not np.all(np.isfinite(list(fz.values())))):
            self.get_logger().error('malformed joint states, reference, P1, IMU, ZMP or sole '
                                    'force: no P2 for this state', throttle_duration_sec=1.0)
            self._answer_none(stamp_ns, 'malformed')
            return
        q, qd, q0, qd0 = arrays[:4]
        t_s = self.scenario.t_start_s + (stamp_ns - self.episode_start_ns) * 1e-9
        try:
            out = self.core.step_state(zmp, fz, t_s, q, qd, q0, qd0, quat, p1, gyro,
                                       self.last_offset)
        except (np.linalg.LinAlgError, ValueError) as err:
            # The models cannot be evaluated for this state (e.g. a degenerate pose).
            self.get_logger().error(f'no P2 for this state: {err}', throttle_duration_sec=1.0)
            self._answer_none(stamp_ns, 'model_error')
            return
        if out is None:
            self._answer_none(stamp_ns, 'no_stance')
            return
        outputs = [out.tau_nm.values(), [out.reinforcement, out.internal_reinforcement,
                                         out.value], out.moment_nm, out.delta_m_nm]
        if not all(np.all(np.isfinite(list(v))) for v in outputs):
            self.get_logger().error('the compensator gave a non-finite value: no P2 for this '
                                    'state', throttle_duration_sec=1.0)
            self._answer_none(stamp_ns, 'model_error')
            return
        self.counters['failures'] += int(out.failure)
        self.counters['posture_held'] += int(out.offset is not None and out.offset.held)
        # Posture mode: P2 for every joint, and the offsets it holds as the position and
        # velocity fields (for the tracking node's step recovery).
        self.last_offset = out.recovery_offset
        self._answer(stamp_ns, [
            (self.pub_torque, wire.p2(stamp_ns, out.tau_nm, self.last_offset)),
            (self.pub_learning, wire.vector(
                stamp_ns, (out.reinforcement, out.internal_reinforcement, out.value))),
            (self.pub_moment, wire.vector(stamp_ns, (*out.moment_nm, 0.0))),
            (self.pub_delta, wire.vector(stamp_ns, (*out.delta_m_nm, 0.0)))])
        self.counters['published'] += 1

    def _publish_diagnostics(self) -> None:
        warnings = [f'{k}: {self.counters[k]}'
                    for k in ('no_stance', 'malformed', 'model_error') if self.counters[k]]
        now_ns = self.get_clock().now().nanoseconds
        self.pub_diag.publish(rm.diagnostics_msg(now_ns, 'garic_compensator', self.counters,
                                                 {}, warnings))

    def destroy_node(self) -> None:
        """Save the weights (if `weights_out` is set) before going."""
        try:
            self.save()
        finally:
            super().destroy_node()


def main(args=None) -> int:
    """Entry point of ``ros2 run biped_garic garic_compensator``."""
    return run_node(GaricNode, 'garic_compensator', args)


if __name__ == '__main__':
    sys.exit(main())
