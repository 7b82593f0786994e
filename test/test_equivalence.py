"""The study's numbers come from the graph's code: the same trial three ways, bit for bit.

The slope half-step with a seeded deviation, GARIC learning online, run (a) by the in-process
study (`trials.run_trial`), (b) by the five nodes in one executor in lockstep and (c) by the
five executables as separate processes in lockstep: the torques the simulator applies and the
measured ZMP are the same floats, period by period. A push on the trunk just before the
half-step's touchdown (the study's `pushes`, the graph's /biped_sim/push) is part of the trial:
the landing sole rolls, and for some periods the tracking law and its posture copy take the
base's rotation from /imu's gyro (`dynamics/base_velocity.py`; asserted).
"""

import os
import subprocess
import sys
import time

from biped_control.dynamics.base_velocity import base_velocity
from biped_control.gait import scenarios
from biped_control.gait.step_recovery import RecoveryParams, StepRecovery
from biped_control.nodes.garic_node import GaricNode
from biped_control.nodes.mux_node import TorqueMuxNode
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.nodes.zmp_node import ZmpEstimatorNode
from biped_control.study import cases as study
from biped_control.study.garic_trials import CompensatorHook
from biped_control.study.recording import Recorder
from biped_control.study.trials import run_trial
from biped_control.tracking import computed_torque
from biped_sim.physics.push import Push
from biped_sim.ros import topics
from biped_sim.ros.harness import GraphHarness, stop_processes, TopicLog
from biped_sim.ros.messages import push_msg, stamp_ns
from biped_sim.ros.pubsub import latched_qos
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, WrenchStamped
import numpy as np
import pytest
from sensor_msgs.msg import JointState

# Seed 4 loses its stance soles for a few periods (no /zmp then): the paths must agree on that
# too.
SEED, DEVIATION_DEG, SLOPE_DEG = 4, 5.0, (3.0, 2.0)
PARAMS = {'scenario': 'paper_half_step', 'seed': SEED, 'deviation_max_deg': DEVIATION_DEG,
          'slope_sagittal_deg': SLOPE_DEG[0], 'slope_frontal_deg': SLOPE_DEG[1]}
PERIOD_NS = 2_000_000
PUSH = Push('trunk', (-200.0, 40.0, 0.0), (0.0, 0.0, 1.0), 3_000_000_000, 100_000_000)
GRAPH_INPUTS = {topics.JOINT_TORQUE_CMD: JointState, topics.ZMP: PointStamped}


def study_trace(recovery=None, log=None):
    """Return (applied torques (K, 18), ZMP (K, 2)) of the in-process trial, GARIC learning.

    `recovery` (RecoveryParams) turns on stepping; `log`, a dict, gets the trial's log.
    """
    sc = scenarios.build('paper_half_step', seed=SEED, deviation_max_deg=DEVIATION_DEG)
    compensator = study.make_compensator('fuzzy', study.load_rules(), SEED, learning=True)
    rec = Recorder(CompensatorHook.for_trial(compensator, sc.gait, recovery))
    applied, from_gyro = [], []

    def counted(*args):
        v, used = base_velocity(*args)
        from_gyro.append(used)
        return v, used
    computed_torque.base_velocity = counted
    try:
        out = run_trial(sc, slope=SLOPE_DEG, compensator=rec, pushes=[PUSH], recovery=recovery,
                        observer=lambda sim: applied.append(sim.state().tau_applied_nm.copy()))
    finally:
        computed_torque.base_velocity = base_velocity
    assert len(applied) == len(rec.t_s) > 1000
    assert recovery is not None or sum(from_gyro) > 0, 'the trial no longer takes the gyro branch'
    if log is not None:
        log['trial'] = out
    return np.array(applied), np.array(rec.zmp_m)


def graph_trace(log, episode_start_ns, periods):
    """Return the graph's (commands (K, 18), ZMP (K, 2)) for the episode's first periods."""
    cmd = {stamp_ns(m.header.stamp): m.effort for m in log.messages[topics.JOINT_TORQUE_CMD]}
    zmp = {stamp_ns(m.header.stamp): (m.point.x, m.point.y) for m in log.messages[topics.ZMP]}
    stamps = [episode_start_ns + k * PERIOD_NS for k in range(periods)]
    assert all(s in cmd for s in stamps), 'a period has no command'
    # No /zmp for a state without a loaded sole: NaN, as the study records it.
    return (np.array([cmd[s] for s in stamps]),
            np.array([zmp.get(s, (np.nan, np.nan)) for s in stamps]))


def push_when_heard(h, node):
    """Publish PUSH once the simulator subscribes to pushes; return the publisher."""
    pub = node.create_publisher(WrenchStamped, topics.PUSH, 10)
    assert h.spin_until(lambda: pub.get_subscription_count() > 0, 60), 'no push subscriber'
    pub.publish(push_msg(PUSH))
    return pub


def assert_identical(graph, reference):
    """Assert that the graph's torques and ZMP equal the study's, bit for bit."""
    for what, a, b in zip(('torque', 'ZMP'), graph, reference):
        same = (a == b) | (np.isnan(a) & np.isnan(b))
        first = int(np.argmin(same.all(axis=1)))
        assert same.all(), f'{what} differs first at period {first}: {a[first]} vs {b[first]}'


@pytest.fixture(scope='module')
def reference():
    return study_trace()


@pytest.mark.slow
def test_the_nodes_in_one_executor_give_the_studys_torques_and_zmp(reference):
    in_one_executor(PARAMS, reference)


@pytest.mark.slow
def test_with_stepping_the_nodes_in_one_executor_give_the_studys_torques_and_zmp(monkeypatch):
    # The tracking node's step recovery takes the posture offsets of the previous state's P2
    # from /garic/torque, as the study hands on the hook's; the trial moves footholds.
    log = {}
    calls = []
    update = StepRecovery.update

    def counted(self, *args, **kwargs):
        calls.append(kwargs.get('offset') is not None)
        return update(self, *args, **kwargs)
    monkeypatch.setattr(StepRecovery, 'update', counted)
    reference = study_trace(RecoveryParams(), log)
    assert log['trial'].recovery_steps, 'the trial no longer moves a foothold'
    assert sum(calls) > 0.9 * len(calls), 'the offsets do not reach the recovery'
    in_one_executor(dict(PARAMS, recovery='stepping'), reference)


def in_one_executor(params, reference):
    """Run the five nodes with `params` in one executor; assert the study's `reference`."""
    periods = len(reference[0])
    with GraphHarness() as h:
        log = TopicLog(h.helper(), GRAPH_INPUTS, depth=100_000)
        for node in (ZmpEstimatorNode, TrackingNode, GaricNode, TorqueMuxNode):
            h.add(node, params)
        sim = h.add(ScenarioSimNode, params)
        push_when_heard(h, h.helper('pusher'))
        assert h.spin_until(lambda: sim.push_counts['pushes_accepted'] == 1, 10)
        start_ns = sim.stepping.episode_start_ns
        assert h.spin_until(lambda: sim.t_ns >= start_ns + periods * PERIOD_NS, 600)
        h.spin_for(0.2)
        assert_identical(graph_trace(log, start_ns, periods), reference)


@pytest.mark.integration
def test_the_executables_as_separate_processes_give_the_studys_torques_and_zmp(reference):
    separate_processes(PARAMS, reference)


@pytest.mark.integration
def test_with_stepping_the_executables_as_separate_processes_give_the_studys_torques():
    # Across processes the P2 of the state before may come after the state: it is waited for.
    separate_processes(dict(PARAMS, recovery='stepping'), study_trace(RecoveryParams()))


def separate_processes(params, reference):
    """Run the five executables with `params` in lockstep; assert the study's `reference`."""
    periods = len(reference[0])
    exe = os.path.dirname(sys.executable)
    args = ['--ros-args'] + [a for k, v in params.items() for a in ('-p', f'{k}:={v}')]

    def start(name):
        return subprocess.Popen([os.path.join(exe, name)] + args, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    # The controllers first, the simulator once they are in the graph: its first state must
    # find GARIC known to the mux, or the first command goes out without P2.
    procs = [start(n) for n in ('zmp_estimator', 'tracking_controller', 'garic_compensator',
                                'torque_mux')]
    try:
        with GraphHarness() as h:
            node = h.helper('observer')
            log = TopicLog(node, GRAPH_INPUTS, depth=100_000)
            episode = []
            latched = latched_qos()
            node.create_subscription(Time, topics.EPISODE_START,
                                     lambda m: episode.append(stamp_ns(m)), latched)
            assert h.spin_until(lambda: all(node.count_publishers(t) for t in (
                topics.TRACKING_TORQUE, topics.GARIC_TORQUE, topics.JOINT_TORQUE_CMD,
                topics.ZMP)), 60), 'the controllers did not come up'
            h.spin_for(1.0)
            procs.append(start('biped_sim'))
            push_when_heard(h, node)
            done = h.spin_until(lambda: episode and len(
                log.messages[topics.JOINT_TORQUE_CMD]) >= periods, 900)
            assert done, 'the separate processes did not run the trial in time'
            h.spin_for(0.5)
            assert_identical(graph_trace(log, episode[0], periods), reference)
    finally:
        stop_processes(procs)
        time.sleep(0.1)
