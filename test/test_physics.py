"""The simulation core without ROS: standing, collapse, slope placement, determinism, fallbacks."""

from biped_sim.model import description as desc
from biped_sim.model.transforms import rotation_from_quat
from biped_sim.physics.pd_hold import pd_hold_torque
from biped_sim.physics.plant import (BipedPhysics, GRAVITY_M_S2, InitialState,
                                     standing_initial_state)
from biped_sim.physics.sim_config import SimConfig
from biped_sim.physics.sole_wrench import measured_zmp_world_m
import numpy as np
import pytest


def pd(sim, q_ref):
    s = sim.state()
    return np.clip(pd_hold_torque(q_ref, s.q_rad, s.qd_rad_s), -sim.effort_limit_nm,
                   sim.effort_limit_nm)


@pytest.mark.parametrize('slope', [(0.0, 0.0), (3.0, 2.0)])
def test_initial_state_puts_both_soles_flat_on_the_slope(slope):
    sim = BipedPhysics(SimConfig(slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1]))
    try:
        state = sim.state()
        for w in state.sole_wrenches.values():
            rot = rotation_from_quat(w.sole_quat_world_xyzw)
            assert rot[:, 2] @ sim.ground_rotation[:, 2] == pytest.approx(1.0, abs=1e-6)
            # On the plane (the start settles the soles into contact by a few hundredths of a mm).
            assert w.sole_position_world_m @ sim.ground_rotation[:, 2] == pytest.approx(
                0.0, abs=1e-4)
    finally:
        sim.close()


def test_anchor_left_places_the_left_sole_at_the_given_point():
    sim = BipedPhysics(SimConfig(slope_sagittal_deg=3.0))
    try:
        sim.reset(InitialState(anchor='left', anchor_xy_m=(0.4, 0.1)))
        pos = sim.state().sole_wrenches['left'].sole_position_world_m
        assert pos == pytest.approx(sim.ground_rotation @ [0.4, 0.1, 0.0], abs=1e-4)
    finally:
        sim.close()


def test_quiet_standing_carries_the_weight_with_the_cop_under_the_com():
    sim = BipedPhysics(SimConfig())
    try:
        q_ref = standing_initial_state(sim.config.slope_sagittal_deg).q_rad
        fz, zmp, com = [], [], []
        for k in range(2500):          # 5 s at 2 ms
            sim.step(pd(sim, q_ref))
            if k >= 2000:              # the last second
                s = sim.state()
                fz.append(sum(w.force_n[2] for w in s.sole_wrenches.values()))
                zmp.append(measured_zmp_world_m(s, min_normal_force_n=5.0))
                com.append(sim.com_world_m())
        assert not sim.state().fallen
        assert np.mean(fz) == pytest.approx(70.0 * GRAVITY_M_S2, rel=0.01)
        offset = np.mean(zmp, axis=0)[:2] - np.mean(com, axis=0)[:2]
        assert np.linalg.norm(offset) < 0.005
    finally:
        sim.close()


def test_a_static_start_carries_the_weight_from_the_first_step():
    sim = BipedPhysics(SimConfig())
    try:
        sim.step(pd(sim, sim.state().q_rad))
        fz = sum(w.force_n[2] for w in sim.state().sole_wrenches.values())
        # Without the settling the first period reads a few newtons; Bullet then needs some
        # 15 ms more to bring the reaction up to the full weight.
        assert fz > 0.5 * 70.0 * GRAVITY_M_S2
        assert sim.t_s == pytest.approx(0.002)
    finally:
        sim.close()


def test_zero_torque_collapses_and_the_fall_is_detected():
    sim = BipedPhysics(SimConfig())
    try:
        for _ in range(1000):
            sim.step(np.zeros(desc.NUM_JOINTS))
        assert sim.state().fallen
        assert sim.state().base_position_world_m[2] < 0.55
    finally:
        sim.close()


def test_stepping_is_deterministic():
    rng = np.random.default_rng(7)
    taus = rng.uniform(-20, 20, size=(200, desc.NUM_JOINTS))
    runs = []
    for _ in range(2):
        sim = BipedPhysics(SimConfig(slope_sagittal_deg=3.0, slope_frontal_deg=2.0))
        for tau in taus:
            sim.step(tau)
        s = sim.state()
        runs.append(np.concatenate([s.q_rad, s.qd_rad_s, s.base_position_world_m]))
        sim.close()
    assert np.array_equal(runs[0], runs[1])


def test_brake_slows_the_joints_within_its_torque_bound():
    sim = BipedPhysics(SimConfig())
    try:
        for _ in range(50):
            sim.step(np.zeros(desc.NUM_JOINTS))
        speed_before = np.abs(sim.state().qd_rad_s).max()
        bound = 0.3 * sim.effort_limit_nm
        for _ in range(50):
            sim.brake(bound)
            assert np.all(np.abs(sim.state().tau_applied_nm) <= bound + 1e-6)
        assert np.abs(sim.state().qd_rad_s).max() < 0.5 * speed_before
    finally:
        sim.close()


@pytest.mark.parametrize('slope', [(0.0, 0.0), (0.0, 5.0)])
def test_the_hold_fallback_keeps_a_standing_robot_up_where_the_damper_does_not(slope):
    # The robot stands on its own pose with no controller for 5 s: held, it barely moves; a
    # damper lets it sink until it falls.
    outcome = {}
    for mode in ('hold', 'damp'):
        sim = BipedPhysics(SimConfig(slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1]))
        try:
            sim.reset(standing_initial_state(slope[0]))
            q0 = sim.state().q_rad
            bound = 0.3 * sim.effort_limit_nm
            for _ in range(2500):
                sim.hold(q0, bound) if mode == 'hold' else sim.brake(bound)
                assert np.all(np.abs(sim.state().tau_applied_nm) <= bound + 1e-6)
                if sim.fallen:
                    break
            outcome[mode] = (sim.fallen, np.degrees(np.abs(sim.state().q_rad - q0)).max())
        finally:
            sim.close()
    assert not outcome['hold'][0] and outcome['hold'][1] < 0.5
    assert outcome['damp'][0]


def test_step_refuses_non_finite_torques():
    sim = BipedPhysics(SimConfig())
    try:
        tau = np.zeros(desc.NUM_JOINTS)
        tau[3] = np.nan
        with pytest.raises(ValueError):
            sim.step(tau)
        assert sim.t_s == 0.0
    finally:
        sim.close()


def test_imu_reads_gravity_when_standing_still():
    sim = BipedPhysics(SimConfig())
    try:
        q_ref = standing_initial_state(sim.config.slope_sagittal_deg).q_rad
        for _ in range(500):
            sim.step(pd(sim, q_ref))
        s = sim.state()
        assert np.linalg.norm(s.trunk_specific_force_trunk_m_s2) == pytest.approx(
            GRAVITY_M_S2, rel=0.05)
        assert np.linalg.norm(s.trunk_angular_velocity_trunk_rad_s) < 0.05
    finally:
        sim.close()


def test_a_deviation_never_starts_the_other_leg_inside_the_ground():
    from biped_sim.physics.ground_clearance import penetration_m
    sim = BipedPhysics(SimConfig())
    try:
        start = standing_initial_state(0.0)
        sim.reset(start, t_s=0.0)
        q0 = sim.state().q_rad
        dq = np.zeros(desc.NUM_JOINTS)
        dq[desc.JOINT_NAMES.index('r_knee')] = np.radians(6.0)   # lowers the pelvis and left foot
        dq[desc.JOINT_NAMES.index('waist_pitch')] = np.radians(3.0)
        c, r = sim.client, sim.robot_id
        sole_before = c.getLinkState(r, sim.sole_links['right'], computeForwardKinematics=1)[4]
        applied = sim.perturb_joints(dq, keep_sole='right')
        left = [k for k, n in enumerate(desc.JOINT_NAMES) if n.startswith('l_')
                and n[2:] in desc.LEG_JOINTS]
        others = [k for k in range(desc.NUM_JOINTS) if k not in left]
        assert np.allclose(applied[others], dq[others])
        assert np.abs(applied[left]).max() > np.radians(1.0)     # the left leg was lifted
        leg_links = [sim.joint_ids[k] for k in left]
        assert penetration_m(c, r, sim.ground_id, leg_links) >= 0.004
        sole_after = c.getLinkState(r, sim.sole_links['right'], computeForwardKinematics=1)[4]
        assert np.allclose(sole_before, sole_after, atol=1e-9)
        assert np.allclose(sim.state().q_rad - q0, applied, atol=1e-9)
    finally:
        sim.close()


def test_a_compliant_sole_sinks_by_its_load_over_its_stiffness():
    # Four contact points per sole, each a spring of k [N/m]: standing on both soles, each point
    # carries about m g / 8 and sinks by that over k (rigid contact: a few micrometres). The
    # deepest point is measured, and the corners do not share the load exactly: 30 %.
    from biped_sim.physics.ground_clearance import penetration_m
    depth = {}
    for k in (0.0, 1e5):
        sim = BipedPhysics(SimConfig(sole_stiffness_n_m=k, sole_damping_n_s_m=1e4))
        try:
            q_ref = standing_initial_state(0.0).q_rad
            for _ in range(1000):          # 2 s at 2 ms
                sim.step(pd(sim, q_ref))
            assert not sim.state().fallen
            depth[k] = -penetration_m(sim.client, sim.robot_id, sim.ground_id,
                                      list(sim.foot_links.values()))
        finally:
            sim.close()
    assert depth[0.0] < 1e-4
    assert depth[1e5] == pytest.approx(70.0 * GRAVITY_M_S2 / 8 / 1e5, rel=0.3)
