"""Computed-torque tracking (P1 alone) against the PyBullet simulation, without ROS."""

from biped_control.scenarios import build
from biped_control.tracking import reference_at, TrackingController, TrackingGains
from biped_sim.physics import BipedPhysics, InitialState, SimConfig
from biped_sim.sole_wrench import measured_zmp_world_m
import numpy as np
import pytest


def run(scenario, duration_s, slope=(0.0, 0.0), gains=TrackingGains()):
    """Close the loop in-process; return (sim, fell, ZMP errors, joint errors, pelvis x)."""
    ctl = TrackingController(scenario.gait, gains)
    ic = scenario.initial
    sim = BipedPhysics(SimConfig(slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1]))
    sim.reset(InitialState(q_rad=ic.q_rad, qd_rad_s=ic.qd_rad_s, anchor=ic.anchor,
                           anchor_xy_m=tuple(ic.anchor_xy_m),
                           base_twist_world=ic.base_twist_world), t_s=0.0)
    zmp_err, q_err, base_x = [], [], []
    for _ in range(int(round(duration_s / sim.config.control_period_s))):
        s = sim.state()
        contact = {side: w.force_n[2] > 30.0 for side, w in s.sole_wrenches.items()}
        out = ctl.torque(scenario.t_start_s + s.t_s, s.q_rad, s.qd_rad_s,
                         s.trunk_quat_world_xyzw, contact)
        q_err.append(np.abs(out.reference.q - s.q_rad).max())
        sim.step(np.clip(out.tau_nm, -sim.effort_limit_nm, sim.effort_limit_nm))
        s = sim.state()
        ref = reference_at(scenario.gait, scenario.t_start_s + s.t_s)
        zmp_err.append(measured_zmp_world_m(s) - ref.zmp_nominal_m)
        base_x.append(s.base_position_world_m[0])
        if s.fallen:
            break
    return sim, sim.state().fallen, np.array(zmp_err), np.array(q_err), np.array(base_x)


def test_p1_alone_walks_ten_steps_on_flat_ground():
    sc = build('walk', steps=10)
    sim, fell, zmp_err, _, base_x = run(sc, sc.gait.t[-1])
    try:
        assert not fell
        assert base_x[-1] - base_x[0] >= 3.6
        # Forward speed in steady stepping: pelvis travel over steps 2 to 9 (8 x 0.75 s).
        k0, k1 = int(round(1.75 / 0.002)), int(round(7.75 / 0.002))
        speed = (base_x[k1] - base_x[k0]) / 6.0
        assert speed == pytest.approx(0.40 / 0.75, rel=0.10)
        rms = np.sqrt(np.nanmean(zmp_err**2, axis=0))
        assert np.all(rms < 0.03)
    finally:
        sim.close()


def test_reference_is_held_after_the_end():
    sc = build('walk', steps=1)
    ref = reference_at(sc.gait, sc.gait.t[-1] + 5.0)
    assert ref.index == sc.gait.t.size - 1
    assert not np.any(ref.qd) and not np.any(ref.qdd)


def test_support_follows_the_schedule_and_the_contacts():
    sc = build('walk', steps=2)
    ctl = TrackingController(sc.gait)
    k_ssp = int(np.flatnonzero(sc.gait.stance == 2)[10])     # right stance
    ref = reference_at(sc.gait, sc.gait.t[k_ssp])
    assert ctl._support(ref, None) == ('right', 'right')
    # The planned stance foot carries nothing, the other does: hand over.
    assert ctl._support(ref, {'left': True, 'right': False}) == ('left', 'left')
    ref0 = reference_at(sc.gait, 0.0)
    # Late touchdown in double support: stay shared, model on the loaded foot.
    assert ctl._support(ref0, {'left': False, 'right': True}) == ('double', 'right')
