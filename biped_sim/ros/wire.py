"""The graph's per-period messages as CDR bytes, without rclpy's Python message objects.

Moving a message between two rclpy processes here costs ~0.19 ms of CPU on each side, of
which rclpy's conversion between Python message objects and C structures is about 0.08 ms
(a JointState: 18 name strings, three float arrays, a nested header; bench/dds_cost.py). The
nodes therefore publish the serialized message itself (`Publisher.publish(bytes)`) and take
what they receive as bytes (a raw subscription), with the standard types on the wire: a
``ros2 topic echo`` or a bag sees the same messages, byte for byte.

- Encoders (`joint_state`, `joint_values`, `wrenches`, `imu`, `odometry`, `clock`, `efforts`,
  `torque`, `reference`, `point`, `vector`) return bytes that rclpy deserializes to the message
  that `biped_sim.ros.messages` builds from the same values (test/test_wire.py checks it; only the
  padding bytes, which the middleware leaves unset, may differ from `serialize_message`'s).
- Decoders (`DECODERS`, through `decode`) return a read-only view with the message's field
  names (``view.header.stamp.sec``, ``view.wrench.force.z``, ``view.position`` as a numpy
  array), which the nodes read as they would the message. Bytes this reader does not parse
  (another layout, a truncated buffer) go to rclpy's `deserialize_message` and arrive as the
  message itself.

The encoding is plain little-endian CDR (XCDR1), which every ROS 2 Jazzy middleware uses for
these types; `FAST` is False, and everything goes through rclpy's own path, if this process's
middleware serializes a probe message otherwise.
"""

from collections import namedtuple
import struct
from typing import Any, Callable, Dict, Sequence

from biped_sim.model.description import BASE_LINK, JOINT_NAMES, SOLE_FRAMES
from biped_sim.model.transforms import rotation_from_quat
from biped_sim.physics.robot_state import RobotState
from biped_sim.ros import messages as rm
from biped_sim.ros import topics
from geometry_msgs.msg import PointStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

#: CDR, little endian, no options: the serialized payload's first four bytes.
ENCAPSULATION = b'\x00\x01\x00\x00'

Stamp = namedtuple('Stamp', 'sec nanosec')
Header = namedtuple('Header', 'stamp frame_id')
Vec3 = namedtuple('Vec3', 'x y z')
Quat = namedtuple('Quat', 'x y z w')
JointStateView = namedtuple('JointStateView', 'header name position velocity effort')
Wrench = namedtuple('Wrench', 'force torque')
WrenchView = namedtuple('WrenchView', 'header wrench')
ImuView = namedtuple('ImuView', 'header orientation angular_velocity linear_acceleration')
Pose = namedtuple('Pose', 'position orientation')
Twist = namedtuple('Twist', 'linear angular')
WithCovariance = namedtuple('WithCovariance', 'pose twist')
OdometryView = namedtuple('OdometryView', 'header child_frame_id pose twist')
PointView = namedtuple('PointView', 'header point')
ClockView = namedtuple('ClockView', 'clock')

_I32_U32 = struct.Struct('<iI')
_U32 = struct.Struct('<I')
_F64x3 = struct.Struct('<3d')
_F64x4 = struct.Struct('<4d')
_F64x6 = struct.Struct('<6d')


class _Writer:
    """Appends CDR fields to a bytearray, aligned relative to the payload's start."""

    __slots__ = ('buf',)

    def __init__(self):
        self.buf = bytearray(ENCAPSULATION)

    def align(self, n: int) -> None:
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += b'\x00' * pad

    def header(self, t_ns: int, frame_id_cdr: bytes) -> None:
        """Append the stamp and a frame id already encoded by `_string` (4-aligned here)."""
        self.buf += _I32_U32.pack(t_ns // 1_000_000_000, t_ns % 1_000_000_000)
        self.buf += frame_id_cdr

    def raw(self, data: bytes, alignment: int) -> None:
        self.align(alignment)
        self.buf += data

    def doubles(self, values) -> None:
        """Append a float64 sequence: its count, then the values 8-aligned."""
        values = np.asarray(values, dtype='<f8').ravel()
        self.align(4)
        self.buf += _U32.pack(values.size)
        if values.size:
            self.align(8)
            self.buf += values.tobytes()


def _string(text: str) -> bytes:
    """Return a CDR string (4-aligned): its length with the NUL, the bytes, the NUL, padding."""
    data = text.encode('utf-8') + b'\x00'
    return _U32.pack(len(data)) + data + b'\x00' * (-len(data) % 4)


def _strings(texts: Sequence[str]) -> bytes:
    """Return a CDR sequence of strings (position independent: every part is 4-aligned)."""
    return _U32.pack(len(texts)) + b''.join(_string(t) for t in texts)


_EMPTY = _string('')
_FRAMES = {f: _string(f) for f in (*SOLE_FRAMES.values(), topics.IMU_FRAME, topics.WORLD_FRAME,
                                   BASE_LINK)}
JOINT_NAMES_TUPLE = tuple(JOINT_NAMES)
_JOINT_NAMES_CDR = _strings(JOINT_NAMES)
_NAMES = {JOINT_NAMES_TUPLE: _JOINT_NAMES_CDR}
_COV3 = np.array(rm._COV3, dtype='<f8').tobytes()
_COV6 = np.array(rm._COV6, dtype='<f8').tobytes()


def _frame(frame_id: str) -> bytes:
    cdr = _FRAMES.get(frame_id)
    return cdr if cdr is not None else _string(frame_id)


def _names(names: Sequence[str]) -> bytes:
    key = tuple(names)
    cdr = _NAMES.get(key)
    if cdr is None:
        cdr = _strings(key)
        if len(_NAMES) < 64:             # a bounded cache: GARIC's P2 names repeat
            _NAMES[key] = cdr
    return cdr


def _joint_state_bytes(t_ns: int, names: Sequence[str], position=(), velocity=(),
                       effort=()) -> bytes:
    w = _Writer()
    w.header(t_ns, _EMPTY)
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
    if not FAST:
        return rm.joint_state_msg(state, t_ns)
    return _joint_state_bytes(t_ns, JOINT_NAMES, state.q_rad, state.qd_rad_s,
                              state.tau_applied_nm)


def efforts(t_ns: int, names: Sequence[str], effort: Sequence[float]):
    """Return a torque command or contribution (`messages.torque_msg`), serialized."""
    if not FAST:
        return rm.torque_msg(rm.time_msg(t_ns), dict(zip(names, effort)))
    return _joint_state_bytes(t_ns, names, effort=effort)


def torque(t_ns: int, tau_by_name: Dict[str, float]):
    """Return a torque contribution by joint name (`messages.torque_msg`), serialized."""
    return efforts(t_ns, list(tau_by_name), list(tau_by_name.values()))


def reference(t_ns: int, q_rad, qd_rad_s):
    """Return the tracking reference q0, q0_dot (`messages.reference_msg`), serialized."""
    if not FAST:
        return rm.reference_msg(rm.time_msg(t_ns), q_rad, qd_rad_s)
    return _joint_state_bytes(t_ns, JOINT_NAMES, q_rad, qd_rad_s)


def wrenches(state: RobotState, t_ns: int) -> Dict[str, Any]:
    """Return the sole wrenches of `state` by side (`messages.wrench_msgs`), serialized."""
    if not FAST:
        return rm.wrench_msgs(state, t_ns)
    out = {}
    for side, wr in state.sole_wrenches.items():
        w = _Writer()
        w.header(t_ns, _frame(SOLE_FRAMES[side]))
        w.align(8)
        w.buf += _F64x6.pack(*wr.force_n, *wr.torque_nm)
        out[side] = bytes(w.buf)
    return out


def imu(state: RobotState, t_ns: int):
    """Return /imu of `state` (`messages.imu_msg`), serialized."""
    if not FAST:
        return rm.imu_msg(state, t_ns)
    w = _Writer()
    w.header(t_ns, _frame(topics.IMU_FRAME))
    w.align(8)
    w.buf += _F64x4.pack(*state.trunk_quat_world_xyzw) + _COV3
    w.buf += _F64x3.pack(*state.trunk_angular_velocity_trunk_rad_s) + _COV3
    w.buf += _F64x3.pack(*state.trunk_specific_force_trunk_m_s2) + _COV3
    return bytes(w.buf)


def odometry(state: RobotState, t_ns: int):
    """Return /ground_truth/odom of `state` (`messages.odom_msg`), serialized."""
    if not FAST:
        return rm.odom_msg(state, t_ns)
    q = state.base_quat_world_xyzw
    rot_t = rotation_from_quat(q).T
    w = _Writer()
    w.header(t_ns, _frame(topics.WORLD_FRAME))
    w.raw(_frame(BASE_LINK), 4)
    w.align(8)
    w.buf += _F64x3.pack(*state.base_position_world_m) + _F64x4.pack(*q) + _COV6
    w.buf += _F64x6.pack(*(rot_t @ state.base_linear_velocity_world_m_s),
                         *(rot_t @ state.base_angular_velocity_world_rad_s)) + _COV6
    return bytes(w.buf)


def clock(t_ns: int):
    """Return /clock at `t_ns` (`messages.clock_msg`), serialized."""
    if not FAST:
        return rm.clock_msg(t_ns)
    return ENCAPSULATION + _I32_U32.pack(t_ns // 1_000_000_000, t_ns % 1_000_000_000)


def _xyz_bytes(t_ns: int, frame_id: str, xyz: Sequence[float]) -> bytes:
    w = _Writer()
    w.header(t_ns, _frame(frame_id))
    w.align(8)
    w.buf += _F64x3.pack(*xyz)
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


class _Reader:
    """Reads CDR fields from bytes, aligned relative to the payload's start; raises ValueError."""

    __slots__ = ('data', 'pos')

    def __init__(self, data: bytes):
        if data[:4] != ENCAPSULATION:
            raise ValueError('not little-endian plain CDR')
        self.data, self.pos = data, 4

    def align(self, n: int) -> None:
        self.pos += -(self.pos - 4) % n

    def u32(self) -> int:
        self.align(4)
        (value,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return value

    def header(self) -> Header:
        self.align(4)
        sec, nanosec = _I32_U32.unpack_from(self.data, self.pos)
        self.pos += 8
        return Header(Stamp(sec, nanosec), self.string())

    def string(self) -> str:
        n = self.u32()
        end = self.pos + n
        if n == 0 or end > len(self.data) or self.data[end - 1] != 0:
            raise ValueError('a malformed string')
        text = self.data[self.pos:end - 1].decode('utf-8')
        self.pos = end
        return text

    def names(self) -> tuple:
        """Read a sequence of strings (a tuple)."""
        self.align(4)
        if self.data.startswith(_JOINT_NAMES_CDR, self.pos):     # what our publishers send
            self.pos += len(_JOINT_NAMES_CDR)
            return JOINT_NAMES_TUPLE
        count = self.u32()
        return tuple(self.string() for _ in range(count))

    def doubles(self, count: int = -1) -> np.ndarray:
        """Read a float64 sequence (`count` < 0) or array of `count` (a read-only array)."""
        if count < 0:
            count = self.u32()
        if count:
            self.align(8)
        end = self.pos + 8 * count
        if end > len(self.data):
            raise ValueError('a truncated array')
        out = np.frombuffer(self.data, '<f8', count, self.pos)
        self.pos = end
        return out

    def vec3(self) -> Vec3:
        return Vec3(*self.doubles(3).tolist())

    def quat(self) -> Quat:
        return Quat(*self.doubles(4).tolist())

    def done(self) -> None:
        if len(self.data) - self.pos > 8:    # rclpy's own serialization ends 8 bytes later
            raise ValueError('trailing bytes')


def _read_joint_state(r: _Reader) -> JointStateView:
    return JointStateView(r.header(), r.names(), r.doubles(), r.doubles(), r.doubles())


def _read_wrench(r: _Reader) -> WrenchView:
    return WrenchView(r.header(), Wrench(r.vec3(), r.vec3()))


def _read_imu(r: _Reader) -> ImuView:
    header, orientation = r.header(), r.quat()
    r.doubles(9)
    angular = r.vec3()
    r.doubles(9)
    linear = r.vec3()
    r.doubles(9)
    return ImuView(header, orientation, angular, linear)


def _read_odometry(r: _Reader) -> OdometryView:
    header, child = r.header(), r.string()
    pose = Pose(r.vec3(), r.quat())
    r.doubles(36)
    twist = Twist(r.vec3(), r.vec3())
    r.doubles(36)
    return OdometryView(header, child, WithCovariance(pose, None), WithCovariance(None, twist))


def _read_point(r: _Reader) -> PointView:
    return PointView(r.header(), r.vec3())


def _read_clock(r: _Reader) -> ClockView:
    r.align(4)
    sec, nanosec = _I32_U32.unpack_from(r.data, r.pos)
    r.pos += 8
    return ClockView(Stamp(sec, nanosec))


#: The message types the graph's nodes take as bytes, with their readers.
READERS: Dict[Any, Callable[[_Reader], Any]] = {
    JointState: _read_joint_state, WrenchStamped: _read_wrench, Imu: _read_imu,
    Odometry: _read_odometry, PointStamped: _read_point, Clock: _read_clock}


def decode(msg_type: Any, data: bytes):
    """Return a view of serialized `data` of `msg_type`, or the message rclpy deserializes.

    Raises whatever `deserialize_message` raises for bytes neither can read.
    """
    read = READERS.get(msg_type) if FAST else None
    if read is not None:
        try:
            r = _Reader(data)
            view = read(r)
            r.done()
            return view
        except (ValueError, struct.error, UnicodeDecodeError, IndexError):
            pass
    return deserialize_message(data, msg_type)


def _probe() -> bool:
    """Return whether this middleware reads and writes CDR as this module does."""
    state_bytes = _joint_state_bytes(1_500_000_007, ('a', 'bc'), (1.0, -2.0), (3.0,), ())
    msg = JointState(name=['a', 'bc'], position=[1.0, -2.0], velocity=[3.0])
    msg.header.stamp = rm.time_msg(1_500_000_007)
    vec = Vector3Stamped()
    vec.header.stamp, vec.header.frame_id = rm.time_msg(7), 'f'
    vec.vector.x, vec.vector.y, vec.vector.z = 1.0, 2.0, 3.0
    try:
        return (deserialize_message(state_bytes, JointState) == msg
                and deserialize_message(_xyz_bytes(7, 'f', (1.0, 2.0, 3.0)),
                                        Vector3Stamped) == vec
                and _read_joint_state(_Reader(serialize_message(msg))).position.tolist()
                == [1.0, -2.0])
    except Exception:          # no middleware loaded: rclpy's own path only
        return False


#: Whether the fast path is on (this process's middleware writes CDR as `_Writer` does).
FAST = True
FAST = _probe()
