"""The ZMP estimator node: the ZMP from the sole force/torque sensors.

``ros2 run biped_garic zmp_estimator``. Publishes /zmp (PointStamped, world) and /zmp/stance
(PointStamped in the frame of the more loaded sole, l_sole or r_sole), by the step the study
calls too (`measured_zmp.ZmpEstimator`). The sole poses come from the joint angles (Pinocchio
kinematics) and, for the world frame only, the base pose of /ground_truth/odom (a real robot
would use its kinematic odometry there). A sole counts above the shared `contact_threshold_n`.
No loaded sole: nothing
is published for that instant, and /diagnostics counts it. A non-finite joint angle, odometry
pose or sole wrench publishes nothing either (counted as malformed), nor do finite inputs whose
ZMP overflows: the node never publishes a non-finite ZMP. A negative normal force and a CoP
outside its sole are counted (the ZMP is still published: a CoP just past the edge happens
while a foot tips).
"""

import sys

from biped_control.dynamics.measured_zmp import ZmpEstimator
from biped_control.nodes.stamp_sync import StampSync
from biped_sim.model.description import JOINT_NAMES, SOLE_FRAMES, sole_size_m
from biped_sim.physics.sole_wrench import foot_cop_m
from biped_sim.ros import messages as rm
from biped_sim.ros import topics, wire
from biped_sim.ros.declare import declare_validated
from biped_sim.ros.node_main import run_node
from biped_sim.ros.param_specs import SHARED_PARAMS
from biped_sim.ros.pubsub import make_publisher, make_subscription, make_timer
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState

ZMP_PARAMS = SHARED_PARAMS


class ZmpEstimatorNode(Node):
    """Thin ROS wrapper around `estimate_zmp`."""

    def __init__(self, **kwargs):
        """Declare parameters and wire the topics."""
        super().__init__('zmp_estimator', **kwargs)
        self.p = declare_validated(self, ZMP_PARAMS)
        self.core = ZmpEstimator(self.p['contact_threshold_n'])
        self.sync = StampSync(('joints', 'odom', 'left', 'right'))
        self.counters = {'published': 0, 'no_contact': 0, 'malformed': 0,
                         'negative_normal_force': 0, 'cop_outside_sole': 0}
        self._sole_half_m = np.array(sole_size_m()) / 2.0
        self.pub_zmp = make_publisher(self, PointStamped, topics.ZMP, 10)
        self.pub_stance = make_publisher(self, PointStamped, topics.ZMP_STANCE, 10)
        self.pub_diag = make_publisher(self, DiagnosticArray, topics.DIAGNOSTICS, 10)
        make_subscription(self, JointState, topics.JOINT_STATES,
                          lambda m: self._on('joints', m), 10, view=True)
        make_subscription(self, Odometry, topics.GROUND_TRUTH_ODOM,
                          lambda m: self._on('odom', m), 10, view=True)
        for side, name in topics.FOOT_WRENCH.items():
            make_subscription(self, WrenchStamped, name,
                              lambda m, s=side: self._on(s, m), 10, view=True)
        make_timer(self, 1.0, self._publish_diagnostics)
        self.get_logger().info(
            'ZMP of the sole wrenches, sole poses from the joint states and the odometry; a sole '
            f"counts above {self.p['contact_threshold_n']:g} N")

    def _on(self, key: str, msg) -> None:
        stamp = rm.stamp_ns(msg.header.stamp)
        full = self.sync.add(stamp, key, msg)
        if full is None:
            return
        js, pose = full['joints'], full['odom'].pose.pose
        position = [pose.position.x, pose.position.y, pose.position.z]
        quat = np.array([pose.orientation.x, pose.orientation.y, pose.orientation.z,
                         pose.orientation.w])
        wrench_values = [getattr(getattr(full[s].wrench, part), axis)
                         for s in ('left', 'right') for part in ('force', 'torque')
                         for axis in 'xyz']
        if (list(js.name) != list(JOINT_NAMES) or len(js.position) != len(JOINT_NAMES)
                or not np.all(np.isfinite(js.position))
                or not np.all(np.isfinite(position)) or not np.all(np.isfinite(quat))
                or not np.linalg.norm(quat) > 0.5 or not np.all(np.isfinite(wrench_values))):
            self.counters['malformed'] += 1
            self.get_logger().error('malformed /joint_states, /ground_truth/odom or sole '
                                    'wrench (a name, a non-finite value or a zero '
                                    'quaternion): no ZMP', throttle_duration_sec=1.0)
            return
        wrenches = {s: (np.array([full[s].wrench.force.x, full[s].wrench.force.y,
                                  full[s].wrench.force.z]),
                        np.array([full[s].wrench.torque.x, full[s].wrench.torque.y,
                                  full[s].wrench.torque.z])) for s in ('left', 'right')}
        self._flag(wrenches)
        est = self.core.estimate(position, quat, js.position, wrenches)
        if est.zmp_m is None:
            self.counters['no_contact'] += 1
            self.get_logger().warning('no sole loaded: no ZMP', throttle_duration_sec=1.0)
            return
        if not (np.all(np.isfinite(est.zmp_m)) and np.all(np.isfinite(est.zmp_stance_m))):
            # Finite but absurd inputs (a base 1e306 m up) overflow in the kinematics.
            self.counters['malformed'] += 1
            self.get_logger().error('implausible /joint_states, /ground_truth/odom or sole '
                                    'wrench (the ZMP comes out non-finite): no ZMP',
                                    throttle_duration_sec=1.0)
            return
        self.pub_zmp.publish(wire.point(stamp, est.zmp_m))
        self.pub_stance.publish(wire.point(stamp, est.zmp_stance_m, SOLE_FRAMES[est.stance]))
        self.counters['published'] += 1

    def _flag(self, wrenches) -> None:
        """Count a negative normal force and a CoP beyond its sole (1 mm tolerance)."""
        for force, torque in wrenches.values():
            if force[2] < 0.0:
                self.counters['negative_normal_force'] += 1
            cop = foot_cop_m(force, torque, self.p['contact_threshold_n'])
            if cop is not None and np.any(np.abs(cop) > self._sole_half_m + 1e-3):
                self.counters['cop_outside_sole'] += 1

    def _publish_diagnostics(self) -> None:
        warnings = ['no loaded sole'] if self.counters['no_contact'] else []
        warnings += [f'{k}: {self.counters[k]}' for k in
                     ('malformed', 'negative_normal_force', 'cop_outside_sole')
                     if self.counters[k]]
        now_ns = self.get_clock().now().nanoseconds
        self.pub_diag.publish(rm.diagnostics_msg(now_ns, 'zmp_estimator', self.counters, {},
                                                 warnings))


def main(args=None) -> int:
    """Entry point of ``ros2 run biped_garic zmp_estimator``."""
    return run_node(ZmpEstimatorNode, 'zmp_estimator', args)


if __name__ == '__main__':
    sys.exit(main())
