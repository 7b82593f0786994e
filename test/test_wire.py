"""The per-period messages as bytes (`biped_sim.ros.wire`) against rclpy's own serialization."""

from biped_sim.model.description import JOINT_NAMES, NUM_JOINTS
from biped_sim.physics.robot_state import RobotState, SoleWrench
from biped_sim.ros import messages as rm
from biped_sim.ros import wire
from geometry_msgs.msg import PointStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState


def random_state(rng: np.random.Generator) -> RobotState:
    """Return a state of random values (a unit quaternion where one is expected)."""
    def quat():
        q = rng.normal(size=4)
        return q / np.linalg.norm(q)
    sole = {s: SoleWrench(rng.normal(size=3) * 300, rng.normal(size=3) * 20, rng.normal(size=3),
                          quat()) for s in ('left', 'right')}
    n = NUM_JOINTS
    return RobotState(float(rng.uniform(0, 100)), rng.normal(size=n), rng.normal(size=n),
                      rng.normal(size=n) * 100, rng.normal(size=3), quat(), rng.normal(size=3),
                      rng.normal(size=3), quat(), rng.normal(size=3), rng.normal(size=3) * 10,
                      sole, False)


T_NS = (0, 2_000_000, 1_999_999_999, 123_456_789_012)


def test_the_fast_path_is_on_with_this_middleware():
    assert wire.FAST


@pytest.mark.parametrize('seed', range(4))
def test_the_encoders_give_the_messages_of_messages_py(seed):
    rng = np.random.default_rng(seed)
    state, t = random_state(rng), T_NS[seed]
    pairs = [(wire.joint_state(state, t), rm.joint_state_msg(state, t)),
             (wire.imu(state, t), rm.imu_msg(state, t)),
             (wire.odometry(state, t), rm.odom_msg(state, t)),
             (wire.clock(t), rm.clock_msg(t))]
    ours, theirs = wire.wrenches(state, t), rm.wrench_msgs(state, t)
    pairs += [(ours[s], theirs[s]) for s in ('left', 'right')]
    stamp = rm.time_msg(t)
    tau = {n: float(v) for n, v in zip(JOINT_NAMES[:7], rng.normal(size=7))}
    q, qd = rng.normal(size=NUM_JOINTS), rng.normal(size=NUM_JOINTS)
    pairs += [(wire.efforts(t, list(tau), list(tau.values())), rm.torque_msg(stamp, tau)),
              (wire.efforts(t, [], []), rm.torque_msg(stamp, {})),
              (wire.torque(t, tau), rm.torque_msg(stamp, tau)),
              (wire.joint_values(t, JOINT_NAMES, state.q_rad, state.qd_rad_s,
                                 state.tau_applied_nm), rm.joint_state_msg(state, t)),
              (wire.reference(t, q, qd), rm.reference_msg(stamp, q, qd)),
              (wire.point(t, (0.1, -0.2)), rm.point_msg(stamp, (0.1, -0.2))),
              (wire.point(t, (1.0, 2.0, 3.0), 'right_sole'),
               rm.point_msg(stamp, (1.0, 2.0, 3.0), 'right_sole')),
              (wire.vector(t, (1e-300, -np.inf, np.nan)),
               rm.vector_msg(stamp, (1e-300, -np.inf, np.nan)))]
    for data, msg in pairs:
        assert isinstance(data, bytes)
        back = deserialize_message(data, type(msg))
        if type(msg) is Vector3Stamped:        # NaN != NaN: compare the bits
            assert np.array_equal([back.vector.x, back.vector.y, back.vector.z],
                                  [msg.vector.x, msg.vector.y, msg.vector.z], equal_nan=True)
        else:
            assert back == msg, type(msg).__name__


def leaves(view, prefix=()):
    """Yield (path, value) of every leaf of a view (a field it leaves None is not read)."""
    for name, value in zip(view._fields, view):
        if hasattr(value, '_fields'):
            yield from leaves(value, prefix + (name,))
        elif value is not None:
            yield prefix + (name,), value


def field(msg, path):
    """Return the field of a message at `path` (attribute names)."""
    for name in path:
        msg = getattr(msg, name)
    return msg


@pytest.mark.parametrize('seed', range(3))
def test_the_views_read_what_rclpy_deserializes(seed):
    rng = np.random.default_rng(10 + seed)
    state, t = random_state(rng), T_NS[seed + 1]
    messages = [rm.joint_state_msg(state, t), rm.imu_msg(state, t), rm.odom_msg(state, t),
                rm.clock_msg(t), *rm.wrench_msgs(state, t).values(),
                rm.point_msg(rm.time_msg(t), (0.3, 0.4), 'left_sole'),
                rm.torque_msg(rm.time_msg(t), {'l_knee': 1.5, 'waist_roll': -2.0}),
                JointState(name=['only', 'names'])]
    for msg in messages:
        data = serialize_message(msg)
        view = wire.decode(type(msg), data)
        assert not isinstance(view, type(msg)), 'the fast reader did not read it'
        for path, value in leaves(view):
            expected = field(msg, path)
            if isinstance(value, np.ndarray):
                assert np.array_equal(value, np.asarray(expected)), (type(msg).__name__, path)
            elif isinstance(value, tuple):          # the names: a tuple for a list
                assert value == tuple(expected), path
            else:
                assert value == expected and type(value) is type(expected), path
        assert rm.stamp_ns(view.clock if type(msg) is Clock else view.header.stamp) == t \
            or type(msg) is JointState and not msg.header.stamp.sec


def test_what_the_reader_cannot_read_goes_to_rclpy_or_raises():
    data = wire.efforts(5, ['a'], [1.0])
    # Bytes cut short in the header: neither reader takes them.
    other = serialize_message(rm.point_msg(rm.time_msg(5), (1.0, 2.0)))
    with pytest.raises(Exception):
        wire.decode(JointState, other[:9])
    # A type the fast reader does not know arrives as the message itself.
    assert wire.decode(Vector3Stamped, serialize_message(Vector3Stamped())) == Vector3Stamped()
    # A truncated array is not read as a shorter one.
    with pytest.raises(Exception):
        wire.decode(JointState, data[:-8])
    for kind in (WrenchStamped, Imu, Odometry, PointStamped, Clock):
        with pytest.raises(Exception):
            wire.decode(kind, b'\x00\x01\x00\x00\x01')


def test_the_views_are_read_only():
    state = random_state(np.random.default_rng(3))
    view = wire.decode(JointState, wire.joint_state(state, 2_000_000))
    with pytest.raises(ValueError):
        view.position[0] = 1.0
    assert np.array_equal(view.position, state.q_rad)
    assert view.name == tuple(JOINT_NAMES)


def test_without_the_fast_path_the_encoders_give_messages_py_s_messages(monkeypatch):
    monkeypatch.setattr(wire, 'FAST', False)
    rng = np.random.default_rng(7)
    state, t = random_state(rng), 2_000_000
    stamp = rm.time_msg(t)
    q, qd = rng.normal(size=NUM_JOINTS), rng.normal(size=NUM_JOINTS)
    tau = {'l_knee': 1.5, 'waist_roll': -2.0}
    pairs = [(wire.joint_state(state, t), rm.joint_state_msg(state, t)),
             (wire.imu(state, t), rm.imu_msg(state, t)),
             (wire.odometry(state, t), rm.odom_msg(state, t)), (wire.clock(t), rm.clock_msg(t)),
             (wire.wrenches(state, t)['left'], rm.wrench_msgs(state, t)['left']),
             (wire.torque(t, tau), rm.torque_msg(stamp, tau)),
             (wire.efforts(t, list(tau), list(tau.values())), rm.torque_msg(stamp, tau)),
             (wire.reference(t, q, qd), rm.reference_msg(stamp, q, qd)),
             (wire.point(t, (0.1, 0.2)), rm.point_msg(stamp, (0.1, 0.2))),
             (wire.vector(t, (1.0, 2.0, 3.0)), rm.vector_msg(stamp, (1.0, 2.0, 3.0)))]
    for ours, theirs in pairs:
        assert not isinstance(ours, bytes) and ours == theirs, type(theirs).__name__
    data = serialize_message(rm.joint_state_msg(state, t))
    assert wire.decode(JointState, data) == rm.joint_state_msg(state, t)


def test_a_subscription_drops_and_logs_what_cannot_be_read(harness):
    from biped_sim.ros.pubsub import make_publisher, make_subscription
    got, node = [], harness.helper('wire_reader')
    sub = make_subscription(node, JointState, '/wire_test', got.append, 10, view=True)
    pub = make_publisher(harness.helper('wire_writer'), JointState, '/wire_test', 10)
    assert harness.spin_until(lambda: pub.get_subscription_count() == 1, 10)
    pub.publish(b'\x00\x01\x00\x00\x07')               # no JointState: dropped, logged
    pub.publish(wire.efforts(4, ['l_knee'], [2.5]))
    assert harness.spin_until(lambda: got, 10)
    assert len(got) == 1 and got[0].name == ('l_knee',) and got[0].effort.tolist() == [2.5]
    assert sub.raw
