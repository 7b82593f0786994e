"""Message fuzzing of every input topic of every node: no callback raises, no output is non-finite.

Each node is built once per test and its subscription callbacks are called directly with
messages hypothesis draws: names shuffled, cut, duplicated or unknown; arrays of any length;
NaN, inf, huge and zero values, zero quaternions; stamps around the episode's start. Each
example hands them over as rclpy messages or, as the nodes' raw subscriptions do, serialized
and read back by `wire.decode`. Every message the node publishes meanwhile (bytes read back by
rclpy) is checked for a non-finite float anywhere in it.
"""

import math

from biped_control.nodes.garic_node import GaricNode
from biped_control.nodes.mux_node import TorqueMuxNode
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.nodes.zmp_node import ZmpEstimatorNode
from biped_sim.model.description import JOINT_NAMES
from biped_sim.ros import wire
from biped_sim.ros.harness import GraphHarness
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, WrenchStamped
from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

SETTINGS = settings(max_examples=100, deadline=None, database=None,
                    suppress_health_check=list(HealthCheck))
PERIOD_NS = 2_000_000

#: Values that break arithmetic, and values a healthy graph sends.
SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, 1e-300])
VALUE = st.one_of(st.floats(-2.0, 2.0), SPECIAL, st.floats(allow_nan=True))
FORCE = st.one_of(st.floats(-50.0, 1000.0), SPECIAL)


@st.composite
def names(draw):
    """Return joint names: all 18 in order mostly, else shuffled, cut, doubled or unknown."""
    base = list(JOINT_NAMES)
    kind = draw(st.sampled_from(['ok', 'ok', 'ok', 'shuffled', 'cut', 'doubled', 'unknown',
                                 'empty']))
    if kind == 'shuffled':
        return draw(st.permutations(base))
    if kind == 'cut':
        return base[:draw(st.integers(0, 17))]
    if kind == 'doubled':
        return base + [base[draw(st.integers(0, 17))]]
    if kind == 'unknown':
        base[draw(st.integers(0, 17))] = 'bogus_joint'
        return base
    return [] if kind == 'empty' else base


@st.composite
def floats_for(draw, n, clean=None):
    """Return n plausible floats half the time (always if `clean`), else any values."""
    if clean or (clean is None and draw(st.booleans())):
        return draw(st.lists(st.floats(-1.0, 1.0), min_size=n, max_size=n))
    length = draw(st.one_of(st.just(n), st.integers(0, 20)))
    return draw(st.lists(VALUE, min_size=length, max_size=length))


def stamp(msg, t_ns):
    """Set `msg.header.stamp` to `t_ns` and return `msg`."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    return msg


@st.composite
def joint_states(draw, t_ns, clean=None):
    """Return a JointState stamped `t_ns` with fuzzed names, positions, velocities, efforts."""
    n = list(JOINT_NAMES) if clean else draw(names())
    return stamp(JointState(name=n, position=draw(floats_for(len(n), clean)),
                            velocity=draw(floats_for(len(n), clean)),
                            effort=draw(floats_for(len(n), clean))), t_ns)


@st.composite
def wrench(draw, t_ns, clean=None):
    """Return a sole wrench stamped `t_ns`: a loaded sole half the time, else any values."""
    m = WrenchStamped()
    dirty = not clean and (clean is not None or draw(st.booleans()))
    value = VALUE if dirty else st.floats(-20.0, 20.0)
    m.wrench.force.x, m.wrench.force.y = draw(value), draw(value)
    m.wrench.force.z = draw(FORCE if value is VALUE else st.floats(0.0, 800.0))
    m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z = (draw(value) for _ in range(3))
    return stamp(m, t_ns)


def quaternion(draw, q, clean=None):
    """Fill a quaternion: upright half the time (always if `clean`), else any values."""
    values = (0.0, 0.0, 0.0, 1.0) if clean else draw(st.one_of(
        st.just((0.0, 0.0, 0.0, 1.0)), st.tuples(VALUE, VALUE, VALUE, VALUE)))
    q.x, q.y, q.z, q.w = values


@st.composite
def imu(draw, t_ns, clean=None):
    """Return an IMU message stamped `t_ns`."""
    m = Imu()
    quaternion(draw, m.orientation, clean)
    m.angular_velocity.x, m.linear_acceleration.z = draw(VALUE), draw(VALUE)
    return stamp(m, t_ns)


@st.composite
def odometry(draw, t_ns, clean=None):
    """Return a ground-truth odometry message stamped `t_ns`."""
    m = Odometry()
    p = m.pose.pose.position
    clean = draw(st.booleans()) if clean is None else clean
    p.x, p.y = (draw(st.floats(-1.0, 1.0) if clean else VALUE) for _ in range(2))
    p.z = 0.9 if clean else draw(VALUE)
    quaternion(draw, m.pose.pose.orientation, clean or None)
    return stamp(m, t_ns)


@st.composite
def point(draw, t_ns, clean=None):
    """Return a PointStamped stamped `t_ns`."""
    m = PointStamped()
    value = st.floats(-0.2, 0.2) if clean or (clean is None and draw(st.booleans())) else VALUE
    m.point.x, m.point.y = draw(value), draw(value)
    return stamp(m, t_ns)


def one_dirty(data, t_ns, inputs):
    """Return [(key, msg)] for `inputs` (key -> strategy): all clean but one, or all clean.

    A state needs every input of its stamp, so fuzzing all at once would rarely reach the
    node's computation; one fuzzed input at a time does, and still tries every input.
    """
    dirty = data.draw(st.sampled_from(list(inputs) + [None]))
    return [(key, data.draw(strategy(t_ns, None if key == dirty else True)))
            for key, strategy in inputs.items()]


def t_ns_of(draw):
    """Return a stamp near the episode's start (the first few periods), or any small stamp."""
    return draw(st.one_of(st.integers(0, 4).map(lambda k: k * PERIOD_NS),
                          st.integers(0, 10**10)))


def non_finite_fields(msg, path=''):
    """Return the paths of every non-finite float in a ROS message (recursively)."""
    out = []
    if isinstance(msg, float):
        return [] if math.isfinite(msg) else [path]
    if hasattr(msg, 'get_fields_and_field_types'):
        for name in msg.get_fields_and_field_types():
            out += non_finite_fields(getattr(msg, name), f'{path}.{name}')
        return out
    if isinstance(msg, (list, tuple)) or hasattr(msg, 'tolist'):
        for k, v in enumerate(msg.tolist() if hasattr(msg, 'tolist') else msg):
            out += non_finite_fields(v, f'{path}[{k}]')
    return out


class Sent(list):
    """The messages a node published since the last check, and how many per topic in all."""

    def __init__(self):
        """Start empty."""
        super().__init__()
        self.total = {}


def capture(node):
    """Replace each of `node`'s publishers' publish with a recorder; return the record."""
    sent = Sent()
    for pub in node.publishers:
        pub.publish = lambda msg, topic=pub.topic_name, kind=pub.msg_type: sent.append(
            (topic, deserialize_message(msg, kind) if isinstance(msg, bytes) else msg))
    return sent


def handed_over(data):
    """Return how this example's messages reach the callbacks: as they are, or as views."""
    if data.draw(st.booleans()):
        return lambda msg: msg
    return lambda msg: wire.decode(type(msg), serialize_message(msg))


def check(sent):
    """Fail on a non-finite value in any published message; forget what was checked."""
    bad = [(topic, non_finite_fields(msg)) for topic, msg in sent]
    bad = [b for b in bad if b[1]]
    for topic, _ in sent:
        sent.total[topic] = sent.total.get(topic, 0) + 1
    sent.clear()
    assert not bad, bad


def fuzz_node(node_cls, feed, topic, setup=None):
    """Build `node_cls`, call `feed(node, data)` per hypothesis example and check its output.

    `topic` must have been published at least once: the fuzz reached the computation.
    """
    with GraphHarness() as h:
        node = h.add(node_cls)
        if setup is not None:
            setup(node)
        sent = capture(node)

        @SETTINGS
        @given(st.data())
        def run(data):
            feed(node, data)
            check(sent)
        run()
        assert sent.total.get(topic, 0) > 0, sent.total
        return node


def synced(inputs, before=None):
    """Return a feed for a node whose `_on(key, msg)` acts once a stamp's inputs are all in."""
    def feed(node, data):
        if before is not None:
            before(node)
        view = handed_over(data)
        for key, msg in one_dirty(data, t_ns_of(data.draw), inputs):
            node._on(key, view(msg))
    return feed


def start_episode(node):
    """Give the node its episode's start (stamp 0)."""
    node._on_episode(Time())


@pytest.mark.slow
def test_the_simulator_takes_any_command():
    def feed(sim, data):
        offset = data.draw(st.sampled_from([0, 0, 0, PERIOD_NS, -PERIOD_NS, 10**12]))
        sim._on_command(handed_over(data)(data.draw(joint_states(sim.t_ns + offset))))
    sim = fuzz_node(ScenarioSimNode, feed, '/joint_states')
    assert sim.t_ns > 0                    # some commands were valid and stepped it


def test_the_zmp_estimator_takes_any_state():
    fuzz_node(ZmpEstimatorNode, synced({'joints': joint_states, 'odom': odometry,
                                        'left': wrench, 'right': wrench}), '/zmp')


def test_a_zmp_that_overflows_is_not_published():
    # Found by the fuzzing above: a finite base height of 5.8e306 m made /zmp's z infinite.
    with GraphHarness() as h:
        node = h.add(ZmpEstimatorNode)
        sent = capture(node)
        for height in (0.9, 5.799010112459083e+306):
            t_ns = len(sent.total) * PERIOD_NS
            odom = Odometry()
            odom.pose.pose.position.z, odom.pose.pose.orientation.w = height, 1.0
            left, right = WrenchStamped(), WrenchStamped()
            left.wrench.force.z = 31.0
            node._on('joints', stamp(JointState(name=list(JOINT_NAMES),
                                                position=[0.0] * 18), t_ns))
            node._on('odom', stamp(odom, t_ns))
            node._on('left', stamp(left, t_ns))
            node._on('right', stamp(right, t_ns))
            check(sent)
        assert sent.total.get('/zmp') == 1 and node.counters['malformed'] == 1


def test_the_tracking_controller_takes_any_state():
    def join_afresh(node):
        node.last_stamp_ns, node.idle_episode_ns = None, None
    fuzz_node(TrackingNode, synced({'joints': joint_states, 'imu': imu, 'left': wrench,
                                    'right': wrench}, join_afresh), '/tracking/torque',
              start_episode)


def test_the_mux_takes_any_p1_p2_and_clock():
    def feed(node, data):
        t = t_ns_of(data.draw)
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = divmod(t, 1_000_000_000)
        view = handed_over(data)
        node._on_clock(view(clock))
        node._on_p2(view(data.draw(joint_states(t))))
        node._on_p1(view(data.draw(joint_states(t))))
        node._flush_late()
    fuzz_node(TorqueMuxNode, feed, '/joint_torque_cmd')


def test_the_garic_compensator_takes_any_state():
    fuzz_node(GaricNode, synced({
        'joints': joint_states, 'reference': joint_states, 'p1': joint_states, 'imu': imu,
        'zmp': point, 'nominal': point, 'left': wrench, 'right': wrench}), '/garic/torque',
        start_episode)
