"""The torque mux node: /joint_torque_cmd = /tracking/torque (P1) + /garic/torque (P2).

``ros2 run biped_garic torque_mux``. P1 and P2 answering the same state are summed by joint name.
In lockstep (the shared `stepping` key) every P1 waits for the P2 of its state while
/garic/torque has a publisher, however long that takes (GARIC answers every state, with an
empty P2 where it has none), so that the same seed gives the same commands run after run; when
the last publisher goes, a waiting P1 goes out alone. In realtime, while a GARIC node is alive
(a P2 within `garic_stale_s` of sim time), P1 waits up to `garic_wait_s` of wall time for its
P2; without one, P1 goes out alone (logged once), and after one wait in vain the mux waits again
only once a P2 has arrived. A missing P1 sends nothing:
the simulator's safe fallback takes over. Malformed or non-finite inputs, a P2 beyond
`p2_limit_fraction` of a joint's effort limit, and stamps more than `stamp_horizon_s` away from
the newest /clock are refused with a logged error; /biped_sim/episode_start and a clock that
goes back forget the stored P2s. Everything is counted on /diagnostics.
"""

import sys
import time

from biped_control.tracking.torque_mux import MuxInputError, StampPolicy, TorqueMux
from biped_sim.model.description import JOINT_NAMES
from biped_sim.ros import messages as rm
from biped_sim.ros import topics, wire
from biped_sim.ros.declare import declare_validated
from biped_sim.ros.node_main import run_node
from biped_sim.ros.param_specs import ParamSpec, SHARED_PARAMS
from biped_sim.ros.pubsub import latched_qos, make_publisher, make_subscription, make_timer
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

#: Lockstep: a P1 waiting longer than this for its P2 is reported (and goes on waiting) [s].
LOCKSTEP_WAIT_REPORT_S = 2.0

MUX_PARAMS = SHARED_PARAMS + (
    ParamSpec('garic_wait_s', 0.05, 'float',
              'realtime: wall time P1 waits for the P2 of its state while GARIC is alive [s].',
              0.0, 5.0),
    ParamSpec('garic_stale_s', 0.1, 'float',
              'realtime: GARIC counts as absent when its last P2 is older than this, in sim '
              'time [s].',
              0.0, 60.0),
    ParamSpec('stamp_horizon_s', 1.0, 'float',
              'P1 and P2 are accepted only with stamps this close to the newest /clock [s].',
              0.01, 3600.0),
    ParamSpec('p2_limit_fraction', 1.0, 'float',
              "A P2 beyond this fraction of a joint's effort limit is refused.", 0.0, 1.0),
)


class TorqueMuxNode(Node):
    """Thin ROS wrapper around `TorqueMux`."""

    def __init__(self, **kwargs):
        """Declare parameters and wire the topics."""
        super().__init__('torque_mux', **kwargs)
        self.p = declare_validated(self, MUX_PARAMS)
        self.mux = TorqueMux()
        self.mux.p2_limits_nm = self.mux.limits_nm * self.p['p2_limit_fraction']
        self.policy = StampPolicy(rm.seconds_to_ns(self.p['stamp_horizon_s']),
                                  rm.seconds_to_ns(self.p['garic_stale_s']),
                                  lockstep=self.p['stepping'] == 'lockstep')
        self.pending = None          # (stamp, msg, wall time) of a P1 waiting for its P2
        self.said_p1_only = False
        self.pub = make_publisher(self, JointState, topics.JOINT_TORQUE_CMD, 10)
        self.pub_diag = make_publisher(self, DiagnosticArray, topics.DIAGNOSTICS, 10)
        make_subscription(self, JointState, topics.TRACKING_TORQUE, self._on_p1, 10,
                          report_incompatible_qos=True, view=True)
        make_subscription(self, JointState, topics.GARIC_TORQUE, self._on_p2, 10,
                          report_incompatible_qos=True, view=True)
        make_subscription(self, ClockMsg, topics.CLOCK, self._on_clock, 10, view=True)
        latched = latched_qos()
        make_subscription(self, Time, topics.EPISODE_START, self._on_episode, latched)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        make_timer(self, 0.005, self._flush_late, steady)
        make_timer(self, 1.0, self._publish_diagnostics, steady)

    def _on_clock(self, msg: ClockMsg) -> None:
        if self.policy.on_state(rm.stamp_ns(msg.clock), self.mux):
            self.pending = None
            self.get_logger().warning('/clock went back (a restarted simulator): forgot the '
                                      'stored P2s')

    def _on_episode(self, _msg: Time) -> None:
        self.mux.counters['episodes'] += 1
        self.policy.reset(self.mux)

    def _believable(self, which: str, stamp: int) -> bool:
        verdict = self.policy.judge(stamp)
        if verdict is None:
            return True
        self.mux.counters[f'{which}_{verdict}'] += 1
        self.get_logger().error(
            f'refused {which.upper()} stamped {stamp * 1e-9:.3f} s: {verdict} (newest state '
            f'{self.policy.newest_state_ns * 1e-9:.3f} s)', throttle_duration_sec=1.0)
        return False

    def _on_p1(self, msg: JointState) -> None:
        stamp = rm.stamp_ns(msg.header.stamp)
        if not self._believable('p1', stamp):
            return
        if not self.policy.should_wait(stamp, self.mux, self._p2_publishers()):
            self._send(stamp, msg)
        elif self.pending is not None and self.pending[0] == stamp:
            # The same state's P1 again (the simulator sent its state again): keep waiting.
            self.pending = (stamp, msg, self.pending[2])
        else:
            if self.pending is not None:
                self._send(*self.pending[:2])     # a newer state: the older P1 goes alone
            self.pending = (stamp, msg, time.monotonic())

    def _on_p2(self, msg: JointState) -> None:
        stamp = rm.stamp_ns(msg.header.stamp)
        if not self._believable('p2', stamp):
            return
        try:
            self.mux.add_p2(stamp, list(msg.name), list(msg.effort))
        except MuxInputError as err:
            self.get_logger().error(f'refused /garic/torque: {err}', throttle_duration_sec=1.0)
            return
        self.policy.suspect = False
        if self.pending is not None and self.pending[0] == stamp:
            self._send(*self.pending[:2])

    def _p2_publishers(self) -> int:
        return self.count_publishers(topics.in_namespace(topics.GARIC_TORQUE))

    def _flush_late(self) -> None:
        if self.pending is None:
            return
        waited = time.monotonic() - self.pending[2]
        if self.policy.lockstep:
            if self._p2_publishers() == 0:
                self.mux.counters['p2_absent'] += 1
                self.get_logger().warning('/garic/torque has no publisher any more: sending P1 '
                                          'alone')
                self._send(*self.pending[:2])
            elif waited > LOCKSTEP_WAIT_REPORT_S:
                # Only said, never acted on: in lockstep the command must not depend on time.
                self.get_logger().warning(
                    f'lockstep: waiting {waited:.1f} s for the /garic/torque of the state '
                    f'stamped {self.pending[0] * 1e-9:.3f} s', throttle_duration_sec=5.0)
            return
        if waited > self.p['garic_wait_s']:
            self.mux.counters['p2_late'] += 1
            self.policy.suspect = True
            self._send(*self.pending[:2])

    def _send(self, stamp: int, msg: JointState) -> None:
        if self.pending is not None and self.pending[0] == stamp:
            self.pending = None
        try:
            tau = self.mux.combine(stamp, list(msg.name), list(msg.effort))
        except MuxInputError as err:
            self.get_logger().error(f'refused /tracking/torque: {err}', throttle_duration_sec=1.0)
            return
        if not self.mux.has_p2(stamp) and not self.said_p1_only:
            self.said_p1_only = True
            self.get_logger().info('no /garic/torque for this state: sending P1 alone')
        self.pub.publish(wire.efforts(stamp, JOINT_NAMES, tau))

    def _publish_diagnostics(self) -> None:
        c = self.mux.counters
        warnings = [f'{k} {c[k]}' for k in ('rejected_p1', 'rejected_p2', 'p2_late', 'p1_future',
                                            'p1_stale', 'p2_future', 'p2_stale', 'clock_back',
                                            'p2_absent')
                    if c[k]]
        now_ns = self.get_clock().now().nanoseconds
        self.pub_diag.publish(rm.diagnostics_msg(now_ns, 'torque_mux', c, {}, warnings))


def main(args=None) -> int:
    """Entry point of ``ros2 run biped_garic torque_mux``."""
    return run_node(TorqueMuxNode, 'torque_mux', args)


if __name__ == '__main__':
    sys.exit(main())
