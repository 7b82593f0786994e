"""The torque mux node: /joint_torque_cmd = /tracking/torque (P1) + /garic/torque (P2).

``ros2 run biped_garic torque_mux``. P1 and P2 answering the same state are summed by joint name.
While a GARIC node is alive (a P2 within `garic_stale_s` of sim time), P1 waits up to
`garic_wait_s` of wall time for its P2; without one, P1 goes out alone (logged once). A missing
P1 sends nothing: the simulator's safe fallback takes over. Malformed or non-finite inputs are
refused with a logged error; everything is counted on /diagnostics.
"""

import sys
import time

from biped_control.torque_mux import MuxInputError, TorqueMux
from biped_sim import ros_messages as rm
from biped_sim import topics
from biped_sim.description import JOINT_NAMES
from biped_sim.params import ParamSpec, SHARED_PARAMS
from biped_sim.ros_io import make_publisher, make_subscription, make_timer
from biped_sim.ros_main import run_node
from biped_sim.ros_params import declare_validated
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

MUX_PARAMS = SHARED_PARAMS + (
    ParamSpec('garic_wait_s', 0.05, 'float',
              'Wall time P1 waits for the P2 of its state while GARIC is alive [s].', 0.0, 5.0),
    ParamSpec('garic_stale_s', 0.1, 'float',
              'GARIC counts as absent when its last P2 is older than this, in sim time [s].',
              0.0, 60.0),
)


class TorqueMuxNode(Node):
    """Thin ROS wrapper around `TorqueMux`."""

    def __init__(self, **kwargs):
        """Declare parameters and wire the topics."""
        super().__init__('torque_mux', **kwargs)
        self.p = declare_validated(self, MUX_PARAMS)
        self.mux = TorqueMux()
        self.pending = None          # (stamp, msg, wall time) of a P1 waiting for its P2
        self.said_p1_only = False
        self.pub = make_publisher(self, JointState, topics.JOINT_TORQUE_CMD, 10)
        self.pub_diag = make_publisher(self, DiagnosticArray, topics.DIAGNOSTICS, 10)
        make_subscription(self, JointState, topics.TRACKING_TORQUE, self._on_p1, 10)
        make_subscription(self, JointState, topics.GARIC_TORQUE, self._on_p2, 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        make_timer(self, 0.005, self._flush_late, steady)
        make_timer(self, 1.0, self._publish_diagnostics, steady)

    def _garic_alive(self, stamp_ns: int) -> bool:
        last = self.mux.latest_p2_stamp()
        return last is not None and stamp_ns - last <= rm.seconds_to_ns(self.p['garic_stale_s'])

    def _on_p1(self, msg: JointState) -> None:
        stamp = rm.stamp_ns(msg.header.stamp)
        if self.mux.has_p2(stamp) or not self._garic_alive(stamp):
            self._send(stamp, msg)
        else:
            if self.pending is not None:
                self._send(*self.pending[:2])
            self.pending = (stamp, msg, time.monotonic())

    def _on_p2(self, msg: JointState) -> None:
        stamp = rm.stamp_ns(msg.header.stamp)
        try:
            self.mux.add_p2(stamp, list(msg.name), list(msg.effort))
        except MuxInputError as err:
            self.get_logger().error(f'refused /garic/torque: {err}', throttle_duration_sec=1.0)
            return
        if self.pending is not None and self.pending[0] == stamp:
            self._send(*self.pending[:2])

    def _flush_late(self) -> None:
        waited = time.monotonic() - self.pending[2] if self.pending is not None else 0.0
        if self.pending is not None and waited > self.p['garic_wait_s']:
            self.mux.counters['p2_late'] += 1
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
        self.pub.publish(JointState(header=msg.header, name=list(JOINT_NAMES),
                                    effort=tau.tolist()))

    def _publish_diagnostics(self) -> None:
        c = self.mux.counters
        warnings = [f'{k} {c[k]}' for k in ('rejected_p1', 'rejected_p2', 'p2_late') if c[k]]
        self.pub_diag.publish(rm.diagnostics_msg(0, 'torque_mux', c, {}, warnings))


def main(args=None) -> int:
    """Entry point of ``ros2 run biped_garic torque_mux``."""
    return run_node(TorqueMuxNode, 'torque_mux', args)


if __name__ == '__main__':
    sys.exit(main())
