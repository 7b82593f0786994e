"""The base control loop as a ROS graph: simulator, ZMP estimator, tracking, mux."""

import os
import subprocess
import sys
import time

from biped_control.nodes.mux_node import TorqueMuxNode
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.nodes.zmp_node import ZmpEstimatorNode
from biped_sim.model.description import JOINT_NAMES
from biped_sim.nodes.sim_node import DIAGNOSTIC_NAME
from biped_sim.ros import topics
from biped_sim.ros.harness import GraphHarness, stop_processes, TopicLog
from biped_sim.ros.messages import diagnostic_values, stamp_ns, zmp_error_by_stamp
from biped_sim.stepping.command import REJECT_REASONS
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from sensor_msgs.msg import JointState

WALK_END_S = 9.5          # 1 s start + 10 x 0.75 s + 1.5 s end - 0.5 s


def zmp_rms_m(log):
    """Return the RMS of /zmp - /zmp/nominal over the stamps both have, per axis."""
    stamps, err = zmp_error_by_stamp(log.messages[topics.ZMP], log.messages[topics.ZMP_NOMINAL])
    return np.sqrt(np.mean(err**2, axis=0)), len(stamps)


@pytest.mark.slow
def test_the_graph_walks_ten_steps_on_p1_alone(harness):
    sim = harness.add(ScenarioSimNode)
    log = TopicLog(harness.helper(), {topics.ZMP: PointStamped,
                                      topics.ZMP_NOMINAL: PointStamped,
                                      topics.GROUND_TRUTH_ODOM: Odometry}, depth=10000)
    harness.add(ZmpEstimatorNode)
    harness.add(TrackingNode)
    mux = harness.add(TorqueMuxNode)
    assert harness.spin_until(lambda: sim.t_ns >= WALK_END_S * 1e9 or sim.physics.fallen, 600)
    harness.spin_for(0.2)
    assert not sim.physics.fallen
    odom = {stamp_ns(m.header.stamp): m.pose.pose.position.x
            for m in log.messages[topics.GROUND_TRUTH_ODOM]}
    x0 = odom[min(odom)]
    assert odom[max(odom)] - x0 >= 3.6
    # Steady stepping, steps 2 to 9 (6 s): 0.40 m per 0.75 s within 10 %.
    speed = (odom[7_750_000_000] - odom[1_750_000_000]) / 6.0
    assert speed == pytest.approx(0.40 / 0.75, rel=0.10)
    rms, n = zmp_rms_m(log)
    print(f'RMS ZMP error vs nominal over {n} states: x {rms[0] * 100:.2f} cm, '
          f'y {rms[1] * 100:.2f} cm')
    assert n > 4000 and np.all(rms < 0.03)
    assert mux.mux.counters['sent_p1_only'] == mux.mux.counters['sent'] > 4000
    assert sim.gate.counters['missed_deadlines'] == 0


def test_in_realtime_the_mux_adds_p2_by_name_and_falls_back_when_it_stops(harness):
    mux = harness.add(TorqueMuxNode, {'garic_stale_s': 0.004, 'stepping': 'realtime'})
    helper = harness.helper()
    log = TopicLog(helper, {topics.JOINT_TORQUE_CMD: JointState})
    p1_pub = helper.create_publisher(JointState, topics.TRACKING_TORQUE, 10)
    p2_pub = helper.create_publisher(JointState, topics.GARIC_TORQUE, 10)
    harness.spin_until(lambda: p1_pub.get_subscription_count() and p2_pub.get_subscription_count(),
                       5)

    def msg(stamp, names, efforts):
        m = JointState(name=names, effort=efforts)
        m.header.stamp.nanosec = stamp
        return m
    p1 = [1.0] * 18
    p2_names = ['l_ankle_roll', 'l_hip_roll', 'waist_roll']
    p2_pub.publish(msg(2_000_000, p2_names, [0.5, 0.5, 0.5]))
    harness.spin_for(0.1)
    p1_pub.publish(msg(2_000_000, list(JOINT_NAMES), p1))
    assert harness.spin_until(lambda: log.messages[topics.JOINT_TORQUE_CMD], 5)
    out = dict(zip(JOINT_NAMES, log.messages[topics.JOINT_TORQUE_CMD][-1].effort))
    assert out['l_ankle_roll'] == 1.5 and out['waist_roll'] == 1.5 and out['r_knee'] == 1.0
    # GARIC goes silent: later P1 goes out alone once P2 is stale.
    p1_pub.publish(msg(20_000_000, list(JOINT_NAMES), p1))
    assert harness.spin_until(lambda: len(log.messages[topics.JOINT_TORQUE_CMD]) == 2, 5)
    assert list(log.messages[topics.JOINT_TORQUE_CMD][-1].effort) == p1
    # A malformed P1 sends nothing and is counted.
    p1_pub.publish(msg(22_000_000, list(JOINT_NAMES), [float('nan')] * 18))
    harness.spin_for(0.2)
    assert len(log.messages[topics.JOINT_TORQUE_CMD]) == 2
    assert mux.mux.counters['rejected_p1'] == 1


def test_in_lockstep_p1_waits_for_its_p2_until_the_last_p2_publisher_goes(harness):
    mux = harness.add(TorqueMuxNode)
    helper = harness.helper()
    log = TopicLog(helper, {topics.JOINT_TORQUE_CMD: JointState})
    p1_pub = helper.create_publisher(JointState, topics.TRACKING_TORQUE, 10)
    p2_pub = helper.create_publisher(JointState, topics.GARIC_TORQUE, 10)
    assert harness.spin_until(lambda: p1_pub.get_subscription_count()
                              and p2_pub.get_subscription_count()
                              and mux.count_publishers(topics.GARIC_TORQUE), 5)

    def msg(stamp, names, efforts):
        m = JointState(name=names, effort=efforts)
        m.header.stamp.nanosec = stamp
        return m
    p1 = [1.0] * 18
    # The first state of the run waits too, and longer than any realtime wait; its P1 sent
    # again (the simulator resends an unanswered state) waits as well.
    p1_pub.publish(msg(0, list(JOINT_NAMES), p1))
    harness.spin_for(0.3)
    p1_pub.publish(msg(0, list(JOINT_NAMES), p1))
    harness.spin_for(0.3)
    assert not log.messages[topics.JOINT_TORQUE_CMD]
    p2_pub.publish(msg(0, ['waist_roll'], [0.5]))
    assert harness.spin_until(lambda: log.messages[topics.JOINT_TORQUE_CMD], 5)
    out = dict(zip(JOINT_NAMES, log.messages[topics.JOINT_TORQUE_CMD][-1].effort))
    assert out['waist_roll'] == 1.5 and out['r_knee'] == 1.0
    # GARIC's process goes: the waiting P1 goes out alone, and later ones do not wait.
    p1_pub.publish(msg(2_000_000, list(JOINT_NAMES), p1))
    harness.spin_for(0.3)
    assert len(log.messages[topics.JOINT_TORQUE_CMD]) == 1
    helper.destroy_publisher(p2_pub)
    assert harness.spin_until(lambda: len(log.messages[topics.JOINT_TORQUE_CMD]) == 2, 5)
    p1_pub.publish(msg(4_000_000, list(JOINT_NAMES), p1))
    assert harness.spin_until(lambda: len(log.messages[topics.JOINT_TORQUE_CMD]) == 3, 5)
    assert mux.mux.counters['p2_absent'] == 1 and mux.mux.counters['sent_p1_only'] == 2


def test_a_p2_from_the_future_or_beyond_its_bound_is_refused_and_the_walk_goes_on(harness):
    sim = harness.add(ScenarioSimNode)
    harness.add(ZmpEstimatorNode)
    harness.add(TrackingNode)
    mux = harness.add(TorqueMuxNode)
    helper = harness.helper()
    assert harness.spin_until(lambda: sim.t_ns >= 0.2e9, 60)
    # A hand-made P2 publisher (while it exists, a lockstep mux waits for a P2 of every state).
    p2_pub = helper.create_publisher(JointState, topics.GARIC_TORQUE, 10)
    assert harness.spin_until(lambda: p2_pub.get_subscription_count(), 10)
    future = JointState(name=['waist_roll'], effort=[1.0])
    future.header.stamp.sec = 1_000_000            # one P2 'from the future'
    huge = JointState(name=['waist_roll'], effort=[1e9])
    huge.header.stamp.sec, huge.header.stamp.nanosec = divmod(sim.t_ns + 4_000_000, 10**9)
    p2_pub.publish(future)
    p2_pub.publish(huge)
    # As `ros2 topic pub --once` does: the publisher goes after its message (while it is there,
    # a lockstep mux waits for a P2 of every state).
    harness.spin_for(0.2)
    helper.destroy_publisher(p2_pub)
    assert harness.spin_until(lambda: sim.t_ns >= 1.2e9 or sim.physics.fallen, 120)
    assert not sim.physics.fallen
    c = mux.mux.counters
    assert c['p2_future'] == 1 and c['rejected_p2'] == 1
    # Nothing stored made P1 wait for a P2 that never comes.
    assert c['p2_late'] == 0 and c['sent_p1_only'] == c['sent'] > 400


def test_zmp_estimator_publishes_nothing_without_contact(harness):
    zmp = harness.add(ZmpEstimatorNode)
    helper = harness.helper()
    log = TopicLog(helper, {topics.ZMP: PointStamped})
    pubs = {'joints': helper.create_publisher(JointState, topics.JOINT_STATES, 10),
            'odom': helper.create_publisher(Odometry, topics.GROUND_TRUTH_ODOM, 10),
            'left': helper.create_publisher(WrenchStamped, topics.FOOT_WRENCH['left'], 10),
            'right': helper.create_publisher(WrenchStamped, topics.FOOT_WRENCH['right'], 10)}
    harness.spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 5)

    def publish_state(stamp, fz, torque_x=0.0, base_z=0.9):
        js = JointState(name=list(JOINT_NAMES), position=[0.0] * 18, velocity=[0.0] * 18)
        od = Odometry()
        od.pose.pose.position.z, od.pose.pose.orientation.w = base_z, 1.0
        msgs = {'joints': js, 'odom': od, 'left': WrenchStamped(), 'right': WrenchStamped()}
        msgs['left'].wrench.force.z = msgs['right'].wrench.force.z = fz
        msgs['left'].wrench.torque.x = torque_x
        for key, m in msgs.items():
            m.header.stamp.sec = stamp
            pubs[key].publish(m)
        harness.spin_for(0.2)
    for fz, stamp in ((0.0, 1), (350.0, 2)):
        publish_state(stamp, fz)
    assert zmp.counters['no_contact'] == 1
    assert [m.header.stamp.sec for m in log.messages[topics.ZMP]] == [2]
    # Both soles equally loaded at their centres: the ZMP lies midway between them.
    assert abs(log.messages[topics.ZMP][0].point.y) < 1e-9
    # Non-finite wrench torques (with a valid normal force) or a NaN pose: nothing published.
    for stamp, (torque, z) in enumerate(((float('nan'), 0.9), (float('inf'), 0.9),
                                         (0.0, float('nan'))), start=3):
        publish_state(stamp, 350.0, torque, z)
    assert zmp.counters['malformed'] == 3
    assert [m.header.stamp.sec for m in log.messages[topics.ZMP]] == [2]
    assert all(np.isfinite([m.point.x, m.point.y, m.point.z]).all()
               for m in log.messages[topics.ZMP])


@pytest.mark.integration
@pytest.mark.parametrize('executor', ['single_threaded', 'events'])
def test_the_graph_walks_as_separate_processes(executor):
    env = dict(os.environ)
    exe = os.path.dirname(sys.executable)
    names = ('biped_sim', 'zmp_estimator', 'tracking_controller', 'garic_compensator',
             'torque_mux')
    args = ['--ros-args', '-p', f'executor:={executor}']
    procs = [subprocess.Popen([os.path.join(exe, n)] + args, env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True) for n in names]
    try:
        with GraphHarness() as h:
            # The observer reads /diagnostics only (1 Hz): a 500 Hz subscription of its own
            # would take CPU from the five processes it watches.
            status = {}

            def on_diagnostics(msg):
                for name in (DIAGNOSTIC_NAME, 'torque_mux'):
                    values = diagnostic_values(msg, name)
                    if values:
                        status[name] = values

            h.helper('observer').create_subscription(DiagnosticArray, topics.DIAGNOSTICS,
                                                     on_diagnostics, 50)
            done = h.spin_until(lambda: float(status.get(DIAGNOSTIC_NAME, {}).get(
                'sim_time_s', 0.0)) >= WALK_END_S, 600)
            assert done, 'the separate processes did not walk to the end in time'
            assert status[DIAGNOSTIC_NAME]['fallen'] == 'false'
            odom = []
            h.helper('odom_once').create_subscription(
                Odometry, topics.GROUND_TRUTH_ODOM, lambda m: odom.append(m), 1)
            assert h.spin_until(lambda: odom, 10)
            end = odom[0].pose.pose.position
            assert end.x >= 3.6 and end.z > 0.7          # walked, still upright
            # P2 reaches the mux from its own process. On 2 loaded cores some periods go out
            # with P1 alone (P2 late); 885 of 4788 once, so the bound is a share, not a count.
            mux = status['torque_mux']
            sent, p1_only = int(mux['sent']), int(mux['sent_p1_only'])
            assert sent > 4000 and sent - p1_only >= 0.75 * sent, mux
    finally:
        stop_processes(procs)
        time.sleep(0.1)


def test_after_a_reset_the_tracking_restarts_the_nominal(harness):
    sim = harness.add(ScenarioSimNode)
    tracking = harness.add(TrackingNode)
    harness.add(TorqueMuxNode)
    helper = harness.helper('reset_client')
    log = TopicLog(helper, {topics.TRACKING_REFERENCE: JointState}, depth=5000)
    assert harness.spin_until(lambda: sim.t_ns >= 1.2e9, 120)
    from std_srvs.srv import Trigger
    client = helper.create_client(Trigger, '/biped_sim/reset')
    assert client.wait_for_service(timeout_sec=5)
    future = client.call_async(Trigger.Request())
    assert harness.spin_until(future.done, 10) and future.result().success
    reset_at = sim.t_ns
    assert harness.spin_until(lambda: sim.t_ns >= reset_at + 0.2e9, 60)
    assert tracking.episode_start_ns == reset_at
    gait = tracking.scenario.gait
    after = [m for m in log.messages[topics.TRACKING_REFERENCE]
             if stamp_ns(m.header.stamp) == reset_at + 100_000_000]
    assert after, 'no reference 0.1 s after the reset'
    # 0.1 s into the new episode the reference is the nominal's sample at t = 0.1 s again.
    assert np.allclose(after[0].position, gait.q[50])
    assert not sim.physics.fallen
    # An answer to the ended episode's last state is expected, not a fault (no warning).
    assert sim.gate.counters['stale'] == 0


@pytest.mark.slow
def test_a_restarted_tracking_controller_waits_for_the_next_episode(harness):
    # Restarted mid-walk, the nominal has moved on without the robot: the new controller
    # sends nothing, the lockstep simulator waits (sim time stands still, the state goes out
    # again), and the next episode is tracked from its start.
    sim = harness.add(ScenarioSimNode, {'command_timeout_s': 0.02})
    tracking = harness.add(TrackingNode)
    harness.add(TorqueMuxNode)
    assert harness.spin_until(lambda: sim.t_ns >= 1.5e9, 120)
    harness.remove(tracking, destroy=True)
    harness.spin_for(0.2)                 # its last answers, already on their way, arrive
    died_at = sim.t_ns
    log = TopicLog(harness.helper(), {topics.TRACKING_TORQUE: JointState}, depth=5000)
    again = harness.add(TrackingNode)
    assert harness.spin_until(lambda: again.idle_episode_ns == 0, 30)
    harness.spin_for(0.3)
    assert not log.messages[topics.TRACKING_TORQUE]
    assert sim.t_ns == died_at and sim.stepping.waiting and not sim.physics.fallen
    from std_srvs.srv import Trigger
    client = harness.helper('reset_client').create_client(Trigger, '/biped_sim/reset')
    assert client.wait_for_service(timeout_sec=5)
    future = client.call_async(Trigger.Request())
    assert harness.spin_until(future.done, 10) and future.result().success
    reset_at = sim.t_ns
    assert harness.spin_until(lambda: sim.t_ns >= reset_at + 0.5e9, 60)
    assert again.idle_episode_ns is None and not sim.physics.fallen
    stamps = [stamp_ns(m.header.stamp) for m in log.messages[topics.TRACKING_TORQUE]]
    assert stamps and min(stamps) >= reset_at


def test_each_nodes_diagnostics_carry_its_clock_and_its_own_hardware_id(harness):
    harness.add(TorqueMuxNode)
    harness.add(ZmpEstimatorNode)
    log = TopicLog(harness.helper(), {topics.DIAGNOSTICS: DiagnosticArray})
    seen = {}

    def collect():
        for m in log.messages[topics.DIAGNOSTICS]:
            for status in m.status:
                seen[status.name] = (status.hardware_id, stamp_ns(m.header.stamp))
        return {'torque_mux', 'zmp_estimator'} <= set(seen)
    assert harness.spin_until(collect, 5)
    for name in ('torque_mux', 'zmp_estimator'):
        hardware_id, stamp = seen[name]
        assert hardware_id == name and stamp > 0


@pytest.mark.slow
def test_two_namespaced_graphs_share_a_domain_without_cross_talk():
    graphs = [GraphHarness(args=['--ros-args', '-r', f'__ns:=/robot{k}']) for k in (1, 2)]
    with graphs[0] as h1, graphs[1] as h2:
        sims = []
        for h, slope in ((h1, 0.0), (h2, 3.0)):
            sims.append(h.add(ScenarioSimNode, {'slope_sagittal_deg': slope}))
            for node in (ZmpEstimatorNode, TrackingNode, TorqueMuxNode):
                h.add(node, {'slope_sagittal_deg': slope})
        end = time.monotonic() + 300
        while time.monotonic() < end and min(s.t_ns for s in sims) < 500_000_000:
            h1.executor.spin_once(timeout_sec=0.001)
            h2.executor.spin_once(timeout_sec=0.001)
        assert min(s.t_ns for s in sims) >= 500_000_000
        names = {n for n, _ in h1.helper('namespace_observer').get_topic_names_and_types()}
        for k in (1, 2):
            assert {f'/robot{k}/joint_states', f'/robot{k}/joint_torque_cmd',
                    f'/robot{k}/biped_sim/episode_start'} <= names
        assert '/joint_states' not in names and '/joint_torque_cmd' not in names
        for sim in sims:
            # Each simulator stepped on its own commands only: one per period, none refused.
            c = sim.gate.counters
            assert c['accepted'] == sim.t_ns // 2_000_000
            assert not any(c[r] for r in REJECT_REASONS), c
            assert not sim.physics.fallen


@pytest.mark.integration
def test_a_killed_garic_in_lockstep_stops_the_world_until_dds_sees_it_gone_then_p1_alone(
        monkeypatch):
    import signal
    # UDP only: a SIGKILLed process leaves its shared-memory segments behind, and they were
    # seen to stall a later graph of the same domain; over UDP the dead participant is dropped
    # when its lease runs out.
    monkeypatch.setenv('FASTDDS_BUILTIN_TRANSPORTS', 'UDPv4')
    exe = os.path.dirname(sys.executable)
    args = ['--ros-args', '-p', 'diagnostics_period_s:=0.2']
    names = ('zmp_estimator', 'tracking_controller', 'garic_compensator', 'torque_mux',
             'biped_sim')
    procs = {n: subprocess.Popen([os.path.join(exe, n)] + args, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL) for n in names}
    status = {}
    try:
        with GraphHarness() as h:
            def on_diagnostics(msg):
                for name in (DIAGNOSTIC_NAME, 'torque_mux'):
                    values = diagnostic_values(msg, name)
                    if values:
                        status[name] = values

            def sim_time():
                return float(status.get(DIAGNOSTIC_NAME, {}).get('sim_time_s', 0.0))
            h.helper('observer').create_subscription(DiagnosticArray, topics.DIAGNOSTICS,
                                                     on_diagnostics, 50)
            assert h.spin_until(lambda: sim_time() >= 2.0, 300), status
            procs['garic_compensator'].send_signal(signal.SIGKILL)
            killed_at = sim_time()
            # The mux waits for the P2 of the state until DDS drops the dead participant (at
            # once, or when its lease runs out: about 20 s with Fast DDS's defaults), then P1
            # goes out alone; nothing falls meanwhile.
            assert h.spin_until(lambda: sim_time() >= killed_at + 1.0, 120), status
            assert status[DIAGNOSTIC_NAME]['fallen'] == 'false'
            assert int(status['torque_mux']['p2_absent']) == 1
    finally:
        stop_processes(procs.values())
