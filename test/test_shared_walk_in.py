"""Trials that share their walk-in are the fresh trials, bit for bit (`shared_walk_in`)."""

import dataclasses

from biped_control.gait import scenarios
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.garic import compensator as comp
from biped_control.study import cases
from biped_control.study.garic_trials import column
from biped_control.study.jobs import share_walk_ins, TrialJob
from biped_control.study.shared_walk_in import run_seeds, SharedWalkIn
from biped_control.study.trials import TrialLoop
from biped_sim.physics.plant import BipedPhysics
from biped_sim.physics.sim_config import SimConfig
from biped_sim.ros.bag import BagWriter, deserialize
import numpy as np
import pytest
from rosbags.rosbag2 import Reader

SLOPE = (3.0, 2.0)


def half_step(seed, deviation_max_deg=10.0):
    return scenarios.build('paper_half_step', seed=seed, deviation_max_deg=deviation_max_deg,
                           slope_sagittal_deg=SLOPE[0], slope_frontal_deg=SLOPE[1])


def test_the_world_restored_steps_on_as_it_did():
    sim = BipedPhysics(SimConfig(slope_sagittal_deg=3.0))
    try:
        tau = np.linspace(-20.0, 20.0, 18)
        for _ in range(20):
            sim.step(tau)
        saved = sim.save()
        runs = []
        for restored in (False, True):
            if restored:
                sim.restore(saved)
            states = []
            for k in range(30):
                sim.set_external_wrenches({'trunk': ([0.0, 50.0 * (k < 5), 0.0], [0.0] * 3)})
                sim.step(tau * 0.5)
                s = sim.state()
                states.append(np.concatenate([
                    s.q_rad, s.qd_rad_s, s.trunk_specific_force_trunk_m_s2,
                    s.sole_wrenches['left'].force_n, [sim.t_s]]))
            runs.append(np.array(states))
        assert np.array_equal(runs[0], runs[1])
        assert sim.t_s == pytest.approx(0.1)
    finally:
        sim.close()


def test_a_trial_resumes_only_from_before_its_deviation_and_with_its_own_scenario():
    loop = TrialLoop(half_step(1))
    try:
        for _ in range(5):
            loop.step()
        saved = loop.save()
        with pytest.raises(ValueError, match='same scenario'):
            TrialLoop.resume(saved, scenarios.build('walk', steps=5))
        while not loop.deviation_due:
            loop.step()
        loop.step()
        with pytest.raises(ValueError, match='before its deviation'):
            TrialLoop.resume(loop.save(), half_step(2))
    finally:
        loop.close()


def test_learning_compensators_do_not_share_a_walk_in():
    comp = cases.make_compensator('fuzzy', cases.load_rules(), 0, learning=True)
    with pytest.raises(ValueError, match='learning off'):
        run_seeds('fuzzy', [half_step(1)], SLOPE, [1], comp)


def test_walk_ins_are_shared_by_at_most_so_many_trials(tmp_path):
    trials = [TrialJob(tmp_path, 'tracking', 'tracking', '', f'half_step_seed{k}',
                       'paper_half_step', {'seed': k}, SLOPE, k, None) for k in range(21)]
    assert [len(j.trials) for j in share_walk_ins(trials)] == [21]
    assert [len(j.trials) for j in share_walk_ins(trials, most=8)] == [7, 7, 7]
    assert [t for j in share_walk_ins(trials, most=5) for t in j.trials] == trials


@pytest.mark.slow
def test_shared_walk_in_trials_and_their_bags_equal_fresh_trials(tmp_path):
    rules = cases.load_rules()
    # Seed 2 falls in its window, seed 3 does not; no deviation at all is a third kind.
    scs = [half_step(2), half_step(3), half_step(0, deviation_max_deg=0.0)]
    seeds = [2, 3, 0]
    fresh = []
    for n, (sc, seed) in enumerate(zip(scs, seeds)):
        with BagWriter(tmp_path / f'fresh{n}', {'run': str(n)}) as bag:
            fresh.append(cases.run('fuzzy', sc, SLOPE, seed,
                                   cases.make_compensator('fuzzy', rules, 0), bag))
    bags = [BagWriter(tmp_path / f'shared{n}', {'run': str(n)}) for n in range(len(scs))]
    for bag in bags:
        bag.__enter__()
    shared = run_seeds('fuzzy', scs, SLOPE, seeds, cases.make_compensator(
        'fuzzy', rules, 0), bags)
    for bag in bags:
        bag.__exit__(None, None, None)
    assert fresh[0].fell and not fresh[1].fell
    for n, (a, b) in enumerate(zip(fresh, shared)):
        assert a.fell_at_s == b.fell_at_s and a.seed == b.seed
        for field in ('zmp_error_m', 'joint_error_rad', 'learning', 'rms_zmp_m', 't_s'):
            assert np.array_equal(getattr(a, field), getattr(b, field), equal_nan=True), field
        assert a.min_margin_m == b.min_margin_m
        assert raw_messages(tmp_path / f'fresh{n}') == raw_messages(tmp_path / f'shared{n}')


@pytest.mark.slow
def test_a_fall_in_the_walk_in_and_a_step_recovery_are_each_trials_own():
    # Tracking alone falls on 5 deg frontal ground before the half-step's deviation (2.5 s).
    steep = (0.0, 5.0)
    scs = [scenarios.build('paper_half_step', seed=k, deviation_max_deg=10.0,
                           slope_frontal_deg=steep[1]) for k in (1, 2)]
    fresh = [cases.run('tracking', sc, steep, k, None) for k, sc in zip((1, 2), scs)]
    shared = run_seeds('tracking', scs, steep, [1, 2], None)
    assert fresh[0].fell_at_s < scs[0].window_s[0]
    assert [r.fell_at_s for r in shared] == [r.fell_at_s for r in fresh]
    for a, b in zip(fresh, shared):
        assert np.array_equal(a.recorder.zmp_m, b.recorder.zmp_m, equal_nan=True)
    # With balance recovery by stepping, whose plan the walk-in's copy carries on.
    stepping = RecoveryParams()
    sc = half_step(3)
    a = cases.run('tracking', sc, SLOPE, 3, None, recovery=stepping)
    b, = run_seeds('tracking', [sc], SLOPE, [3], None, recovery=stepping)
    assert a.recovery_steps and a.recovery_steps == b.recovery_steps
    assert np.array_equal(a.zmp_error_m, b.zmp_error_m, equal_nan=True)


def raw_messages(path):
    """Return a bag's messages as plain values (CDR's padding bytes are not initialised)."""
    with Reader(path) as reader:
        return [(c.topic, t_ns, plain(deserialize(raw, c.msgtype)))
                for c, t_ns, raw in reader.messages()]


def plain(value):
    if dataclasses.is_dataclass(value):
        return tuple(plain(getattr(value, f.name)) for f in dataclasses.fields(value))
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, (list, tuple)):
        return tuple(plain(v) for v in value)
    return value


@pytest.mark.slow
def test_a_training_trial_learns_from_its_deviation_on():
    config = cases.load_rules()
    learner = comp.from_config(config, seed=1000, learning=True)
    initial = {k: v.copy() for k, v in vars(learner.garic.aen).items()}
    scs = [half_step(1001), half_step(1002)]
    with SharedWalkIn('garic', scs[0], SLOPE, comp.from_config(config, seed=1000,
                                                               learning=False)) as walk_in:
        results = [walk_in.trial(sc, 1001 + k, learner=learner.garic)
                   for k, sc in enumerate(scs)]
        walker = walk_in.saved.own['compensator'].hook.compensator.garic
        assert all(np.array_equal(getattr(walker.aen, k), v) for k, v in initial.items())
    # The critic learns at the first failure (its output weights start at zero, so r_hat is 0
    # until then).
    assert any(not np.array_equal(getattr(learner.garic.aen, k), v) for k, v in initial.items())
    logs = [r.learning for r in results]
    t = column(logs[0], 't_s')
    before = t < scs[0].window_s[0] - 1e-9
    # The walk-in is shared and learns nothing; each trial starts learning at its deviation,
    # with r_hat = 0 (a new trial).
    assert before.any() and np.array_equal(logs[0][before], logs[1][:before.sum()])
    assert column(logs[0], 'internal_reinforcement')[before.sum()] == 0.0
    assert not np.array_equal(logs[0][~before][:50], logs[1][before.sum():][:50])
