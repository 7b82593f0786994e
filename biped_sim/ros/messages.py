"""Conversions between the simulator core's records and ROS messages."""

from typing import Dict, Iterable, List, Sequence, Tuple

from biped_sim.model.description import BASE_LINK, JOINT_NAMES, SOLE_FRAMES
from biped_sim.model.transforms import rotation_from_quat
from biped_sim.physics.push import Push
from biped_sim.physics.robot_state import RobotState
from biped_sim.ros import topics
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState


def time_msg(t_ns: int) -> Time:
    """Return a builtin_interfaces/Time for `t_ns` nanoseconds."""
    return Time(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))


def stamp_ns(stamp: Time) -> int:
    """Return the nanoseconds of a builtin_interfaces/Time."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def zmp_error_by_stamp(zmp_msgs: Iterable, nominal_msgs: Iterable
                       ) -> Tuple[List[int], np.ndarray]:
    """Return the stamps that /zmp and /zmp/nominal both have, and /zmp - nominal there.

    Args:
        zmp_msgs: PointStamped messages of /zmp.
        nominal_msgs: PointStamped messages of /zmp/nominal.

    Returns:
        (sorted stamps [ns], (K, 2) errors in x and y [m]).
    """
    zmp = {stamp_ns(m.header.stamp): m.point for m in zmp_msgs}
    nominal = {stamp_ns(m.header.stamp): m.point for m in nominal_msgs}
    both = sorted(set(zmp) & set(nominal))
    err = np.array([[zmp[s].x - nominal[s].x, zmp[s].y - nominal[s].y] for s in both])
    return both, err.reshape(-1, 2)


def seconds_to_ns(t_s: float) -> int:
    """Round sim seconds to integer nanoseconds (stamps compare exactly in lockstep)."""
    return int(round(t_s * 1e9))


def clock_msg(t_ns: int) -> Clock:
    """/clock message for sim time `t_ns`."""
    return Clock(clock=time_msg(t_ns))


def joint_state_msg(state: RobotState, t_ns: int) -> JointState:
    """/joint_states: the 18 joints' position [rad], velocity [rad/s] and applied effort [N m]."""
    msg = JointState()
    msg.header.stamp = time_msg(t_ns)
    msg.name = list(JOINT_NAMES)
    msg.position = state.q_rad.tolist()
    msg.velocity = state.qd_rad_s.tolist()
    msg.effort = state.tau_applied_nm.tolist()
    return msg


def wrench_msgs(state: RobotState, t_ns: int) -> Dict[str, WrenchStamped]:
    """Sole wrenches, ground on foot, at the sole centre in the sole frame."""
    out = {}
    for side, w in state.sole_wrenches.items():
        msg = WrenchStamped()
        msg.header.stamp = time_msg(t_ns)
        msg.header.frame_id = SOLE_FRAMES[side]
        f, tq = w.force_n, w.torque_nm
        msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in f)
        msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = (float(v) for v in tq)
        out[side] = msg
    return out


def push_msg(push: Push) -> WrenchStamped:
    """Return the /biped_sim/push message of a push (frame = its link, stamp = its start)."""
    msg = WrenchStamped()
    msg.header.stamp = time_msg(push.start_ns)
    msg.header.frame_id = push.link
    w = msg.wrench
    w.force.x, w.force.y, w.force.z = (float(v) for v in push.force_n)
    w.torque.x, w.torque.y, w.torque.z = (float(v) for v in push.torque_nm)
    return msg


def imu_msg(state: RobotState, t_ns: int) -> Imu:
    """/imu on the trunk: world orientation; angular velocity and specific force in trunk axes.

    The covariances are `EXACT_VARIANCE` on the diagonal (the simulated sensor is exact).
    """
    msg = Imu()
    msg.header.stamp = time_msg(t_ns)
    msg.header.frame_id = topics.IMU_FRAME
    q = state.trunk_quat_world_xyzw
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = (
        float(v) for v in q)
    w = state.trunk_angular_velocity_trunk_rad_s
    a = state.trunk_specific_force_trunk_m_s2
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = (float(v) for v in w)
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = (
        float(v) for v in a)
    # Exact simulated readings: a tiny diagonal, not zeros ("unknown") nor -1 ("not provided").
    msg.orientation_covariance = COV3
    msg.angular_velocity_covariance = COV3
    msg.linear_acceleration_covariance = COV3
    return msg


#: The simulator's sensors are exact up to float64 rounding: a small diagonal covariance says
#: "known very well", where all zeros would read as "unknown" (sensor_msgs/Imu's convention).
EXACT_VARIANCE = 1e-12


def _diagonal(n: int) -> List[float]:
    return [EXACT_VARIANCE if i % (n + 1) == 0 else 0.0 for i in range(n * n)]


#: The covariances of /imu (3 x 3) and /ground_truth/odom (6 x 6), row-major.
COV3, COV6 = _diagonal(3), _diagonal(6)


def base_twist_base(state: RobotState) -> Tuple[np.ndarray, np.ndarray]:
    """Return the pelvis's linear [m/s] and angular [rad/s] velocity in the pelvis frame."""
    rot_t = rotation_from_quat(state.base_quat_world_xyzw).T
    return (rot_t @ state.base_linear_velocity_world_m_s,
            rot_t @ state.base_angular_velocity_world_rad_s)


def odom_msg(state: RobotState, t_ns: int) -> Odometry:
    """/ground_truth/odom: pelvis pose in world; twist in the pelvis frame (REP 105 convention).

    Ground truth: pose and twist covariances are `EXACT_VARIANCE` on the diagonal.
    """
    msg = Odometry()
    msg.header.stamp = time_msg(t_ns)
    msg.header.frame_id = topics.WORLD_FRAME
    msg.child_frame_id = BASE_LINK
    p, q = state.base_position_world_m, state.base_quat_world_xyzw
    pose = msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in p)
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (
        float(v) for v in q)
    v, w = base_twist_base(state)
    tw = msg.twist.twist
    tw.linear.x, tw.linear.y, tw.linear.z = (float(x) for x in v)
    tw.angular.x, tw.angular.y, tw.angular.z = (float(x) for x in w)
    msg.pose.covariance = COV6
    msg.twist.covariance = COV6
    return msg


def diagnostics_msg(t_ns: int, name: str, counters: Dict[str, int], extra: Dict[str, str],
                    warnings: List[str], hardware_id: str = '') -> DiagnosticArray:
    """Build a DiagnosticArray with one status holding `counters` and `extra` as key/values.

    `hardware_id` names what is diagnosed (default: `name`); stamp it with the publishing
    node's clock (`t_ns`).
    """
    status = DiagnosticStatus(name=name, hardware_id=hardware_id or name)
    status.level = DiagnosticStatus.WARN if warnings else DiagnosticStatus.OK
    status.message = '; '.join(warnings) if warnings else 'ok'
    status.values = ([KeyValue(key=k, value=str(v)) for k, v in sorted(counters.items())]
                     + [KeyValue(key=k, value=str(v)) for k, v in extra.items()])
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = time_msg(t_ns)
    return msg


def diagnostic_values(msg: DiagnosticArray, name: str) -> Dict[str, str]:
    """Return the key/values of the status called `name` in a DiagnosticArray ({} if absent)."""
    for status in msg.status:
        if status.name == name:
            return {kv.key: kv.value for kv in status.values}
    return {}


def point_msg(stamp: Time, xyz: Sequence[float], frame_id: str = topics.WORLD_FRAME
              ) -> PointStamped:
    """Return a PointStamped of (x, y) or (x, y, z) [m] (/zmp, /zmp/nominal, /zmp/stance)."""
    msg = PointStamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.point.x, msg.point.y = float(xyz[0]), float(xyz[1])
    msg.point.z = float(xyz[2]) if len(xyz) > 2 else 0.0
    return msg


def vector_msg(stamp: Time, xyz: Sequence[float]) -> Vector3Stamped:
    """Return a Vector3Stamped (the /garic/* signals; see `topics`)."""
    msg = Vector3Stamped()
    msg.header.stamp = stamp
    msg.vector.x, msg.vector.y, msg.vector.z = (float(v) for v in xyz)
    return msg


def reference_msg(stamp: Time, q_rad: Sequence[float], qd_rad_s: Sequence[float]) -> JointState:
    """Return /tracking/reference: q0 in `position`, q0_dot in `velocity`, all 18 joints."""
    msg = JointState(name=list(JOINT_NAMES), position=[float(v) for v in q_rad],
                     velocity=[float(v) for v in qd_rad_s])
    msg.header.stamp = stamp
    return msg


def torque_msg(stamp: Time, tau_by_name: Dict[str, float]) -> JointState:
    """Return a torque command or contribution (JointState names + effort [N m])."""
    msg = JointState(name=list(tau_by_name), effort=[float(v) for v in tau_by_name.values()])
    msg.header.stamp = stamp
    return msg
