"""Computed-torque tracking (P1 alone) against the PyBullet simulation, without ROS."""

import itertools

from biped_control.gait.scenarios import build
from biped_control.study.trials import run_trial
from biped_control.tracking.computed_torque import TrackingController
from biped_control.tracking.gains import TrackingGains
from biped_control.tracking.reference import reference_at
import numpy as np
import pytest


@pytest.mark.slow
def test_p1_alone_walks_ten_steps_on_flat_ground():
    sc = build('walk', steps=10)
    log = run_trial(sc)
    assert log.fell_at_s is None
    base_x = log.base_position_m[:, 0]
    assert base_x[-1] - base_x[0] >= 3.6
    # Forward speed in steady stepping: pelvis travel over steps 2 to 9 (8 x 0.75 s).
    k0, k1 = int(round(1.75 / 0.002)), int(round(7.75 / 0.002))
    speed = (base_x[k1] - base_x[k0]) / 6.0
    assert speed == pytest.approx(0.40 / 0.75, rel=0.10)
    rms = np.sqrt(np.nanmean(log.zmp_error_m**2, axis=0))
    assert np.all(rms < 0.03)
    assert log.feedback_scaled == 0        # the nominal walk never needs the ZMP-feasible scaling
    assert log.gyro_twists == 0            # nor the gyro's check of the base twist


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


def test_a_landing_sole_still_in_the_air_keeps_single_support():
    sc = build('walk', steps=2)
    g = sc.gait
    right = np.flatnonzero(g.stance == 2)
    k_mid, k_ds = int(right[len(right) // 2]), int(right[-1]) + 5   # swing top, next DS
    assert g.stance[k_ds] == 0
    upright = np.array([0.0, 0.0, 0.0, 1.0])
    loaded_right = {'left': False, 'right': True}
    for clearance, q_now, expected in ((0.01, g.q[k_mid], 'right'), (None, g.q[k_mid], 'double'),
                                       (0.01, g.q[k_ds], 'double')):
        ctl = TrackingController(sc.gait, landing_clearance_m=clearance)
        out = ctl.torque(g.t[k_ds], q_now, np.zeros(18), upright, loaded_right)
        assert out.support == expected, (clearance, expected)
    ctl = TrackingController(sc.gait)
    q, _ = ctl.base_state(g.q[k_mid], np.zeros(18), upright, 'right')
    assert ctl.sole_height_m(q, 'right') == pytest.approx(0.05, abs=0.005)  # the gait's lift


def test_distributed_a_sole_on_the_ground_may_lose_share_but_gains_none(monkeypatch):
    from biped_control.dynamics import double_support as ds
    from biped_control.dynamics import robot_model as dyn
    g = build('walk', steps=2).gait
    k = 10                                       # the standing start: both soles down
    assert g.stance[k] == 0
    alphas = []
    inverse_dynamics = ds.inverse_dynamics

    def spy(rm, data, q, v, qdd, share, base_from=None):
        soles = dyn.sole_placements(rm, rm.new_data(), q)
        left, right = soles['left'].translation, soles['right'].translation
        alphas.append(float((share - right) @ (left - right) / ((left - right) @ (left - right))))
        return inverse_dynamics(rm, data, q, v, qdd, share, base_from=base_from)

    monkeypatch.setattr(ds, 'inverse_dynamics', spy)
    upright = np.array([0.0, 0.0, 0.0, 1.0])
    nominal = reference_at(g, g.t[k]).left_share
    assert 0.0 < nominal < 1.0
    for share, wanted, unloaded, up_m in itertools.product(
            ('feasible', 'distributed'), (0.0, 1.0), (None, 'left', 'right'), (0.0, 0.005)):
        monkeypatch.setattr(ds, 'feasible_share', lambda *a, w=wanted, **kw: w)
        # The unloaded sole resting on the ground, or 5 mm up (within the landing clearance).
        monkeypatch.setattr(TrackingController, 'sole_height_m', lambda *a, h=up_m: h)
        contact = {'left': unloaded != 'left', 'right': unloaded != 'right'}
        alphas.clear()
        ctl = TrackingController(g, double_support_share=share)
        assert ctl.torque(g.t[k], g.q[k], np.zeros(18), upright, contact).support == 'double'
        if unloaded is not None and (share == 'feasible' or up_m > 0.002):
            expected = nominal                   # pressed down by the nominal share
        else:
            gains = (unloaded == 'left' and wanted > nominal
                     or unloaded == 'right' and wanted < nominal)
            expected = nominal if gains else wanted
        assert alphas[-1] == pytest.approx(expected, abs=1e-9), (share, wanted, unloaded, up_m)
        # With the share all on one foot, 'distributed' gives the other its least load (the
        # standing robot's ZMP is between the feet); the nominal share needs nothing moved.
        assert ctl.redistributed == int(share == 'distributed' and expected != nominal)


def test_distributed_the_share_does_not_switch_with_the_uphill_foots_load():
    # On 7 deg frontal ground the feasible share puts the load on the downhill foot. With
    # 'feasible' the unloaded uphill foot gets the nominal share back the next period, which
    # loads it again: the measured ZMP jumps 9 cm every period, between the downhill sole's
    # edge and the middle of the feet, and the posture mode falls at 1.4 s.
    jumps = {}
    for share in ('feasible', 'distributed'):
        log = run_trial(build('walk', steps=2), slope=(0.0, 7.0), duration_s=0.3,
                        double_support_share=share)
        zmp_y = log.zmp_error_m[:, 1]
        assert np.all(np.isfinite(zmp_y))
        jumps[share] = np.abs(np.diff(zmp_y)) > 0.01
    assert jumps['feasible'][50:].all()            # the default's switch, every period
    off = jumps['distributed']
    assert off.sum() <= 5 and not off[50:].any(), np.flatnonzero(off)


def test_projected_feedback_corrects_the_swing_knee_that_scaling_holds():
    # 2 deg on the slope: the ground-clearance lift bends the swing knee by ~17 deg. The scaled
    # feedback (every joint's share cut to keep the ZMP in the sole) leaves it there; the
    # projected one only gives up what the ZMP cannot take.
    sc = build('paper_half_step', seed=0, deviation_max_deg=2.0, slope_sagittal_deg=3.0,
               slope_frontal_deg=2.0)
    from biped_sim.model.description import JOINT_NAMES
    knee = JOINT_NAMES.index('l_knee')
    error_deg = {}
    for method in ('project', 'scale'):
        log = run_trial(sc, slope=(3.0, 2.0), zmp_feasible_method=method)
        assert log.fell_at_s is None and log.feedback_scaled > 100
        k0, k1 = (int(np.searchsorted(log.t_s, sc.perturb_at_s + dt)) for dt in (0.004, 0.3))
        error_deg[method] = np.degrees(np.abs(log.joint_error_rad[[k0, k1], knee]))
    assert np.all(error_deg['project'][0] > 15.0) and np.all(error_deg['scale'][0] > 15.0)
    assert error_deg['project'][1] < 1.0 < 15.0 < error_deg['scale'][1]
    with pytest.raises(ValueError, match='zmp_feasible_method'):
        TrackingController(sc.gait, zmp_feasible_method='clip')


def test_double_support_keeps_the_torques_the_soles_can_carry():
    # Seed 13 at 2 deg: the feedback held back in single support used to be released at the
    # planned touchdown; the double-support law then asked for 1e4-1e5 N m, the stance ankle
    # rolled over and both feet left the ground. Projected in double support too, it lands.
    sc = build('paper_half_step', seed=13, deviation_max_deg=2.0, slope_sagittal_deg=3.0,
               slope_frontal_deg=2.0)
    peak = {}
    for method in ('project', 'scale'):
        worst = []
        log = run_trial(sc, slope=(3.0, 2.0), zmp_feasible_method=method,
                        extra_torque=lambda t, s, out: worst.append(np.abs(out.tau_nm).max())
                        or 0.0)
        peak[method] = (max(worst), log)
    tau_max, log = peak['project']
    assert log.fell_at_s is None and np.degrees(np.abs(log.joint_error_rad[-1]).max()) < 10.0
    assert tau_max < 1000.0 < peak['scale'][0]


def _stance_knee_deviation(deg):
    sc = build('paper_half_step', slope_sagittal_deg=3.0, slope_frontal_deg=2.0)
    knee = f'{sc.stance_at_perturbation()[0]}_knee'
    from biped_sim.model.description import JOINT_NAMES
    sc.deviation_rad = np.zeros(len(JOINT_NAMES))
    sc.deviation_rad[JOINT_NAMES.index(knee)] = np.radians(deg)
    return sc


def test_zmp_feasible_feedback_survives_a_stance_knee_error_that_eq2_alone_does_not():
    sc = _stance_knee_deviation(0.25)
    plain = run_trial(sc, slope=(3.0, 2.0), zmp_margin_m=None)
    feasible = run_trial(sc, slope=(3.0, 2.0))
    assert plain.fell_at_s is not None          # eq. 2 as it is tips the stance foot
    assert feasible.fell_at_s is None


@pytest.mark.slow
def test_half_steps_with_two_degree_deviations_do_not_fall():
    for seed in range(3):
        sc = build('paper_half_step', seed=seed, deviation_max_deg=2.0, slope_sagittal_deg=3.0,
                   slope_frontal_deg=2.0)
        assert run_trial(sc, slope=(3.0, 2.0)).fell_at_s is None, seed


def test_double_support_gains_apply_only_with_both_soles_loaded():
    gains = TrackingGains(20.0, 1.0, double_support_natural_frequency_rad_s=10.0)
    assert gains.for_support('left') == (400.0, 40.0)
    assert gains.for_support('double') == (100.0, 20.0)
    assert TrackingGains().for_support('double') == (400.0, 40.0)    # None: the same gains


@pytest.mark.slow
def test_lower_double_support_gains_tolerate_commands_two_periods_late():
    # The walk with every torque applied two control periods (4 ms) late: with the
    # single-support gains in double support and the scaled feedback it falls at the first
    # double support after a step (bench/RESULTS.md), with wn = 10 rad/s there it walks on;
    # the projected feedback (in double support too, session 5) walks with either.
    def delayed(history):
        def delay_torque(t, state, out):
            history.insert(0, out.tau_nm.copy())
            del history[3:]
            return history[-1] - out.tau_nm
        return delay_torque

    # (With the double-support share moved to keep both CoPs on the soles, the default, the
    # stiff scaled case walks too; the comparison is of the nominal share.)
    sc = build('walk', steps=10)
    nominal = {'double_support_share': 'nominal'}
    stiff = run_trial(sc, duration_s=3.5, extra_torque=delayed([]), zmp_feasible_method='scale',
                      **nominal)
    soft = run_trial(sc, duration_s=3.5, extra_torque=delayed([]), zmp_feasible_method='scale',
                     gains=TrackingGains(double_support_natural_frequency_rad_s=10.0), **nominal)
    projected = run_trial(sc, duration_s=3.5, extra_torque=delayed([]), **nominal)
    default = run_trial(sc, duration_s=3.5, extra_torque=delayed([]))
    assert stiff.fell_at_s is not None
    for log in (soft, projected, default):
        assert log.fell_at_s is None and log.base_position_m[-1, 0] > 0.9


def test_single_support_torques_stay_within_the_effort_limits_the_sole_allows():
    # 10 deg on every joint in single support: eq. 2 asks more than the motors give; the
    # projection keeps the torques within the limits with the model CoP in the sole, where
    # clipping them afterwards (the mux) would move the real CoP.
    from biped_control.dynamics import robot_model as dyn
    from biped_control.dynamics.zmp_feasible import cop_inside
    from biped_sim.model.description import effort_limits_nm
    sc = build('walk', steps=2)
    g = sc.gait
    k = int(np.flatnonzero(g.stance == 2)[40])                     # right stance
    rng = np.random.default_rng(1)
    q = g.q[k] + np.radians(rng.uniform(-10.0, 10.0, size=18))
    qd = g.qd[k] + rng.normal(size=18)
    upright = np.array([0.0, 0.0, 0.0, 1.0])
    contact = {'left': False, 'right': True}
    limit = np.asarray(effort_limits_nm())
    free = TrackingController(sc.gait, zmp_margin_m=None).torque(g.t[k], q, qd, upright, contact)
    assert np.any(np.abs(free.tau_nm) > limit)                     # eq. 2 alone passes them
    ctl = TrackingController(sc.gait)
    tau = ctl.torque(g.t[k], q, qd, upright, contact).tau_nm
    assert np.all(np.abs(tau) <= limit + 1e-6) and ctl.torque_unlimited == 0
    qp, vp = ctl.base_state(q, qd, upright, 'right')
    h_s, nle_s, w_jac, w0 = dyn.stance_affine_dynamics(ctl.rm, ctl.data, qp, vp, 'right')
    wrench = w_jac @ np.linalg.solve(h_s, tau - nle_s) + w0       # the model's, for these torques
    length_half, width_half = ctl._sole_half_m
    assert wrench[2] > 0 and cop_inside(wrench, length_half + 1e-9, width_half + 1e-9)


def test_effort_limits_alone_start_the_projection_and_are_dropped_where_they_cannot_hold(
        monkeypatch):
    # A nominal single-support state: eq. 2's model ZMP is inside the sole. Limits below its
    # torques start the projection; where no motion within them keeps the sole (forced here),
    # eq. 2 goes out as it is and the mux clips it.
    from biped_control.tracking import feasible_feedback as ff
    sc = build('walk', steps=2)
    g = sc.gait
    k = int(np.flatnonzero(g.stance == 2)[40])
    upright = np.array([0.0, 0.0, 0.0, 1.0])
    contact = {'left': False, 'right': True}
    q = g.q[k] + np.radians(0.5)
    tau_free = TrackingController(sc.gait).torque(g.t[k], q, g.qd[k], upright, contact).tau_nm
    ctl = TrackingController(sc.gait)
    ctl._effort_nm = np.maximum(0.9 * np.abs(tau_free), 0.5 * np.max(np.abs(tau_free)))
    out = ctl.torque(g.t[k], q, g.qd[k], upright, contact)
    tau = out.tau_nm
    assert ctl.feedback_scaled == 1 and ctl.torque_unlimited == 0 and out.feedback_limited
    assert np.all(np.abs(tau) <= ctl._effort_nm + 1e-6) and not np.allclose(tau, tau_free)
    solve = ff.feasible_correction
    monkeypatch.setattr(ff, 'feasible_correction', lambda *a, **k: None if len(a) > 6 or 'torque'
                        in k else solve(*a, **k))
    tau = ctl.torque(g.t[k], q, g.qd[k], upright, contact).tau_nm
    assert ctl.torque_unlimited == 1 and np.array_equal(tau, tau_free)
