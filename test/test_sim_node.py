"""The simulator node in-process: topics, standing, falls, determinism, the safety gate, reset."""

import math
import os
from pathlib import Path
import subprocess
import sys
import time

from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_sim.model.description import effort_limits_nm, JOINT_NAMES, NUM_JOINTS, urdf_path
from biped_sim.model.transforms import rotation_from_quat
from biped_sim.nodes.sim_node import DIAGNOSTIC_NAME
from biped_sim.physics.plant import GRAVITY_M_S2
from biped_sim.ros import topics
from biped_sim.ros.harness import PDHoldNode, TopicLog
from biped_sim.ros.messages import diagnostic_values, stamp_ns
from biped_sim.ros.param_specs import ParameterError
from biped_sim.ros.pubsub import latched_qos
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import Trigger

SECOND_NS = 1_000_000_000


class ScriptedCommander(Node):
    """Answers the k-th state with row k of `efforts` (for the joints `names`)."""

    def __init__(self, efforts, names=JOINT_NAMES, **kwargs):
        super().__init__('scripted_commander', **kwargs)
        self.efforts, self.names, self.k = efforts, list(names), 0
        self.enabled = True
        self.pub = self.create_publisher(JointState, topics.JOINT_TORQUE_CMD, 10)
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_state, 10)

    def _on_state(self, msg):
        if not self.enabled or self.k >= len(self.efforts):
            return
        cmd = JointState(name=self.names, effort=[float(e) for e in self.efforts[self.k]])
        cmd.header.stamp = msg.header.stamp
        self.pub.publish(cmd)
        self.k += 1


def latest_diagnostics(log):
    msgs = log.messages[topics.DIAGNOSTICS]
    return diagnostic_values(msgs[-1], DIAGNOSTIC_NAME) if msgs else {}


ALL_TOPICS = {
    topics.CLOCK: Clock, topics.JOINT_STATES: JointState, topics.IMU: Imu,
    topics.GROUND_TRUTH_ODOM: Odometry, topics.FOOT_WRENCH['left']: WrenchStamped,
    topics.FOOT_WRENCH['right']: WrenchStamped, topics.DIAGNOSTICS: DiagnosticArray,
}


@pytest.mark.parametrize('period_s', [0.002, 0.005])
def test_topics_types_frames_and_sim_time_stamps(harness, period_s):
    sim = harness.add(ScenarioSimNode, {'diagnostics_period_s': 0.1,
                                        'control_period_s': period_s})
    log = TopicLog(harness.helper(), ALL_TOPICS)
    harness.add(PDHoldNode)
    assert harness.spin_until(lambda: sim.t_ns >= 0.2 * SECOND_NS, 30)
    harness.spin_for(0.3)
    names_types = dict(harness.nodes[-1].get_topic_names_and_types())
    for name, msg_type in ALL_TOPICS.items():
        package = msg_type.__module__.split('.')[0]
        assert names_types[name] == [f'{package}/msg/{msg_type.__name__}']
        assert log.messages[name], name
    js = log.messages[topics.JOINT_STATES]
    assert list(js[-1].name) == list(JOINT_NAMES)
    assert len(js[-1].position) == len(js[-1].velocity) == len(js[-1].effort) == NUM_JOINTS
    # Sim-time stamps, one per control period; the initial state may repeat while held.
    stamps = sorted({stamp_ns(m.header.stamp) for m in js})
    assert len(stamps) > 10 and np.all(np.diff(stamps) == round(period_s * 1e9))
    clock = sorted({stamp_ns(m.clock) for m in log.messages[topics.CLOCK]})
    # One /clock per state; the spin may end between the two topics of the newest instant.
    horizon = min(clock[-1], stamps[-1])
    assert [c for c in clock if c <= horizon] == [s for s in stamps if s <= horizon]
    assert stamps[-1] - horizon <= round(period_s * 1e9)
    assert log.messages[topics.FOOT_WRENCH['left']][-1].header.frame_id == 'l_sole'
    assert log.messages[topics.FOOT_WRENCH['right']][-1].header.frame_id == 'r_sole'
    assert log.messages[topics.IMU][-1].header.frame_id == 'trunk'
    odom = log.messages[topics.GROUND_TRUTH_ODOM][-1]
    assert (odom.header.frame_id, odom.child_frame_id) == ('world', 'pelvis')
    for name in (topics.IMU, topics.GROUND_TRUTH_ODOM) + tuple(topics.FOOT_WRENCH.values()):
        # The newest instant's /joint_states may not have arrived when the spin ended.
        last = stamp_ns(log.messages[name][-1].header.stamp)
        assert last in stamps or last == stamps[-1] + round(period_s * 1e9)


@pytest.mark.slow
def test_quiet_standing_through_the_node(harness):
    sim = harness.add(ScenarioSimNode, {'initial_state': 'standing'})
    log = TopicLog(harness.helper(), {topics.FOOT_WRENCH['left']: WrenchStamped,
                                      topics.FOOT_WRENCH['right']: WrenchStamped}, depth=3000)
    harness.add(PDHoldNode)
    com_xy = []
    ok = harness.spin_until(lambda: sim.t_ns >= 5 * SECOND_NS
                            or com_xy.append(sim.physics.com_world_m()[:2]), 120)
    assert ok and not sim.physics.fallen
    left = log.messages[topics.FOOT_WRENCH['left']][-500:]
    right = log.messages[topics.FOOT_WRENCH['right']][-500:]
    fz = np.array([lw.wrench.force.z + rw.wrench.force.z for lw, rw in zip(left, right)])
    assert fz.mean() == pytest.approx(70.0 * GRAVITY_M_S2, rel=0.01)
    # On flat ground the soles are level at y = +/-0.09 about the origin: CoP in world from both.
    cop = []
    for lw, rw in zip(left, right):
        fl, fr = lw.wrench.force.z, rw.wrench.force.z
        cl = np.array([-lw.wrench.torque.y / fl, lw.wrench.torque.x / fl + 0.09])
        cr = np.array([-rw.wrench.torque.y / fr, rw.wrench.torque.x / fr - 0.09])
        cop.append((fl * cl + fr * cr) / (fl + fr))
    sole_x = sim.physics.state().sole_wrenches['left'].sole_position_world_m[0]
    cop_world = np.mean(cop, axis=0) + [sole_x, 0.0]
    assert np.linalg.norm(cop_world - np.mean(com_xy[-500:], axis=0)) < 0.005


def test_zero_torque_falls_and_diagnostics_say_so(harness):
    sim = harness.add(ScenarioSimNode, {'diagnostics_period_s': 0.1})
    log = TopicLog(harness.helper(), {topics.DIAGNOSTICS: DiagnosticArray})
    harness.add(ScriptedCommander, efforts=np.zeros((1500, NUM_JOINTS)))
    assert harness.spin_until(lambda: latest_diagnostics(log).get('fallen') == 'true', 60)
    assert sim.physics.fallen


def _joint_trajectory(harness_cls, efforts):
    with harness_cls() as h:
        sim = h.add(ScenarioSimNode, {'slope_sagittal_deg': 3.0, 'slope_frontal_deg': 2.0})
        log = TopicLog(h.helper(), {topics.JOINT_STATES: JointState}, depth=1000)
        h.add(ScriptedCommander, efforts=efforts)
        h.spin_until(lambda: sim.t_ns >= len(efforts) * 2_000_000, 60)
        h.spin_until(lambda: stamp_ns(log.messages[topics.JOINT_STATES][-1].header.stamp)
                     == sim.t_ns, 5)
        by_stamp = {stamp_ns(m.header.stamp): (tuple(m.position), tuple(m.velocity))
                    for m in log.messages[topics.JOINT_STATES]}
    return by_stamp


def test_lockstep_is_deterministic_with_either_executor():
    from biped_sim.ros.harness import GraphHarness
    efforts = np.random.default_rng(1).uniform(-30, 30, size=(150, NUM_JOINTS))
    a = _joint_trajectory(GraphHarness, efforts)
    b = _joint_trajectory(GraphHarness, efforts)
    c = _joint_trajectory(lambda: GraphHarness(executor='single_threaded'), efforts)
    assert len(a) == 151
    assert a == b == c


def test_an_unknown_executor_is_refused():
    from biped_sim.ros.harness import GraphHarness
    from biped_sim.ros.node_main import make_executor
    with pytest.raises(ValueError, match='executor'):
        GraphHarness(executor='multi_threaded')
    with pytest.raises(ValueError, match='executor'):
        make_executor('bogus')


BAD_COMMANDS = {
    'length_mismatch': (list(JOINT_NAMES), [0.0] * (NUM_JOINTS - 1)),
    'unknown_joint': (list(JOINT_NAMES[:-1]) + ['r_wrist'], [0.0] * NUM_JOINTS),
    'duplicate_joint': (list(JOINT_NAMES[:-1]) + [JOINT_NAMES[0]], [0.0] * NUM_JOINTS),
    'missing_joint': (list(JOINT_NAMES[:-1]), [0.0] * (NUM_JOINTS - 1)),
    'non_finite': (list(JOINT_NAMES), [0.0] * 5 + [math.nan] + [0.0] * 6 + [math.inf] + [0.0] * 5),
    'implausible': (list(JOINT_NAMES), [1e9] * 18),
}


def test_each_bad_command_is_rejected_counted_and_never_applied(harness):
    sim = harness.add(ScenarioSimNode)
    log = TopicLog(harness.helper(), {topics.JOINT_STATES: JointState,
                                      topics.DIAGNOSTICS: DiagnosticArray})
    pub = harness.nodes[-1].create_publisher(JointState, topics.JOINT_TORQUE_CMD, 10)
    harness.spin_until(lambda: pub.get_subscription_count() > 0, 5)
    for reason, (names, efforts) in BAD_COMMANDS.items():
        msg = JointState(name=names, effort=efforts)
        msg.header.stamp.nanosec = 0          # answers the waiting state at t = 0
        pub.publish(msg)
    stale = JointState(name=list(JOINT_NAMES), effort=[0.0] * NUM_JOINTS)
    stale.header.stamp.sec = 7                # a state that was never published
    pub.publish(stale)
    expected = dict.fromkeys(list(BAD_COMMANDS) + ['stale'], '1')
    assert harness.spin_until(
        lambda: all(latest_diagnostics(log).get(k) == v for k, v in expected.items()), 10)
    assert sim.t_ns == 0                      # nothing was stepped
    assert latest_diagnostics(log)['accepted'] == '0'
    assert all(np.all(np.isfinite(m.effort)) for m in log.messages[topics.JOINT_STATES])


def test_efforts_are_clipped_to_the_urdf_limits(harness):
    # Up to 10 x the limits a command is clipped and counted; beyond, it is rejected.
    sim = harness.add(ScenarioSimNode)
    limits = np.array(effort_limits_nm())
    harness.add(ScriptedCommander, efforts=np.tile(5.0 * limits, (3, 1)))
    assert harness.spin_until(lambda: sim.t_ns >= 3 * 2_000_000, 10)
    assert np.allclose(sim.physics.state().tau_applied_nm, sim.physics.effort_limit_nm)
    assert sim.gate.counters['clipped_commands'] == 3 and sim.gate.counters['implausible'] == 0


def test_in_lockstep_a_missing_command_stops_sim_time_and_the_state_goes_out_again(harness):
    # Lockstep never depends on the wall clock: a stalled or dead controller freezes the world.
    sim = harness.add(ScenarioSimNode, {'command_timeout_s': 0.1})
    pd = harness.add(PDHoldNode)
    log = TopicLog(harness.helper(), {topics.JOINT_STATES: JointState}, depth=1000)
    assert harness.spin_until(lambda: sim.t_ns >= 0.1 * SECOND_NS, 30)
    harness.remove(pd)                        # the controller dies
    harness.spin_for(0.05)
    stopped_at = sim.t_ns
    q = sim.physics.state().q_rad
    harness.spin_for(0.5)                     # several timeouts of wall time
    assert sim.t_ns == stopped_at and sim.gate.counters['fallback_steps'] == 0
    assert sim.gate.counters['missed_deadlines'] >= 3 and sim.stepping.waiting
    assert np.array_equal(sim.physics.state().q_rad, q)
    again = [m for m in log.messages[topics.JOINT_STATES]
             if stamp_ns(m.header.stamp) == stopped_at]
    assert len(again) >= 3                    # the waiting state, sent again each timeout
    harness.executor.add_node(pd)             # a controller again: the walk goes on
    assert harness.spin_until(lambda: sim.t_ns > stopped_at, 10) and not sim.stepping.waiting


@pytest.mark.parametrize('stepping', ['lockstep', 'realtime'])
def test_held_initial_state_waits_for_the_first_command(harness, stepping):
    sim = harness.add(ScenarioSimNode, {'command_timeout_s': 0.05, 'stepping': stepping})
    log = TopicLog(harness.helper(), {topics.JOINT_STATES: JointState}, depth=1000)
    harness.spin_for(0.3)
    assert sim.t_ns == 0 and sim.gate.counters['fallback_steps'] == 0
    held = log.messages[topics.JOINT_STATES]
    assert held and all(stamp_ns(m.header.stamp) == 0 for m in held)   # republished, unstepped


def test_reset_service_restores_the_initial_state_and_time_moves_on(harness):
    sim = harness.add(ScenarioSimNode)
    harness.add(ScriptedCommander, efforts=np.zeros((100, NUM_JOINTS)))
    assert harness.spin_until(lambda: sim.t_ns >= 100 * 2_000_000, 20)
    q_before = sim.physics.state().q_rad
    client = harness.helper('reset_client').create_client(Trigger, '/biped_sim/reset')
    assert client.wait_for_service(timeout_sec=5)
    future = client.call_async(Trigger.Request())
    assert harness.spin_until(future.done, 5) and future.result().success
    assert sim.t_ns == 101 * 2_000_000
    q_after = sim.physics.state().q_rad
    assert np.allclose(q_after, sim.initial.q_rad, atol=1e-3)     # settled into contact
    assert not np.allclose(q_before, q_after, atol=1e-3)
    assert not sim.physics.fallen


def test_realtime_mode_holds_the_command_and_falls_back_when_it_goes_stale(harness):
    sim = harness.add(ScenarioSimNode, {'stepping': 'realtime', 'realtime_hold_s': 0.05})
    pd = harness.add(PDHoldNode)
    assert harness.spin_until(lambda: sim.t_ns >= 0.2 * SECOND_NS, 30)
    assert pd.answered > 0 and sim.gate.counters['accepted'] > 0
    # In one executor the answer usually comes before the next tick (late ticks catch up).
    ages = sim.stepping.command_age_counts
    assert ages['0'] > 0 and sum(ages.values()) >= sim.t_ns // sim.period_ns - 1
    harness.remove(pd)
    before = sim.gate.counters['fallback_steps']
    t_stop = sim.t_ns
    assert harness.spin_until(lambda: sim.t_ns >= t_stop + 0.15 * SECOND_NS, 10)
    # The dead controller's last torque is applied for at most realtime_hold_s of sim time.
    held = sim.t_ns - t_stop - (sim.gate.counters['fallback_steps'] - before) * sim.period_ns
    assert sim.gate.counters['fallback_steps'] > before
    assert held <= 0.05 * SECOND_NS + 2 * sim.period_ns
    harness.executor.add_node(pd)


@pytest.mark.slow
def test_a_standing_robot_whose_controller_dies_still_stands_after_5_s(harness):
    # Realtime, no controller from the start (hold_until_first_command off): every period is
    # the hold fallback from the standing pose, whatever the machine's load (a controller's
    # late commands would mix in otherwise: under load that made this test flaky).
    sim = harness.add(ScenarioSimNode, {'stepping': 'realtime', 'initial_state': 'standing',
                                        'hold_until_first_command': False})
    q_start = sim.physics.state().q_rad
    assert harness.spin_until(lambda: sim.t_ns >= 5.0 * SECOND_NS, 120)
    assert sim.gate.counters['fallback_steps'] * sim.period_ns == sim.t_ns
    assert not sim.physics.fallen
    assert np.degrees(np.abs(sim.physics.state().q_rad - q_start)).max() < 1.0
    bound = sim.p['fallback_effort_fraction'] * sim.physics.effort_limit_nm
    assert np.all(np.abs(sim.physics.state().tau_applied_nm) <= bound + 1e-6)


def test_realtime_without_holding_starts_its_clock_at_start_up(harness):
    # No controller and no hold: the joints are braked from the first tick, at the wall
    # clock's pace from the node's start (not from the machine's boot).
    sim = harness.add(ScenarioSimNode, {'stepping': 'realtime', 'hold_until_first_command': False})
    started = time.monotonic()
    harness.spin_for(0.3)
    elapsed_periods = (time.monotonic() - started) * SECOND_NS / sim.period_ns
    # A slow machine may drop some periods; a clock started at boot would drop millions.
    assert sim.stepping.pacer.dropped + sim.t_ns // sim.period_ns <= elapsed_periods + 50
    assert sim.t_ns > 0
    assert sim.gate.counters['fallback_steps'] == sim.t_ns // sim.period_ns


@pytest.mark.parametrize('name, value', [('friction', -1.0), ('stepping', 'fast'),
                                         ('control_period_s', 0.0015),
                                         ('initial_anchor_xy_m', [1.0])])
def test_a_bad_parameter_stops_the_node_naming_it(harness, name, value):
    with pytest.raises(ParameterError, match=name):
        harness.add(ScenarioSimNode, {name: value})


def test_the_params_file_and_command_line_overrides_reach_the_node():
    from biped_sim.ros.harness import GraphHarness
    config = Path(__file__).resolve().parents[1] / 'config' / 'biped.yaml'
    args = ['--ros-args', '--params-file', str(config), '-p', 'slope_sagittal_deg:=3',
            '-p', 'biped_sim:command_timeout_s:=0.25']
    with GraphHarness(args=args) as h:
        sim = h.add(ScenarioSimNode)
        assert sim.p['slope_sagittal_deg'] == 3.0       # an integer on the command line
        assert sim.p['command_timeout_s'] == 0.25
        assert sim.physics.config.slope_sagittal_deg == 3.0
        assert sim.p['stepping'] == 'lockstep'


@pytest.mark.parametrize('extra, expected', [
    # The README's recipe: a -p after the file wins over the file.
    (['-p', 'stepping:=realtime', '-p', 'realtime_hold_s:=0.1'],
     {'stepping': 'realtime', 'realtime_hold_s': 0.1}),
    (['-p', 'friction:=2'], {'friction': 2.0, 'stepping': 'lockstep'}),
])
def test_a_command_line_override_wins_over_the_params_file(extra, expected):
    from biped_sim.ros.harness import GraphHarness
    config = Path(__file__).resolve().parents[1] / 'config' / 'biped.yaml'
    with GraphHarness(args=['--ros-args', '--params-file', str(config)] + extra) as h:
        sim = h.add(ScenarioSimNode)
        for name, value in expected.items():
            assert sim.p[name] == value, name


@pytest.mark.parametrize('extra, name', [
    (['-p', 'stepping:=warp'], 'stepping'), (['-p', 'command_timeout_s:=-1.0'],
                                             'command_timeout_s'),
    (['-p', 'natural_frequency_rad_s:=-5.0'], 'natural_frequency_rad_s')])
def test_a_bad_command_line_override_of_the_file_stops_the_node(extra, name):
    from biped_control.nodes.tracking_node import TrackingNode
    from biped_sim.ros.harness import GraphHarness
    config = Path(__file__).resolve().parents[1] / 'config' / 'biped.yaml'
    node = TrackingNode if name == 'natural_frequency_rad_s' else ScenarioSimNode
    with GraphHarness(args=['--ros-args', '--params-file', str(config)] + extra) as h:
        with pytest.raises(ParameterError, match=name):
            h.add(node)


def test_list_parameters_take_integers_and_refuse_a_bare_string(tmp_path):
    from biped_sim.nodes.bag_recorder_node import BagRecorderNode
    from biped_sim.ros.harness import GraphHarness
    args = ['--ros-args', '-p', 'initial_base_twist:=[0,0,0,0,0,1]', '-p', 'topics:=/zmp',
            '-p', f'output:={tmp_path / "bag"}']
    with GraphHarness(args=args) as h:
        sim = h.add(ScenarioSimNode, {'initial_state': 'custom'})
        assert sim.p['initial_base_twist'] == [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        assert list(sim.get_parameter('initial_base_twist').value) == sim.p['initial_base_twist']
        with pytest.raises(ParameterError, match="'topics' = '/zmp'.*a list of strings"):
            h.add(BagRecorderNode)


def test_a_misspelled_override_is_reported():
    from biped_sim.ros.harness import GraphHarness
    from biped_sim.ros.declare import unknown_override_warnings
    config = Path(__file__).resolve().parents[1] / 'config' / 'biped.yaml'
    args = ['--ros-args', '--params-file', str(config), '-p', 'steping:=realtime']
    with GraphHarness(args=args) as h:
        sim = h.add(ScenarioSimNode)
        assert sim.p['stepping'] == 'lockstep'
        warnings = unknown_override_warnings(set(sim._parameters),
                                             set(sim._parameter_overrides))
        assert len(warnings) == 1 and "did you mean 'stepping'" in warnings[0]


@pytest.mark.integration
def test_the_executable_exits_with_a_message_on_a_bad_parameter():
    env = dict(os.environ)
    proc = subprocess.run(
        [sys.executable, '-m', 'biped_control.nodes.scenario_sim_node', '--ros-args', '-p',
         'fall_tilt_deg:=400.0'],
        env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "parameter 'fall_tilt_deg'" in proc.stderr and '[0, 180]' in proc.stderr


def test_paper_half_step_deviation_is_applied_once_at_its_time_and_rearmed_by_reset(harness):
    sim = harness.add(ScenarioSimNode, {'scenario': 'paper_half_step', 'deviation_max_deg': 10.0,
                                        'seed': 3})
    calls = []
    original = sim.physics.perturb_joints

    def spy(dq_rad, keep_sole=None):
        calls.append((sim.t_ns, np.array(dq_rad), keep_sole, sim.physics.state().q_rad))
        applied = original(dq_rad, keep_sole)
        calls[-1] += (applied, sim.physics.state().q_rad)
        return applied

    sim.physics.perturb_joints = spy
    harness.add(PDHoldNode)
    sc = sim.scenario
    due_ns = round((sc.perturb_at_s - sc.t_start_s) * SECOND_NS)
    assert harness.spin_until(lambda: sim.t_ns >= due_ns + 50 * 2_000_000, 60)
    assert len(calls) == 1
    t_ns, dq, keep, q_before, applied, q_after = calls[0]
    assert due_ns <= t_ns < due_ns + 2_000_000
    assert np.array_equal(dq, sc.deviation_rad) and np.abs(dq).max() > np.radians(5)
    assert keep == sc.perturb_stance and keep in ('left', 'right')
    assert np.allclose(q_after - q_before, applied, atol=1e-9)
    assert not sim.deviation.pending
    client = harness.helper('reset_client').create_client(Trigger, '/biped_sim/reset')
    assert client.wait_for_service(timeout_sec=5)
    future = client.call_async(Trigger.Request())
    assert harness.spin_until(future.done, 5) and future.result().success
    assert sim.deviation.pending and sim.stepping.episode_start_ns == sim.t_ns


def test_walk_has_no_scheduled_deviation(harness):
    sim = harness.add(ScenarioSimNode, {'scenario': 'walk'})
    assert sim.scenario.perturb_at_s is None and not sim.deviation.pending


def test_callbacks_end_quietly_only_once_the_context_has_shut_down():
    from types import SimpleNamespace

    from biped_sim.ros.pubsub import quiet_at_shutdown

    def publish_fails(*_):
        raise RuntimeError("Failed to publish: publisher's context is invalid")

    alive = SimpleNamespace(context=SimpleNamespace(ok=lambda: True))
    stopped = SimpleNamespace(context=SimpleNamespace(ok=lambda: False))
    with pytest.raises(RuntimeError):
        quiet_at_shutdown(alive, publish_fails)('msg')
    assert quiet_at_shutdown(stopped, publish_fails)('msg') is None
    assert quiet_at_shutdown(alive, lambda m: m + 1)(1) == 2


def test_a_destroyed_nodes_callback_ends_quietly_a_destroyed_endpoint_of_a_live_one_raises(
        harness):
    from biped_sim.ros.pubsub import quiet_at_shutdown
    from rclpy.exceptions import InvalidHandle
    from std_msgs.msg import Int32
    gone, alive = harness.helper('gone'), harness.helper('alive')
    pub_gone = gone.create_publisher(Int32, '/guard_test_a', 1)
    pub_alive = alive.create_publisher(Int32, '/guard_test_b', 1)
    alive.destroy_publisher(pub_alive)
    harness.remove(gone, destroy=True)
    assert quiet_at_shutdown(gone, pub_gone.publish)(Int32()) is None
    with pytest.raises(InvalidHandle):
        quiet_at_shutdown(alive, pub_alive.publish)(Int32())


def test_a_removed_node_runs_no_callback_after_remove_returns(harness):
    from std_msgs.msg import Int32
    source, sink = harness.helper('source'), harness.helper('sink')
    got = []
    sink.create_subscription(Int32, '/remove_test', lambda m: got.append(m.data), 100)
    pub = source.create_publisher(Int32, '/remove_test', 100)
    assert harness.spin_until(lambda: pub.get_subscription_count() == 1, 10)
    harness.spin_for(0.2)              # both ends matched
    for k in range(20):
        pub.publish(Int32(data=k))
    time.sleep(0.2)                    # delivered and queued, not yet run
    assert not got
    harness.remove(sink)
    assert got == list(range(20))      # what was queued ran before remove returned
    pub.publish(Int32(data=99))
    harness.spin_for(0.3)
    assert got == list(range(20))      # and nothing after
    harness.executor.add_node(sink)    # and back: it runs again
    pub.publish(Int32(data=100))
    assert harness.spin_until(lambda: got and got[-1] == 100, 10)


def test_the_urdf_is_latched_on_robot_description(harness):
    from std_msgs.msg import String
    harness.add(ScenarioSimNode)
    got = []
    harness.helper('description_reader').create_subscription(
        String, topics.ROBOT_DESCRIPTION, got.append, latched_qos())
    assert harness.spin_until(lambda: got, 10)       # subscribed after it was published
    assert got[0].data == urdf_path().read_text(encoding='utf-8') and '<robot' in got[0].data


def test_the_tf_messages_compose_to_the_simulators_sole_poses():
    # What /tf and /tf_static carry (built without tf2_msgs), chained world -> sole, against
    # PyBullet's own sole poses of a displaced state.
    from biped_sim.model.description import urdf_path as path
    from biped_sim.model.frames import KinematicTree
    from biped_sim.model.transforms import pose_matrix
    from biped_sim.physics.plant import BipedPhysics, standing_initial_state
    from biped_sim.physics.sim_config import SimConfig
    from biped_sim.ros.tf_broadcast import state_transforms, static_transforms
    tree = KinematicTree(path().read_text(encoding='utf-8'))
    sim = BipedPhysics(SimConfig(slope_sagittal_deg=3.0))
    try:
        sim.reset(standing_initial_state(3.0))
        sim.perturb_joints(np.radians(np.linspace(-4.0, 4.0, NUM_JOINTS)))
        state = sim.state()
    finally:
        sim.close()
    msgs = state_transforms(tree, state, 123) + static_transforms(tree)
    parent_of = {m.child_frame_id: m for m in msgs}

    def world_pose(frame):
        m = parent_of[frame]
        t, r = m.transform.translation, m.transform.rotation
        local = pose_matrix([t.x, t.y, t.z], [r.x, r.y, r.z, r.w])
        return local if m.header.frame_id == topics.WORLD_FRAME else world_pose(
            m.header.frame_id) @ local
    for side, wrench in state.sole_wrenches.items():
        pose = world_pose(f'{side[0]}_sole')
        assert np.allclose(pose[:3, 3], wrench.sole_position_world_m, atol=1e-6)
        assert np.allclose(pose[:3, :3], rotation_from_quat(wrench.sole_quat_world_xyzw),
                           atol=1e-6)
