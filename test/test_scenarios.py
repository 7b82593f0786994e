"""Scenarios give every node the same nominal and the simulator a consistent start."""

from biped_control.gait import footsteps as fs
from biped_control.gait import scenarios
from biped_sim.physics.plant import BipedPhysics, InitialState
from biped_sim.physics.sim_config import SimConfig
import numpy as np
import pytest


def sim_at(sc, slope=(0.0, 0.0)):
    ic = sc.initial
    sim = BipedPhysics(SimConfig(slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1]))
    sim.reset(InitialState(q_rad=ic.q_rad, qd_rad_s=ic.qd_rad_s, anchor=ic.anchor,
                           anchor_xy_m=tuple(ic.anchor_xy_m),
                           base_twist_world=ic.base_twist_world))
    return sim


def test_walk_starts_at_rest_where_the_nominal_starts():
    sc = scenarios.build('walk', steps=10)
    assert sc.t_start_s == 0.0 and sc.window_s == (0.0, sc.gait.t[-1])
    sim = sim_at(sc)
    try:
        state = sim.state()
        # The simulator's base lands where the nominal puts it (up to the contact settling).
        assert np.linalg.norm(state.base_position_world_m - sc.gait.base_pose[0, :3]) < 1e-3
        assert np.allclose(state.q_rad, sc.gait.q[0], atol=1e-3)
    finally:
        sim.close()


def test_paper_half_step_perturbs_at_a_liftoff():
    sc = scenarios.build('paper_half_step', seed=1, deviation_max_deg=10.0)
    t0, t1 = sc.window_s
    assert t1 - t0 == pytest.approx(0.75) and sc.perturb_at_s == t0
    k = int(round(t0 / (sc.gait.t[1] - sc.gait.t[0])))
    assert sc.gait.stance[k] in (fs.LEFT, fs.RIGHT)
    assert sc.gait.stance[k - 1] == fs.DSP                   # single support just begins
    assert not np.any(sc.initial.qd_rad_s) and sc.t_start_s == 0.0   # the walk-in starts at rest
    assert np.abs(sc.deviation_rad).max() <= np.radians(10.0)
    sim = sim_at(sc, (3.0, 2.0))
    try:
        before = sim.state().q_rad
        sim.perturb_joints(sc.deviation_rad)
        assert np.allclose(sim.state().q_rad - before, sc.deviation_rad, atol=1e-9)
    finally:
        sim.close()


def test_initial_deviations_are_bounded_and_seeded():
    a = scenarios.initial_deviation_rad(10.0, seed=3)
    b = scenarios.initial_deviation_rad(10.0, seed=3)
    c = scenarios.initial_deviation_rad(10.0, seed=4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.abs(a).max() <= np.radians(10.0)
    sc = scenarios.build('paper_half_step', seed=3, deviation_max_deg=10.0)
    assert np.allclose(sc.deviation_rad, a)


def test_unknown_scenario_is_refused():
    with pytest.raises(ValueError, match='unknown scenario'):
        scenarios.build('run')
