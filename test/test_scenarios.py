"""Scenarios give every node the same nominal and the simulator a consistent start."""

from biped_control import footsteps as fs
from biped_control import scenarios
from biped_sim.physics import BipedPhysics, InitialState, SimConfig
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
    assert sc.t_start_s == 0.0 and sc.start_index() == 0
    sim = sim_at(sc)
    try:
        state = sim.state()
        # The simulator's base lands where the nominal puts it (up to the contact settling).
        assert np.linalg.norm(state.base_position_world_m - sc.gait.base_pose[0, :3]) < 1e-3
        assert np.allclose(state.q_rad, sc.gait.q[0], atol=1e-3)
    finally:
        sim.close()


def test_paper_half_step_starts_at_a_liftoff_in_motion():
    sc = scenarios.build('paper_half_step')
    k = sc.start_index()
    assert sc.t_end_s - sc.t_start_s == pytest.approx(0.75)
    assert sc.gait.stance[k] in (fs.LEFT, fs.RIGHT)
    assert sc.gait.stance[k - 1] == fs.DSP                   # single support just begins
    assert sc.initial.anchor == {fs.LEFT: 'left', fs.RIGHT: 'right'}[int(sc.gait.stance[k])]
    assert np.linalg.norm(sc.initial.base_twist_world[:3]) > 0.3   # walking speed
    sim = sim_at(sc, (3.0, 2.0))
    try:
        w = sim.state().sole_wrenches[sc.initial.anchor]
        normal = sim.ground_rotation[:, 2]
        assert w.sole_position_world_m @ normal == pytest.approx(0.0, abs=1e-6)
        assert np.allclose(sim.state().qd_rad_s, sc.initial.qd_rad_s, atol=1e-6)
    finally:
        sim.close()


def test_initial_deviations_are_bounded_and_seeded():
    a = scenarios.initial_deviation_rad(10.0, seed=3)
    b = scenarios.initial_deviation_rad(10.0, seed=3)
    c = scenarios.initial_deviation_rad(10.0, seed=4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.abs(a).max() <= np.radians(10.0)
    sc = scenarios.build('paper_half_step', seed=3, deviation_max_deg=10.0)
    k = sc.start_index()
    assert np.allclose(sc.initial.q_rad - sc.gait.q[k], a)


def test_unknown_scenario_is_refused():
    with pytest.raises(ValueError, match='unknown scenario'):
        scenarios.build('run')
