"""The biped's GARIC compensator core and its weights file, without ROS."""

import copy
from dataclasses import replace
from pathlib import Path

from biped_control.dynamics import robot_model as dyn
from biped_control.garic import compensator as comp
from biped_control.garic import weights as garic_weights
from biped_control.study.cases import load_rules as study_rules
from biped_sim.model.description import COMPENSATION_JOINTS, JOINT_NAMES, standing_pose
import numpy as np
import pytest
import yaml

CONFIG = yaml.safe_load((Path(__file__).resolve().parents[1] / 'config'
                         / 'garic_biped.yaml').read_text(encoding='utf-8'))
#: These tests are of the paper's additive mode (its rule base is garic_biped.yaml).
ADDITIVE = comp.CompensatorParams(compensation='additive')


def inputs(joint_error=np.zeros(18), rate_error=np.zeros(18)):
    q = standing_pose()
    return comp.TrackingInputs(0.0, q - joint_error, -rate_error, q, np.zeros(18),
                               np.array([0.0, 0.0, 0.0, 1.0]), {'left': True, 'right': False},
                               np.zeros(18))


def test_delta_m_is_the_moment_of_the_reaction_about_the_nominal_zmp():
    error = np.array([0.03, -0.01])
    fz = 700.0
    # The ground reaction (0, 0, Fz) acts at the measured ZMP; its moment about the nominal ZMP.
    moment = np.cross(np.array([*error, 0.0]), np.array([0.0, 0.0, fz]))
    assert comp.delta_moment_nm(error, fz) == pytest.approx(moment[:2])


@pytest.mark.parametrize('stance', ['left', 'right'])
def test_distribution_is_uniform_and_moves_the_model_ground_moment_the_commanded_way(stance):
    rm = dyn.RobotModel()
    data = rm.new_data()
    q = dyn.configuration([0.0, 0.0, 0.9], [0.0, 0.0, 0.0, 1.0], standing_pose())
    v = np.zeros(rm.model.nv)
    h_s, _ = dyn.stance_mass_matrix(rm, data, q, v, stance)
    rest = dyn.stance_inverse_dynamics(rm, data, q, v, np.zeros(18), stance).torque_sole_nm
    for k, axis in enumerate('xy'):
        command = np.zeros(2)
        command[k] = 6.0
        tau = comp.distribute(command, stance)
        active = [n for n, t in tau.items() if t != 0.0]
        assert sorted(active) == sorted(COMPENSATION_JOINTS[stance][axis])
        assert all(abs(tau[n]) == pytest.approx(2.0) for n in active)
        vec = np.zeros(18)
        for n, t in tau.items():
            vec[JOINT_NAMES.index(n)] = t
        moved = dyn.stance_inverse_dynamics(rm, data, q, v, np.linalg.solve(h_s, vec),
                                            stance).torque_sole_nm - rest
        assert moved[k] > 0.0


def test_reinforcement_failure_and_continuous():
    c = comp.from_config(CONFIG, ADDITIVE)
    assert c.reinforcement(np.array([0.01, 0.0])) == (0.0, False)
    assert c.reinforcement(np.array([0.0, -0.06])) == (-1.0, True)
    cont = comp.from_config(CONFIG, replace(ADDITIVE, reinforcement='continuous'))
    r, failed = cont.reinforcement(np.array([0.025, 0.0]))
    assert r == pytest.approx(-0.25) and not failed
    with pytest.raises(ValueError, match='reinforcement'):
        comp.from_config(CONFIG, replace(ADDITIVE, reinforcement='dense'))


def step(c, error, stance='left'):
    return c.step(np.asarray(error), 700.0, stance, inputs())


def test_the_initial_rule_base_opposes_the_deviation():
    c = comp.from_config(CONFIG, ADDITIVE, learning=False)
    c.garic.rates = c.garic.rates.__class__(**{**CONFIG['rates'], 'sigma_scale': 1e-9})
    for _ in range(3):
        out = step(c, [0.02, -0.01])                  # dM = (-7, -14) N m, steady
    assert out.delta_m_nm == pytest.approx([-7.0, -14.0])
    assert out.moment_nm[0] > 0 and out.moment_nm[1] > 0
    assert set(out.tau_nm) == set(COMPENSATION_JOINTS['left']['x']
                                  + COMPENSATION_JOINTS['left']['y'])


def test_a_failure_ends_the_learners_trial():
    c = comp.from_config(CONFIG, ADDITIVE, learning=True)
    step(c, [0.0, 0.0])
    step(c, [0.01, 0.0])
    out = step(c, [0.08, 0.0])
    assert out.failure and out.reinforcement == -1.0
    assert out.internal_reinforcement == pytest.approx(-1.0 - 0.0)   # critic starts at 0
    assert np.all(np.isfinite(out.moment_nm))
    step(c, [0.0, 0.0])
    assert c.garic.r_hat == 0.0                    # the first step of the next trial


def test_moments_are_clipped():
    c = comp.from_config(CONFIG, replace(ADDITIVE, moment_limit_nm=1.0), learning=False)
    out = step(c, [0.04, 0.04])
    assert np.all(np.abs(out.moment_nm) <= 1.0)


def test_weights_round_trip(tmp_path):
    a = comp.from_config(CONFIG, ADDITIVE, seed=1)
    for e in ([0.0, 0.0], [0.01, 0.0], [0.07, 0.0], [0.0, 0.01], [0.0, 0.02]):
        step(a, e)
    a.garic.asns[1].out_labels[0, 0] += 0.5           # make the state distinctive
    path = tmp_path / 'w' / 'garic.npz'
    garic_weights.save(a.garic, path)
    assert [p.name for p in path.parent.iterdir()] == ['garic.npz']    # no temporary left
    b = comp.from_config(CONFIG, ADDITIVE, seed=2)
    garic_weights.load(b.garic, path)
    x = np.array([12.0, -40.0])
    assert b.garic.asns[1].forward(x) == a.garic.asns[1].forward(x)
    assert np.array_equal(b.garic.aen.a, a.garic.aen.a)
    assert b.garic.asns[0].in_labels[1] is not None
    assert np.array_equal(b.garic.asns[0].in_labels[1], a.garic.asns[0].in_labels[1])


def test_bad_weights_files_raise(tmp_path):
    agent = comp.from_config(CONFIG, ADDITIVE).garic
    with pytest.raises(garic_weights.WeightsError, match='no GARIC weights file'):
        garic_weights.load(agent, tmp_path / 'none.npz')
    (tmp_path / 'junk.npz').write_bytes(b'not a zip at all')
    with pytest.raises(garic_weights.WeightsError, match='corrupt'):
        garic_weights.load(agent, tmp_path / 'junk.npz')
    good = tmp_path / 'good.npz'
    garic_weights.save(agent, good)
    with np.load(good) as f:
        arrays = {k: f[k] for k in f.files}
    np.savez(tmp_path / 'shape.npz', **{**arrays, 'aen_c': np.zeros(7)})
    with pytest.raises(garic_weights.WeightsError, match='shape'):
        garic_weights.load(agent, tmp_path / 'shape.npz')
    np.savez(tmp_path / 'nan.npz', **{**arrays, 'aen_b': np.full_like(arrays['aen_b'], np.nan)})
    before = agent.aen.b.copy()
    with pytest.raises(garic_weights.WeightsError, match='non-finite'):
        garic_weights.load(agent, tmp_path / 'nan.npz')
    assert np.array_equal(agent.aen.b, before)     # a refused file changed nothing


@pytest.mark.parametrize('limit', [comp.CRITIC_INPUT_LIMIT, 1e9])
def test_a_falling_robots_errors_do_not_make_the_critic_diverge(limit, monkeypatch):
    # A fall: compensation-joint errors of tens of degrees, rates of tens of rad/s, for 0.4 s.
    monkeypatch.setattr(comp, 'CRITIC_INPUT_LIMIT', limit)
    c = comp.from_config(CONFIG, ADDITIVE, seed=0, learning=True)
    rng = np.random.default_rng(0)
    for _ in range(200):
        c.step(np.array([0.01, 0.01]), 700.0, 'left',
               inputs(rng.normal(0.0, 0.5, 18), rng.normal(0.0, 20.0, 18)))
    weights = np.abs(np.concatenate([c.garic.aen.b, c.garic.aen.c])).max()
    if limit == comp.CRITIC_INPUT_LIMIT:
        assert weights < 5.0
    else:                                       # what the saturation prevents
        assert not weights < 1e3


def test_crafted_weights_files_raise_a_clear_error_and_orphans_are_swept(tmp_path):
    agent = comp.from_config(CONFIG, ADDITIVE).garic
    good = tmp_path / 'good.npz'
    garic_weights.save(agent, good)
    with np.load(good) as f:
        arrays = {k: f[k] for k in f.files}
    np.savez(tmp_path / 'empty_format.npz', **{**arrays, 'format': np.array([])})
    np.savez(tmp_path / 'strings.npz', **{**arrays, 'aen_b': np.array(['a'] * 3)})
    (tmp_path / 'random.npz').write_bytes(np.random.default_rng(0).bytes(512))
    for name, match in (('empty_format', 'format'), ('strings', 'not numbers'),
                        ('random', 'not an .npz')):
        with pytest.raises(garic_weights.WeightsError, match=match):
            garic_weights.load(agent, tmp_path / f'{name}.npz')
    (tmp_path / 'good.npzabc.tmp').write_bytes(b'half')       # a killed writer's leftover
    garic_weights.save(agent, good)
    assert not list(tmp_path.glob('*.tmp'))


def test_weights_of_a_rule_base_with_its_labels_in_another_order_are_refused(tmp_path):
    posture = study_rules()
    trained = comp.from_config(posture)
    path = tmp_path / 'w.npz'
    garic_weights.save(trained.garic, path)
    # The same rule base, its labels listed by name: another order of the label arrays.
    relisted = copy.deepcopy(posture)
    for labels in [v['labels'] for v in relisted['inputs']] + [relisted['outputs']]:
        items = sorted(labels.items())
        labels.clear()
        labels.update(items)
    other = comp.from_config(relisted)
    before = other.garic.asns[0].labels.copy()
    with pytest.raises(garic_weights.WeightsError, match='rule table'):
        garic_weights.load(other.garic, path)
    assert np.array_equal(other.garic.asns[0].labels, before)
    garic_weights.load(comp.from_config(posture).garic, path)      # its own file loads
    # A format-1 file (no rule tables) still loads, unchecked.
    with np.load(path) as f:
        old = {k: f[k] for k in f.files if not k.endswith('_rules')}
    np.savez(tmp_path / 'v1.npz', **{**old, 'format': np.array([1])})
    garic_weights.load(comp.from_config(posture).garic, tmp_path / 'v1.npz')


def test_the_learners_failures_do_not_change_what_the_rule_base_commands():
    # A failure (|ZMP error| > the limit) restarts the learner's trial, not the controller:
    # with learning off, the commands are the same whatever the limit, the rate filter of
    # Delta M running through the failures.
    rising = [[0.01 * k, -0.004 * k] for k in range(12)]
    errors = rising + [[0.12 - 0.01 * k, 0.0] for k in range(12)]
    moments = []
    for limit in (0.05, 10.0):
        c = comp.from_config(CONFIG, replace(ADDITIVE, zmp_error_limit_m=limit),
                             learning=False)
        outs = [step(c, e) for e in errors]
        assert any(o.failure for o in outs) == (limit < 1.0)
        moments.append(np.array([o.moment_nm for o in outs]))
    assert np.array_equal(moments[0], moments[1])
