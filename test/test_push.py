"""Pushes: the pure schedule, the physics of the impulse, the node's input, the study's option."""

from biped_control.gait import scenarios
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.study import cases
from biped_sim.nodes.sim_node import DIAGNOSTIC_NAME
from biped_sim.physics.plant import BipedPhysics
from biped_sim.physics.push import make_push, Push, PushRejected, PushSchedule
from biped_sim.physics.sim_config import SimConfig
from biped_sim.ros import topics
from biped_sim.ros.bag import BagWriter, read_bag
from biped_sim.ros.harness import GraphHarness, PDHoldNode, TopicLog
from biped_sim.ros.messages import diagnostic_values, push_msg, stamp_ns
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from sensor_msgs.msg import JointState

LINKS = ('pelvis', 'trunk')
MS = 1_000_000


def test_an_unstamped_push_starts_now_and_a_stamped_one_when_it_says():
    now = make_push('trunk', (100, 0, 0), (0, 0, 0), 0, 0.1, 40 * MS, LINKS)
    assert now.start_ns == 40 * MS and now.duration_ns == 100 * MS
    later = make_push('trunk', (0, 50, 0), (0, 0, 1), 500 * MS, 0.1, 40 * MS, LINKS)
    assert later.start_ns == 500 * MS and later.torque_nm == (0.0, 0.0, 1.0)


@pytest.mark.parametrize('kwargs, reason', [
    ({'link': 'tail'}, 'unknown_frame'), ({'force_n': (np.nan, 0, 0)}, 'non_finite'),
    ({'torque_nm': (0, np.inf, 0)}, 'non_finite'), ({'force_n': (6000, 0, 0)}, 'implausible'),
    ({'duration_s': 0.0}, 'bad_duration'), ({'stamp_ns': 10 * MS}, 'stale'),
    ({'stamp_ns': 10 ** 13}, 'future')])
def test_a_bad_push_is_rejected_with_its_reason(kwargs, reason):
    args = {'link': 'trunk', 'force_n': (100, 0, 0), 'torque_nm': (0, 0, 0), 'stamp_ns': 0,
            'duration_s': 0.1, 'now_ns': 20 * MS, 'links': LINKS, **kwargs}
    with pytest.raises(PushRejected) as err:
        make_push(**args)
    assert err.value.reason == reason


def test_the_schedule_sums_overlapping_pushes_per_link_over_their_periods():
    a = Push('trunk', (100.0, 0.0, 0.0), (0.0, 0.0, 0.0), 10 * MS, 4 * MS)
    b = Push('trunk', (0.0, 50.0, 0.0), (0.0, 0.0, 2.0), 12 * MS, 4 * MS)
    c = Push('pelvis', (0.0, 0.0, 10.0), (0.0, 0.0, 0.0), 12 * MS, 2 * MS)
    s = PushSchedule([a, b, c])
    assert s.wrenches_at(8 * MS) == {}
    assert np.array_equal(s.wrenches_at(10 * MS)['trunk'][0], [100, 0, 0])
    both = s.wrenches_at(12 * MS)
    assert np.array_equal(both['trunk'][0], [100, 50, 0])
    assert np.array_equal(both['trunk'][1], [0, 0, 2]) and set(both) == {'trunk', 'pelvis'}
    assert set(s.wrenches_at(14 * MS)) == {'trunk'}       # a ended, c ended
    assert s.wrenches_at(16 * MS) == {} and s.pending == []


@pytest.mark.parametrize('link', ['trunk', 'pelvis'])
def test_a_push_in_free_flight_gives_the_robot_its_impulse_in_the_links_axes(link):
    # No gravity, no ground contact: the linear momentum changes by exactly F dt, turned from
    # the link's axes into the world's (the robot is yawed by 90 deg: link x is world y).
    sim = BipedPhysics(SimConfig())
    try:
        c, r = sim.client, sim.robot_id
        c.setGravity(0.0, 0.0, 0.0)
        yaw_90 = [0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5)]
        c.resetBasePositionAndOrientation(r, [0.0, 0.0, 3.0], yaw_90)
        force = np.array([100.0, 0.0, 20.0])
        sim.set_external_wrenches({link: (force, np.zeros(3))})
        for _ in range(50):                   # 0.1 s
            sim.hold(sim.state().q_rad, sim.effort_limit_nm)
        sim.set_external_wrenches({})
        before = sim.com_world_m()
        sim.hold(sim.state().q_rad, sim.effort_limit_nm)
        v = (sim.com_world_m() - before) / sim.config.control_period_s
        momentum = sim.total_mass_kg * v
        assert momentum == pytest.approx([0.0, 10.0, 2.0], abs=0.25)    # F dt = (10, 0, 2) N s
    finally:
        sim.close()


def test_a_push_is_refused_on_a_link_the_robot_does_not_have():
    sim = BipedPhysics(SimConfig())
    try:
        with pytest.raises(ValueError, match='no such links'):
            sim.set_external_wrenches({'tail': (np.zeros(3), np.zeros(3))})
    finally:
        sim.close()


@pytest.mark.slow
def test_the_study_pushes_as_scheduled_and_a_strong_sideways_push_topples_tracking():
    sc = scenarios.build('walk', steps=4)
    quiet = cases.run('tracking', sc, (0.0, 0.0), 0, None)
    # Mid single support of the second step, 0.1 s sideways on the trunk.
    t0 = int(round(1.6e9))
    small = cases.run('tracking', sc, (0.0, 0.0), 0, None,
                      pushes=[Push('trunk', (0.0, 40.0, 0.0), (0.0, 0.0, 0.0), t0, 100 * MS)])
    big = cases.run('tracking', sc, (0.0, 0.0), 0, None,
                    pushes=[Push('trunk', (0.0, 600.0, 0.0), (0.0, 0.0, 0.0), t0, 100 * MS)])
    before = quiet.t_s < 1.6 - 1e-9
    assert np.array_equal(small.zmp_error_m[before[:len(small.t_s)]],
                          quiet.zmp_error_m[before])           # nothing before the push
    assert not small.fell and not np.array_equal(small.zmp_error_m, quiet.zmp_error_m)
    assert big.fell and big.fell_at_s > 1.6


def pushed_graph_run(pushes, periods=200):
    """Standing sim + PD hold in lockstep; return ({stamp: q}, the sim's push counts, diag)."""
    with GraphHarness() as h:
        sim = h.add(ScenarioSimNode, {'initial_state': 'standing', 'command_timeout_s': 5.0})
        helper = h.helper('pusher')
        log = TopicLog(helper, {topics.JOINT_STATES: JointState,
                                topics.DIAGNOSTICS: DiagnosticArray}, depth=10_000)
        pub = helper.create_publisher(WrenchStamped, topics.PUSH, 10)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 10)
        for push in pushes:
            pub.publish(push_msg(push) if isinstance(push, Push) else push)
        total = len(pushes)
        assert h.spin_until(lambda: sum(sim.push_counts.values()) == total, 10)
        h.add(PDHoldNode)
        assert h.spin_until(lambda: sim.t_ns >= periods * 2 * MS, 60)
        h.spin_for(0.1)
        q = {stamp_ns(m.header.stamp): np.array(m.position)
             for m in log.messages[topics.JOINT_STATES] if stamp_ns(m.header.stamp) <= sim.t_ns}
        diag = [diagnostic_values(m, DIAGNOSTIC_NAME) for m in log.messages[topics.DIAGNOSTICS]]
        return q, dict(sim.push_counts), [d for d in diag if d]


@pytest.mark.integration
def test_a_push_through_the_topic_acts_from_its_stamp_identically_run_after_run():
    push = Push('trunk', (150.0, 0.0, 0.0), (0.0, 0.0, 0.0), 200 * MS, 100 * MS)
    stale = WrenchStamped()
    stale.header.frame_id = 'nose'
    quiet, _, _ = pushed_graph_run([])
    first, counts, diag = pushed_graph_run([push, stale])
    second, _, _ = pushed_graph_run([push])
    assert counts == {'pushes_accepted': 1, 'pushes_rejected': 1}
    assert diag[-1]['pushes_rejected'] == '1' and 'trunk' in diag[-1]['last_push']
    common = sorted(set(quiet) & set(first) & set(second))
    assert common[-1] >= 390 * MS
    for t in common:
        assert np.array_equal(first[t], second[t])                 # deterministic
        if t <= 200 * MS:
            assert np.array_equal(first[t], quiet[t])              # nothing before its stamp
    assert not np.array_equal(first[common[-1]], quiet[common[-1]])


@pytest.mark.slow
def test_a_study_trial_records_its_pushes_in_the_bag(tmp_path):
    sc = scenarios.build('walk', steps=1)
    push = Push('trunk', (30.0, 0.0, 0.0), (0.0, 0.0, 0.0), 500 * MS, 100 * MS)
    with BagWriter(tmp_path / 'bag') as bag:
        cases.run('tracking', sc, (0.0, 0.0), 0, None, bag, pushes=[push])
    msgs = read_bag(tmp_path / 'bag', [topics.PUSH])[0][topics.PUSH]
    assert len(msgs) == 1
    t_ns, msg = msgs[0]
    assert t_ns == 500 * MS and msg.header.frame_id == 'trunk' and msg.wrench.force.x == 30.0
