"""The trajectory-tracking node: publishes P1 for every state of the simulator.

``ros2 run biped_garic tracking_controller`` (parameters: config/biped.yaml, the shared keys;
the tracking law's keys are shared with garic_compensator, `tracking_params.py`). Started (or
restarted) while an episode is under way, it publishes nothing until the next episode starts:
the nominal has moved on without the robot; the simulator waits (lockstep) or holds it.
With ``recovery: stepping`` it also reads /garic/torque: the posture compensator's offsets
there are part of the step recovery's plan (`offset_feed.py`); in lockstep a state waits for
the P2 of the state before it while /garic/torque has a publisher.
"""

import sys

from biped_control.gait.scenarios import from_params
from biped_control.nodes.offset_feed import offset_of, OffsetFeed
from biped_control.nodes.stamp_sync import StampSync
from biped_control.tracking.law_params import controller_from_params, TRACKING_LAW_PARAMS
from biped_sim.model.description import JOINT_NAMES
from biped_sim.ros import messages as rm
from biped_sim.ros import topics, wire
from biped_sim.ros.declare import declare_validated
from biped_sim.ros.node_main import run_node
from biped_sim.ros.param_specs import SHARED_PARAMS
from biped_sim.ros.pubsub import latched_qos, make_publisher, make_subscription, make_timer
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, WrenchStamped
import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

TRACKING_PARAMS = SHARED_PARAMS + TRACKING_LAW_PARAMS


#: A first state later than this after its episode's start means the node joined mid-episode.
JOIN_TOLERANCE_NS = 10_000_000


class TrackingNode(Node):
    """Thin ROS wrapper around `TrackingController`."""

    def __init__(self, **kwargs):
        """Declare parameters, build the scenario's nominal and wire the topics."""
        super().__init__('tracking_controller', **kwargs)
        self.p = declare_validated(self, TRACKING_PARAMS)
        self.scenario = from_params(self.p)
        self.controller = controller_from_params(self.scenario.gait, self.p)
        self.sync = StampSync(('joints', 'imu', 'left', 'right'))
        self.episode_start_ns = None
        self.last_stamp_ns = None
        # Set when the node joins an episode already under way: it does not track until the next.
        self.idle_episode_ns = None
        self.before_episode = None    # (stamp, messages) of a state older than any episode start
        latched = latched_qos()
        self.pub_torque = make_publisher(self, JointState, topics.TRACKING_TORQUE, 10)
        self.pub_ref = make_publisher(self, JointState, topics.TRACKING_REFERENCE, 10)
        self.pub_zmp = make_publisher(self, PointStamped, topics.ZMP_NOMINAL, 10)
        # An event on change, latched: a late subscriber learns the current support at once.
        self.pub_support = make_publisher(self, String, topics.TRACKING_SUPPORT, latched)
        self.support = None
        self.steps_reported = 0
        self.recovery_faults = 0
        make_subscription(self, JointState, topics.JOINT_STATES,
                          lambda m: self._on('joints', m), 10, view=True)
        make_subscription(self, Imu, topics.IMU, lambda m: self._on('imu', m), 10, view=True)
        for side, name in topics.FOOT_WRENCH.items():
            make_subscription(self, WrenchStamped, name,
                              lambda m, s=side: self._on(s, m), 10, view=True)
        make_subscription(self, Time, topics.EPISODE_START, self._on_episode, latched)
        self.offsets = self.waiting = None
        if self.controller.recovery is not None:
            self.offsets = OffsetFeed(self.p['stepping'] == 'lockstep')
            make_subscription(self, JointState, topics.GARIC_TORQUE, self._on_p2, 10, view=True)
            # A state waiting for a P2 whose publisher went: tracked without offsets.
            make_timer(self, 0.05, self._flush_waiting, Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"tracking the {self.p['scenario']} nominal "
                               f'({self.scenario.gait.t.size} samples) from '
                               f't = {self.scenario.t_start_s:.3f} s')

    def _on_episode(self, msg: Time) -> None:
        self.episode_start_ns = rm.stamp_ns(msg)
        if self.offsets is not None:
            self.offsets.reset()
            self.waiting = None
        early, self.before_episode = self.before_episode, None
        if early is not None and early[0] >= self.episode_start_ns:
            # The episode's first state came before its start message (topics are not
            # ordered across each other): answer it now.
            self._track(*early)

    def _join_late(self, episode_ns: int, stamp_ns: int) -> None:
        self.idle_episode_ns = episode_ns
        self.get_logger().warning(
            f'joined the episode started at {episode_ns * 1e-9:.3f} s at t = '
            f'{stamp_ns * 1e-9:.3f} s: the nominal is {(stamp_ns - episode_ns) * 1e-9:.3f} s '
            'along and the robot is not on it, so no torque until the next episode '
            '(/biped_sim/reset); the simulator waits (lockstep) or holds the robot meanwhile')

    def _on(self, key: str, msg) -> None:
        stamp = rm.stamp_ns(msg.header.stamp)
        full = self.sync.add(stamp, key, msg)
        if full is None:
            return
        if self.episode_start_ns is None:
            # The nominal's time comes from the episode's start: the state waits for it.
            self.before_episode = (stamp, full)
            self.get_logger().warning(f'no {topics.EPISODE_START} yet: the state waits for it',
                                      throttle_duration_sec=1.0)
            return
        self._track(stamp, full)

    def _p2_publishers(self) -> int:
        return self.count_publishers(topics.in_namespace(topics.GARIC_TORQUE))

    def _on_p2(self, msg) -> None:
        offset = offset_of(msg.name, msg.position, msg.velocity)
        if len(msg.position) and offset is None:
            self.get_logger().error('a /garic/torque whose offsets are not 18 finite values of '
                                    'the joints in order: none taken', throttle_duration_sec=1.0)
        self.offsets.add(rm.stamp_ns(msg.header.stamp), offset)
        if self.waiting is not None:
            waiting, self.waiting = self.waiting, None
            self._track(*waiting)

    def _flush_waiting(self) -> None:
        if self.waiting is not None and self._p2_publishers() == 0:
            waiting, self.waiting = self.waiting, None
            self.get_logger().warning('/garic/torque has no publisher any more: the state is '
                                      'tracked without the posture offsets')
            self._track(*waiting, force=True)

    def _track(self, stamp: int, full: dict, force: bool = False) -> None:
        recovery_offset = None
        if self.offsets is not None:
            if self.waiting is not None and self.waiting[0] != stamp:
                # A newer state while one waits (the P2 never came): that one goes without.
                waiting, self.waiting = self.waiting, None
                self._track(*waiting, force=True)
            ready, recovery_offset = self.offsets.for_state(stamp, self._p2_publishers())
            if not (ready or force):
                self.waiting = (stamp, full)
                return
            self.offsets.mark_tracked(stamp, recovery_offset)
        if self.last_stamp_ns is None and stamp - self.episode_start_ns > JOIN_TOLERANCE_NS:
            self._join_late(self.episode_start_ns, stamp)
        self.last_stamp_ns = stamp
        if self.idle_episode_ns is not None:
            if self.episode_start_ns == self.idle_episode_ns:
                return
            self.idle_episode_ns = None
            self.get_logger().info('a new episode: tracking the nominal')
        js, imu = full['joints'], full['imu']
        q, qd = np.asarray(js.position, float), np.asarray(js.velocity, float)
        o, w = imu.orientation, imu.angular_velocity
        quat, gyro = np.array([o.x, o.y, o.z, o.w]), np.array([w.x, w.y, w.z])
        n = len(JOINT_NAMES)
        if (list(js.name) != list(JOINT_NAMES) or q.shape != (n,) or qd.shape != (n,)
                or not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)))
                or not (np.all(np.isfinite(quat)) and np.linalg.norm(quat) > 0.5)):
            self.get_logger().error('malformed /joint_states or /imu (names, lengths, a '
                                    'non-finite value or a zero quaternion): no torque for '
                                    'this state', throttle_duration_sec=1.0)
            return
        # A NaN force compares False: that sole counts as unloaded.
        contact = {s: bool(full[s].wrench.force.z > self.p['contact_threshold_n'])
                   for s in ('left', 'right')}
        t_s = self.scenario.t_start_s + (stamp - self.episode_start_ns) * 1e-9
        if not np.all(np.isfinite(gyro)):
            self.get_logger().warning('a non-finite /imu angular velocity: the base twist from '
                                      'the stance sole alone', throttle_duration_sec=1.0)
            gyro = None
        twists = self.controller.gyro_twists
        try:
            out = self.controller.torque(t_s, q, qd, quat, contact,
                                         trunk_angular_velocity_trunk_rad_s=gyro,
                                         recovery_offset=recovery_offset)
        except (np.linalg.LinAlgError, ValueError) as err:
            self.get_logger().error(f'no torque for this state: {err}', throttle_duration_sec=1.0)
            return
        if not np.all(np.isfinite(out.tau_nm)):
            self.get_logger().error('the tracking law gave a non-finite torque: none sent',
                                    throttle_duration_sec=1.0)
            return
        if self.controller.gyro_twists > twists:
            self.get_logger().warning(
                "the model's stance sole is not at rest (its kinematics disagree with the /imu "
                f"gyro): the base's rotation from the gyro ({self.controller.gyro_twists} "
                'period(s) so far)', throttle_duration_sec=1.0)
        self._report_steps(t_s)
        self.pub_torque.publish(wire.efforts(stamp, JOINT_NAMES, out.tau_nm))
        ref = out.reference
        self.pub_ref.publish(wire.reference(stamp, ref.q, ref.qd))
        self.pub_zmp.publish(wire.point(stamp, ref.zmp_nominal_m))
        if out.support != self.support:
            self.support = out.support
            self.pub_support.publish(String(data=out.support))

    def _report_steps(self, t_s: float) -> None:
        """Log each foothold the step recovery moves (`recovery: stepping`)."""
        rec = self.controller.recovery
        if rec is None:
            return
        if len(rec.adjustments) < self.steps_reported:     # a new episode started over
            self.steps_reported = 0
        for adj in rec.adjustments[self.steps_reported:]:
            early = '' if adj.warp is None else f', touchdown {adj.warp.lead_s:.3f} s earlier'
            self.get_logger().info(
                f'recovery: step {adj.step + 1} moved by ({adj.du_m[0]:+.3f}, '
                f'{adj.du_m[1]:+.3f}) m at t = {t_s:.3f} s{early} (capture point off by '
                f'({adj.xi_error_m[0]:+.3f}, {adj.xi_error_m[1]:+.3f}) m)')
        self.steps_reported = len(rec.adjustments)
        if rec.refused + rec.ik_failures > self.recovery_faults:
            self.recovery_faults = rec.refused + rec.ik_failures
            self.get_logger().warning(
                f"recovery: {rec.refused} step(s) out of the legs' reach refused, "
                f'{rec.ik_failures} period(s) held the last reachable pose',
                throttle_duration_sec=1.0)


def main(args=None) -> int:
    """Entry point of ``ros2 run biped_garic tracking_controller``."""
    return run_node(TrackingNode, 'tracking_controller', args)


if __name__ == '__main__':
    sys.exit(main())
