"""The graph's per-period messages as CDR bytes, without rclpy's Python message objects.

rclpy converts every message it publishes or takes between a Python object and a C structure:
for an Odometry (two 36-element covariances) 65 µs to serialize here, 56 µs to read
(`bench/wire_cost.py`; this module's 15 µs and 9 µs). The nodes therefore publish the
serialized message itself (`Publisher.publish(bytes)`) and take what they receive as bytes (a
raw subscription), with the standard types on the wire: a ``ros2 topic echo`` or a bag sees
the same messages (bench/RESULTS.md, "Graph real-time factor").

- Encoders (`joint_state`, `joint_values`, `wrenches`, `imu`, `odometry`, `clock`, `efforts`,
  `torque`, `reference`, `point`, `vector`) return bytes that rclpy deserializes to the message
  that `biped_sim.ros.messages` builds from the same values (test/test_wire.py checks it; only
  the padding bytes, which the middleware leaves unset, may differ from `serialize_message`'s).
- `decode` returns a read-only view with the message's field names (``view.header.stamp.sec``,
  ``view.wrench.force.z``, ``view.position`` as a numpy array that must not be written to),
  which the nodes read as they would the message. Bytes this reader does not take (another
  layout, a truncated buffer) go to rclpy's `deserialize_message` and arrive as the message.

The encoding is plain little-endian CDR (`cdr`), which the ROS 2 Jazzy middlewares use for
these types; `FAST` is False, and everything goes through rclpy's own path, if this process's
middleware does not read and write a probe message so.
"""

from collections import namedtuple
import struct
from typing import Any, Callable, Dict, Sequence

from biped_sim.model.description import BASE_LINK, JOINT_NAMES, SOLE_FRAMES
from biped_sim.physics.robot_state import RobotState
from biped_sim.ros import messages as rm
from biped_sim.ros import topics
from biped_sim.ros.cdr import (ENCAPSULATION, F64x3, F64x4, F64x6, Reader, string_cdr,
                               strings_cdr, Writer)
from geometry_msgs.msg import PointStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

Stamp = namedtuple('Stamp', 'sec nanosec')
Header = namedtuple('Header', 'stamp frame_id')
Vec3 = namedtuple('Vec3', 'x y z')
Quat = namedtuple('Quat', 'x y z w')
JointStateView = namedtuple('JointStateView', 'header name position velocity effort')
Wrench = namedtuple('Wrench', 'force torque')
WrenchView = namedtuple('WrenchView', 'header wrench')
ImuView = namedtuple('ImuView', 'header orientation orientation_covariance angular_velocity '
                                'angular_velocity_covariance linear_acceleration '
                                'linear_acceleration_covariance')
Pose = namedtuple('Pose', 'position orientation')
PoseWithCovariance = namedtuple('PoseWithCovariance', 'pose covariance')
Twist = namedtuple('Twist', 'linear angular')
TwistWithCovariance = namedtuple('TwistWithCovariance', 'twist covariance')
OdometryView = namedtuple('OdometryView', 'header child_frame_id pose twist')
PointView = namedtuple('PointView', 'header point')
ClockView = namedtuple('ClockView', 'clock')

_JOINT_NAMES_CDR = strings_cdr(JOINT_NAMES)
_NAMES = {JOINT_NAMES: _JOINT_NAMES_CDR}
_FRAMES = {f: string_cdr(f) for f in ('', *SOLE_FRAMES.values(), topics.IMU_FRAME,
                                      topics.WORLD_FRAME, BASE_LINK)}
_COV3 = np.array(rm.COV3, dtype='<f8').tobytes()
_COV6 = np.array(rm.COV6, dtype='<f8').tobytes()


def _frame(frame_id: str) -> bytes:
    cdr = _FRAMES.get(frame_id)
    return cdr if cdr is not None else string_cdr(frame_id)


def _names(names: Sequence[str]) -> bytes:
    key = tuple(names)
    cdr = _NAMES.get(key)
    if cdr is None:
        cdr = strings_cdr(key)
        if len(_NAMES) < 64:             # a bounded cache: GARIC's P2 names repeat
            _NAMES[key] = cdr
    return cdr


def _header(t_ns: int, frame_id: str) -> Writer:
    w = Writer()
    w.stamp(t_ns)
    w.raw(_frame(frame_id), 4)
    return w


def _joint_state_bytes(t_ns: int, names: Sequence[str], position=(), velocity=(),
                       effort=()) -> bytes:
    w = _header(t_ns, '')
    w.raw(_names(names), 4)
    w.doubles(position)
    w.doubles(velocity)
    w.doubles(effort)
    return bytes(w.buf)


def joint_values(t_ns: int, names: Sequence[str], position=(), velocity=(), effort=()):
    """Return a sensor_msgs/JointState of these names and values, serialized."""
    if not FAST:
        msg = JointState(name=list(names), position=[float(v) for v in position],
                         velocity=[float(v) for v in velocity],
                         effort=[float(v) for v in effort])
        msg.header.stamp = rm.time_msg(t_ns)
        return msg
    return _joint_state_bytes(t_ns, names, position, velocity, effort)


def joint_state(state: RobotState, t_ns: int):
    """Return /joint_states of `state` (`messages.joint_state_msg`), serialized."""
    return joint_values(t_ns, JOINT_NAMES, state.q_rad, state.qd_rad_s, state.tau_applied_nm)


def efforts(t_ns: int, names: Sequence[str], effort: Sequence[float]):
    """Return a torque command or contribution (`messages.torque_msg`), serialized."""
    return joint_values(t_ns, names, effort=effort)


def torque(t_ns: int, tau_by_name: Dict[str, float]):
    """Return a torque contribution by joint name (`messages.torque_msg`), serialized."""
    return joint_values(t_ns, list(tau_by_name), effort=list(tau_by_name.values()))


def p2(t_ns: int, tau_by_name: Dict[str, float], offset=None):
    """Return /garic/torque: P2 by joint name, with `offset` (dq0, dq0_dot) in position, velocity.

    `offset` (posture mode: one value per joint of `tau_by_name`, in its order) or None.
    """
    if offset is None:
        return torque(t_ns, tau_by_name)
    return joint_values(t_ns, list(tau_by_name), offset[0], offset[1],
                        list(tau_by_name.values()))


def reference(t_ns: int, q_rad, qd_rad_s):
    """Return the tracking reference q0, q0_dot (`messages.reference_msg`), serialized."""
    return joint_values(t_ns, JOINT_NAMES, q_rad, qd_rad_s)


def wrenches(state: RobotState, t_ns: int) -> Dict[str, Any]:
    """Return the sole wrenches of `state` by side (`messages.wrench_msgs`), serialized."""
    if not FAST:
        return rm.wrench_msgs(state, t_ns)
    out = {}
    for side, wr in state.sole_wrenches.items():
        w = _header(t_ns, SOLE_FRAMES[side])
        w.packed(F64x6, *wr.force_n, *wr.torque_nm)
        out[side] = bytes(w.buf)
    return out


def imu(state: RobotState, t_ns: int):
    """Return /imu of `state` (`messages.imu_msg`), serialized."""
    if not FAST:
        return rm.imu_msg(state, t_ns)
    w = _header(t_ns, topics.IMU_FRAME)
    w.packed(F64x4, *state.trunk_quat_world_xyzw)
    w.raw(_COV3, 8)
    w.packed(F64x3, *state.trunk_angular_velocity_trunk_rad_s)
    w.raw(_COV3, 8)
    w.packed(F64x3, *state.trunk_specific_force_trunk_m_s2)
    w.raw(_COV3, 8)
    return bytes(w.buf)


def odometry(state: RobotState, t_ns: int):
    """Return /ground_truth/odom of `state` (`messages.odom_msg`), serialized."""
    if not FAST:
        return rm.odom_msg(state, t_ns)
    w = _header(t_ns, topics.WORLD_FRAME)
    w.raw(_frame(BASE_LINK), 4)
    w.packed(F64x3, *state.base_position_world_m)
    w.packed(F64x4, *state.base_quat_world_xyzw)
    w.raw(_COV6, 8)
    w.packed(F64x6, *np.concatenate(rm.base_twist_base(state)))
    w.raw(_COV6, 8)
    return bytes(w.buf)


def clock(t_ns: int):
    """Return /clock at `t_ns` (`messages.clock_msg`), serialized."""
    if not FAST:
        return rm.clock_msg(t_ns)
    w = Writer()
    w.stamp(t_ns)
    return bytes(w.buf)


def _xyz_bytes(t_ns: int, frame_id: str, xyz: Sequence[float]) -> bytes:
    w = _header(t_ns, frame_id)
    w.packed(F64x3, *xyz)
    return bytes(w.buf)


def point(t_ns: int, xyz: Sequence[float], frame_id: str = topics.WORLD_FRAME):
    """Return a PointStamped of (x, y) or (x, y, z) (`messages.point_msg`), serialized."""
    if not FAST:
        return rm.point_msg(rm.time_msg(t_ns), xyz, frame_id)
    return _xyz_bytes(t_ns, frame_id, (xyz[0], xyz[1], xyz[2] if len(xyz) > 2 else 0.0))


def vector(t_ns: int, xyz: Sequence[float]):
    """Return a Vector3Stamped (`messages.vector_msg`), serialized."""
    if not FAST:
        return rm.vector_msg(rm.time_msg(t_ns), xyz)
    return _xyz_bytes(t_ns, '', xyz)


def _read_header(r: Reader) -> Header:
    return Header(Stamp(*r.stamp()), r.string())


def _read_vec3(r: Reader) -> Vec3:
    return Vec3(*r.packed(F64x3))


def _read_joint_state(r: Reader) -> JointStateView:
    header = _read_header(r)
    # What the graph's own publishers send: the 18 names as one block, compared at once.
    names = JOINT_NAMES if r.starts_with(_JOINT_NAMES_CDR) else r.strings()
    return JointStateView(header, names, r.doubles(), r.doubles(), r.doubles())


def _read_wrench(r: Reader) -> WrenchView:
    return WrenchView(_read_header(r), Wrench(_read_vec3(r), _read_vec3(r)))


def _read_imu(r: Reader) -> ImuView:
    return ImuView(_read_header(r), Quat(*r.packed(F64x4)), r.doubles(9), _read_vec3(r),
                   r.doubles(9), _read_vec3(r), r.doubles(9))


def _read_odometry(r: Reader) -> OdometryView:
    header, child = _read_header(r), r.string()
    pose = PoseWithCovariance(Pose(_read_vec3(r), Quat(*r.packed(F64x4))), r.doubles(36))
    twist = TwistWithCovariance(Twist(_read_vec3(r), _read_vec3(r)), r.doubles(36))
    return OdometryView(header, child, pose, twist)


def _read_point(r: Reader) -> PointView:
    return PointView(_read_header(r), _read_vec3(r))


def _read_clock(r: Reader) -> ClockView:
    return ClockView(Stamp(*r.stamp()))


#: The message types `decode` reads itself, with their readers.
READERS: Dict[Any, Callable[[Reader], Any]] = {
    JointState: _read_joint_state, WrenchStamped: _read_wrench, Imu: _read_imu,
    Odometry: _read_odometry, PointStamped: _read_point, Clock: _read_clock}


def decode(msg_type: Any, data: bytes):
    """Return a view of serialized `data` of `msg_type`, or the message rclpy deserializes.

    Raises whatever `deserialize_message` raises for bytes neither can read.
    """
    read = READERS.get(msg_type) if FAST else None
    if read is not None:
        try:
            r = Reader(data)
            view = read(r)
            r.done()
            return view
        except (ValueError, struct.error, UnicodeDecodeError):
            pass
    return deserialize_message(data, msg_type)


def _probe() -> bool:
    """Return whether this middleware reads and writes CDR as this module does."""
    msg = JointState(name=['a', 'bc'], position=[1.0, -2.0], velocity=[3.0])
    msg.header.stamp = rm.time_msg(1_500_000_007)
    vec = Vector3Stamped()
    vec.header.stamp, vec.header.frame_id = rm.time_msg(7), 'f'
    vec.vector.x, vec.vector.y, vec.vector.z = 1.0, 2.0, 3.0
    try:
        ours = _joint_state_bytes(1_500_000_007, ('a', 'bc'), (1.0, -2.0), (3.0,), ())
        theirs = serialize_message(msg)
        return (ours.startswith(ENCAPSULATION) and theirs.startswith(ENCAPSULATION)
                and deserialize_message(ours, JointState) == msg
                and deserialize_message(_xyz_bytes(7, 'f', (1.0, 2.0, 3.0)),
                                        Vector3Stamped) == vec
                and _read_joint_state(Reader(theirs)).position.tolist() == [1.0, -2.0])
    except Exception:          # no middleware to ask (rclpy's path then fails alike)
        return False


#: Whether the fast path is on (this process's middleware takes CDR as `cdr` writes it).
FAST = _probe()
