"""The GARIC compensator node in the graph: P2 for every state, learning signals, weights."""

from biped_control.nodes.garic_node import GaricNode
from biped_control.nodes.mux_node import TorqueMuxNode
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.nodes.zmp_node import ZmpEstimatorNode
from biped_sim.model.description import COMPENSATION_JOINTS, JOINT_NAMES
from biped_sim.ros import topics
from biped_sim.ros.harness import GraphHarness, TopicLog
from biped_sim.ros.messages import stamp_ns
from biped_sim.ros.param_specs import ParameterError
from biped_sim.ros.pubsub import latched_qos
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, Vector3Stamped, WrenchStamped
import numpy as np
import pytest
from sensor_msgs.msg import Imu, JointState

SLOPE = {'slope_sagittal_deg': 3.0, 'slope_frontal_deg': 2.0}


@pytest.mark.integration
@pytest.mark.parametrize('compensation', ['posture', 'additive'])
def test_five_node_graph_sums_p2_and_saves_the_learned_weights(tmp_path, compensation):
    weights = tmp_path / 'garic.npz'
    with GraphHarness() as h:
        sim = h.add(ScenarioSimNode, SLOPE)
        log = TopicLog(h.helper(), {topics.GARIC_TORQUE: JointState,
                                    topics.GARIC_REINFORCEMENT: Vector3Stamped,
                                    topics.JOINT_TORQUE_CMD: JointState,
                                    topics.TRACKING_TORQUE: JointState}, depth=5000)
        h.add(ZmpEstimatorNode, SLOPE)
        h.add(TrackingNode, SLOPE)
        garic = h.add(GaricNode, {**SLOPE, 'weights_out': str(weights),
                                  'compensation': compensation})
        mux = h.add(TorqueMuxNode, SLOPE)
        assert h.spin_until(lambda: sim.t_ns >= 2.0e9 or sim.physics.fallen, 300)
        h.spin_for(0.2)
        assert not sim.physics.fallen
        p2 = {stamp_ns(m.header.stamp): m for m in log.messages[topics.GARIC_TORQUE]}
        # The graph keeps stepping while we look: the newest message may still be in flight.
        assert len(p2) > 900 and 0 <= garic.counters['published'] - len(p2) <= 3
        names = set(next(iter(p2.values())).name)
        carried = [len(m.position) for m in p2.values() if m.name]
        if compensation == 'additive':
            assert names in ({*COMPENSATION_JOINTS[s]['x'], *COMPENSATION_JOINTS[s]['y']}
                             for s in ('left', 'right'))
            assert not any(carried)
        else:                                    # the holding torque has every joint
            assert names == set(JOINT_NAMES)
            # ... and carries the offsets it holds (the step recovery's), not all zero.
            assert set(carried) == {len(JOINT_NAMES)}
            assert any(np.any(np.array(m.position) != 0.0) for m in p2.values())
        # The command is P1 + P2 by name, for the same stamp.
        p1 = {stamp_ns(m.header.stamp): m for m in log.messages[topics.TRACKING_TORQUE]}
        stamp = sorted(set(p2) & set(p1))[500]
        cmd = [m for m in log.messages[topics.JOINT_TORQUE_CMD]
               if stamp_ns(m.header.stamp) == stamp][0]
        want = np.array(p1[stamp].effort)
        for n, e in zip(p2[stamp].name, p2[stamp].effort):
            want[JOINT_NAMES.index(n)] += e
        assert np.allclose(cmd.effort, want)
        assert mux.mux.counters['sent'] - mux.mux.counters['sent_p1_only'] >= len(p2) - 5
        learning = log.messages[topics.GARIC_REINFORCEMENT]
        assert abs(len(learning) - len(p2)) <= 3
        assert np.all(np.isfinite([[m.vector.x, m.vector.y, m.vector.z] for m in learning]))
    assert weights.is_file()                     # saved when the node was destroyed


def test_a_missing_weights_file_stops_the_node_with_its_name(tmp_path):
    with GraphHarness() as h:
        with pytest.raises(ParameterError, match='weights_in.*no GARIC weights file'):
            h.add(GaricNode, {'weights_in': str(tmp_path / 'absent.npz')})


@pytest.mark.parametrize('compensation', ['posture', 'additive'])
def test_every_state_gets_an_answer_an_empty_p2_where_garic_has_none(compensation):
    # A lockstep mux waits for the P2 of every state: GARIC answers each, with no joints where
    # it has nothing to add, and counts why.
    with GraphHarness() as h:
        garic = h.add(GaricNode, {'compensation': compensation})
        helper = h.helper()
        log = TopicLog(helper, {topics.GARIC_TORQUE: JointState})
        kinds = {topics.JOINT_STATES: JointState, topics.TRACKING_REFERENCE: JointState,
                 topics.ZMP: PointStamped, topics.ZMP_NOMINAL: PointStamped,
                 topics.FOOT_WRENCH['left']: WrenchStamped,
                 topics.FOOT_WRENCH['right']: WrenchStamped}
        if compensation == 'posture':            # the holding torque's inputs
            kinds.update({topics.IMU: Imu, topics.TRACKING_TORQUE: JointState})
        pubs = {name: helper.create_publisher(kind, name, 10) for name, kind in kinds.items()}
        h.spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 5)
        # A state before its episode's start is known waits for it (counted), then is answered.
        publish_state(kinds, pubs, 0, 400.0, 0.0)
        h.spin_for(0.2)
        assert garic.counters['no_episode'] == 1 and not log.messages[topics.GARIC_TORQUE]
        latched = latched_qos()
        episode = helper.create_publisher(Time, topics.EPISODE_START, latched)
        episode.publish(Time())
        h.spin_for(0.2)
        for stamp, fz, position in ((1, 0.0, 0.0), (2, 400.0, float('nan')), (3, 400.0, 0.0)):
            publish_state(kinds, pubs, stamp, fz, position)
            h.spin_for(0.2)
        # State 3 sent again (a lockstep simulator does when its command is overdue): the same
        # answer, and no second learning step.
        steps = garic.counters['published']
        publish_state(kinds, pubs, 3, 400.0, 0.0)
        h.spin_for(0.2)
        assert garic.counters['no_stance'] == 1 and garic.counters['malformed'] == 1
        assert garic.counters['published'] == steps == 2
        answers = [(m.header.stamp.sec, len(m.name)) for m in log.messages[topics.GARIC_TORQUE]]
        n = 18 if compensation == 'posture' else 6
        assert answers == [(0, n), (1, 0), (2, 0), (3, n), (3, n)]


def publish_state(kinds, pubs, stamp, fz, position):
    """Publish one state's messages, stamped `stamp` s, to the GARIC node's inputs."""
    for name, kind in kinds.items():
        m = kind()
        m.header.stamp.sec = stamp
        if kind is JointState:
            m.name = list(JOINT_NAMES)
            m.position, m.velocity = [position] * 18, [0.0] * 18
            m.effort = [0.0] * 18
        if kind is Imu:
            m.orientation.w = 1.0
        if kind is WrenchStamped:
            m.wrench.force.z = fz
        pubs[name].publish(m)


@pytest.mark.integration
def test_a_killed_node_leaves_the_learning_of_its_last_save_period(tmp_path):
    # SIGKILL runs no shutdown hook: the timed save is what remains, a loadable weights file.
    import os
    import signal
    import subprocess
    import sys
    import time

    from biped_control.garic import weights as garic_weights
    weights = tmp_path / 'w.npz'
    proc = subprocess.Popen(
        [sys.executable, '-m', 'biped_control.nodes.garic_node', '--ros-args', '-p',
         f'weights_out:={weights}', '-p', 'save_period_s:=0.5'],
        env=dict(os.environ), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        end = time.monotonic() + 60
        while not weights.is_file() and time.monotonic() < end and proc.poll() is None:
            time.sleep(0.1)
        assert weights.is_file(), proc.stderr.read().decode() if proc.poll() is not None else ''
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    with GraphHarness() as h:
        garic = h.add(GaricNode, {'learning': False})
        garic_weights.load(garic.core.garic, weights)       # complete and loadable
    assert not list(tmp_path.glob('*.tmp'))
