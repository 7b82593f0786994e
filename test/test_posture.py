"""The posture compensation: the damping law, its limits, the offsets' kinematics, the hold."""

from biped_control.dynamics import base_velocity
from biped_control.dynamics import robot_model as dyn
from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.garic import posture
from biped_control.study.garic_trials import CompensatorHook
from biped_control.study.trials import run_trial
from biped_control.tracking.computed_torque import TrackingController
from biped_sim.model import description as desc
import numpy as np
import pinocchio as pin
import pytest
import yaml

DT = 0.002


def settle(law, moment, q0, seconds):
    out = None
    for _ in range(int(round(seconds / DT))):
        out = law.step(moment, q0)
    return out


def test_a_constant_command_settles_at_t_m_over_d():
    p = posture.PostureParams(damping_n_s=200.0, time_constant_s=0.5, command_filter_s=0.05,
                              damping_knee_nm=1e12)
    law = posture.PostureCompensation(p, DT)
    moment = np.array([4.0, -6.0])
    out = settle(law, moment, desc.standing_pose(), 8.0)
    expected = posture.steady_shift_m(moment, p)
    assert expected == pytest.approx([0.5 * 6.0 / 200.0, 0.5 * 4.0 / 200.0])
    assert out.shift_m == pytest.approx(expected, rel=1e-6)
    assert np.abs(out.dqd_rad_s).max() < 1e-6 and not out.limited


def test_the_damping_falls_as_the_command_grows():
    # Small commands (what tracking leaves on flat ground) meet D; at |M| = M_k the damping
    # has halved, so a large error moves the pelvis three times as fast per N m at 2 M_k.
    p = posture.PostureParams(damping_n_s=1000.0, damping_knee_nm=3.0, time_constant_s=0.5,
                              command_filter_s=0.05)
    for m, factor in ((1e-6, 1.0), (3.0, 2.0), (6.0, 3.0), (-6.0, 3.0)):
        expected = 0.5 * m * factor / 1000.0
        assert posture.steady_shift_m(np.array([m, 0.0]), p)[1] == pytest.approx(expected)
        assert posture.steady_shift_m(np.array([0.0, m]), p)[0] == pytest.approx(-expected)
    law = posture.PostureCompensation(p, DT)
    out = settle(law, np.array([6.0, -3.0]), desc.standing_pose(), 8.0)
    assert out.shift_m == pytest.approx([0.5 * 3.0 * 2.0 / 1000.0, 0.5 * 6.0 * 3.0 / 1000.0],
                                        rel=1e-6)
    # The offsets' acceleration is the derivative of the rate through the same slope.
    law.reset()
    outs = [law.step(np.array([6.0, 0.0]), desc.standing_pose()) for _ in range(400)]
    fd = np.diff([o.shift_m[1] for o in outs], 2) / DT**2
    column = law.shift_map(desc.standing_pose())[:, 1]
    predicted = np.array([column @ o.dqdd_rad_s2 / (column @ column) for o in outs])
    # (Past the filter's first periods, where the backward-differenced rate lags the analytic.)
    assert predicted[100:398] == pytest.approx(fd[99:397], rel=0.02)


def test_the_leak_returns_to_the_nominal_posture():
    p = posture.PostureParams(time_constant_s=0.5, command_filter_s=0.05)
    law = posture.PostureCompensation(p, DT)
    q0 = desc.standing_pose()
    start = settle(law, np.array([10.0, 10.0]), q0, 3.0).shift_m
    after = settle(law, np.zeros(2), q0, 0.5).shift_m      # one time constant, and the filter
    assert np.all(np.abs(after) < 0.45 * np.abs(start))
    assert np.abs(settle(law, np.zeros(2), q0, 6.0).dq_rad).max() < 1e-4


def test_while_tracking_cannot_follow_the_command_is_held_out_and_the_leak_goes_on():
    p = posture.PostureParams(time_constant_s=0.5, command_filter_s=0.05)
    q0, moment = desc.standing_pose(), np.array([10.0, -10.0])
    held, free = (posture.PostureCompensation(params, DT)
                  for params in (p, posture.PostureParams(time_constant_s=0.5,
                                                          command_filter_s=0.05,
                                                          anti_windup=False)))
    for law in (held, free):
        settle(law, moment, q0, 0.2)
    start = np.abs(held.shift_m)
    assert np.all(start > 1e-3) and np.array_equal(held.shift_m, free.shift_m)
    for _ in range(int(round(1.0 / DT))):
        out_held = held.step(moment, q0, tracking_saturated=True)
        out_free = free.step(moment, q0, tracking_saturated=True)
    assert out_held.held and not out_free.held
    # Held: the filter's last command fades and the leak brings the pelvis back; without
    # the hold the same command goes on moving it.
    assert np.all(np.abs(out_held.shift_m) < 0.5 * start)
    assert np.all(np.abs(out_free.shift_m) > 2.0 * start)
    # The hold ends with the saturation: the command integrates again.
    out = settle(held, moment, q0, 0.5)
    assert not out.held and np.all(np.abs(out.shift_m) > start)


def test_the_hold_is_saturated_only_where_single_support_limits_the_feedback():
    sc = scenarios.build('walk', steps=2)
    g = sc.gait
    ctl = TrackingController(g)
    law = posture.PostureCompensation(posture.PostureParams(command_filter_s=0.05), DT)
    quat = np.array([0.0, 0.0, 0.0, 1.0])
    off = law.step(np.zeros(2), g.q[0])
    rng = np.random.default_rng(3)
    deviation = np.radians(rng.uniform(-10.0, 10.0, 18))
    for code, contact in ((2, {'left': False, 'right': True}),
                          (0, {'left': True, 'right': True})):
        k = int(np.flatnonzero(g.stance == code)[20])
        for dq, limited in ((np.zeros(18), False), (deviation, True)):
            q = g.q[k] + dq
            p1 = ctl.torque(g.t[k], q, g.qd[k], quat, contact)
            assert p1.support == {2: 'right', 0: 'double'}[code]
            assert p1.feedback_limited == limited, (code, limited)
            _, saturated = posture.hold_torque_nm(ctl, off, g.t[k], q, g.qd[k], quat, contact,
                                                  p1.tau_nm)
            assert saturated == (limited and p1.support in ('left', 'right'))


def test_the_compensator_holds_the_period_after_a_saturated_one_and_forgets_it(monkeypatch):
    sc = scenarios.build('walk', steps=2)
    g = sc.gait
    rules = yaml.safe_load(desc.config_path(comp.RULES_FILES['posture']).read_text())
    c = comp.from_config(rules, learning=False, controller=TrackingController(g))
    saturated = iter([True, False, True])
    real = posture.hold_torque_nm
    monkeypatch.setattr(comp, 'hold_torque_nm', lambda *a: posture.PostureHold(
        real(*a).tau_nm, next(saturated)))
    k = int(np.flatnonzero(g.stance == 2)[20])
    forces = {'left': 0.0, 'right': 700.0}
    quat = np.array([0.0, 0.0, 0.0, 1.0])

    def held():
        out = c.step_state(np.array([0.02, 0.01]), forces, g.t[k], g.q[k], g.qd[k], g.q[k],
                           g.qd[k], quat, np.zeros(18))
        return out.offset.held

    assert [held(), held()] == [False, True]     # the second follows the saturated first
    assert held() is False                       # the first's was not
    c.start_trial()                              # the third's saturation is forgotten
    monkeypatch.setattr(comp, 'hold_torque_nm', lambda *a: posture.PostureHold(
        real(*a).tau_nm, False))
    assert held() is False


def test_the_offsets_move_the_pelvis_and_keep_both_soles():
    law = posture.PostureCompensation(posture.PostureParams(), DT)
    rm, data = dyn.RobotModel(), dyn.RobotModel().new_data()
    q0 = desc.standing_pose()
    shift = np.array([0.02, -0.015])
    dq = law.shift_map(q0) @ shift
    base = dyn.configuration([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], q0)
    moved = dyn.configuration([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], q0 + dq)
    before = dyn.sole_placements(rm, data, base)
    after = dyn.sole_placements(rm, data, moved)
    for side in ('left', 'right'):
        # The soles, seen from the pelvis, move by -shift (first order), and do not turn.
        step = after[side].translation - before[side].translation
        assert step[:2] == pytest.approx(-shift, abs=2e-4)
        assert abs(step[2]) < 1e-3                 # second order in the shift
        turn = pin.log3(before[side].rotation.T @ after[side].rotation)
        assert np.abs(turn).max() < 1e-3
    assert np.all(dq[12:] == 0.0)          # waist and arms keep their nominal


def test_limits_hold_for_absurd_commands_and_nothing_is_non_finite():
    p = posture.PostureParams(shift_limit_m=0.05, joint_offset_limit_deg=3.0)
    law = posture.PostureCompensation(p, DT)
    q0 = desc.standing_pose()
    for moment in ([1e9, -1e9], [np.nan, 5.0], [np.inf, -np.inf], [-1e6, 1e6]):
        for _ in range(200):
            out = law.step(np.array(moment), q0)
        for arr in (out.shift_m, out.dq_rad, out.dqd_rad_s, out.dqdd_rad_s2):
            assert np.all(np.isfinite(arr))
        assert np.all(np.abs(out.shift_m) <= 0.05 + 1e-12)
        assert np.degrees(np.abs(out.dq_rad).max()) <= 3.0 + 1e-9
    # Straight knees make the legs' Jacobians singular: the offsets stay finite and bounded.
    law = posture.PostureCompensation(p, DT)
    for _ in range(200):
        out = law.step(np.array([20.0, -20.0]), np.zeros(18))
    assert np.all(np.isfinite(out.dq_rad)) and np.degrees(np.abs(out.dq_rad).max()) <= 3.0 + 1e-9
    # Close to a joint limit, the offsets stop short of it (margin included).
    lo, up = desc.position_limits_rad()
    q_edge = q0.copy()
    knee = desc.JOINT_NAMES.index('l_knee')
    q_edge[knee] = lo[knee] + np.radians(2.5)
    law = posture.PostureCompensation(posture.PostureParams(), DT)
    for _ in range(2000):
        out = law.step(np.array([0.0, 40.0]), q_edge)          # pelvis back: knees unbend
    q = q_edge + out.dq_rad
    assert np.all(q >= np.array(lo) + np.radians(2.0) - 1e-9)
    assert np.all(q <= np.array(up) - np.radians(2.0) + 1e-9)


def test_the_hold_is_h_s_times_the_offset_acceleration_in_single_support():
    sc = scenarios.build('walk', steps=2)
    ctl = TrackingController(sc.gait, zmp_margin_m=None)
    law = posture.PostureCompensation(posture.PostureParams(command_filter_s=0.05), DT)
    t = 1.3                                        # single support on the right foot
    q0 = ctl.gait.q[int(round(t / (ctl.gait.t[1] - ctl.gait.t[0])))]
    for _ in range(100):
        off = law.step(np.array([2.0, -1.5]), q0)
    rng = np.random.default_rng(0)
    q = q0 + rng.normal(0.0, 0.01, 18)
    qd = rng.normal(0.0, 0.1, 18)
    contact = {'left': False, 'right': True}
    quat = np.array([0.0, 0.0, 0.0, 1.0])
    p1 = ctl.torque(t, q, qd, quat, contact)
    assert p1.support == 'right'
    p2, saturated = posture.hold_torque_nm(ctl, off, t, q, qd, quat, contact, p1.tau_nm)
    assert not saturated               # eq. 2 as it is: the tracking law follows the offsets
    gains = ctl.gains
    model = law.model_hold_torque_nm(off, q, 'right', gains.kp, gains.kv)
    assert np.abs(p2).max() > 1.0
    assert p2 == pytest.approx(model, abs=1e-6 * np.abs(model).max())


def closed_loop(compensation, slope, steps=4, share='feasible', min_load_n=80.0):
    sc = scenarios.build('walk', steps=steps, slope_sagittal_deg=slope[0],
                         slope_frontal_deg=slope[1])
    hook = None
    if compensation is not None:
        rules = yaml.safe_load(desc.config_path(comp.RULES_FILES[compensation]).read_text())
        c = comp.from_config(rules, comp.CompensatorParams(compensation=compensation),
                             learning=False)
        c.garic.explore = False
        hook = CompensatorHook.for_trial(c, sc.gait)
        if c.controller is not None:         # the holding torque's copy of the law
            c.controller.double_support_share = share
            c.controller.double_support_min_load_n = min_load_n
    return run_trial(sc, slope=slope, compensator=hook, double_support_share=share,
                     double_support_min_load_n=min_load_n)


def closed_loop_rms(compensation, slope=(4.0, 3.0), steps=4):
    log = closed_loop(compensation, slope, steps)
    assert log.fell_at_s is None
    err = log.zmp_error_m[np.all(np.isfinite(log.zmp_error_m), axis=1)]
    return np.sqrt(np.mean(err ** 2, axis=0))


@pytest.mark.slow
def test_on_a_slope_the_experiment_does_not_use_posture_halves_the_zmp_error_additive_not():
    tracking = closed_loop_rms(None)
    post = closed_loop_rms('posture')
    additive = closed_loop_rms('additive')
    assert np.all(post <= 0.5 * tracking), (post, tracking)
    assert not np.all(additive <= 0.5 * tracking), (additive, tracking)


@pytest.mark.slow
def test_on_5_deg_frontal_ground_posture_with_the_feasible_share_walks_where_others_fall():
    slope = (0.0, 5.0)
    assert closed_loop('posture', slope).fell_at_s is None
    # Tracking alone falls; so does posture when double support shares by the nominal ZMP
    # (both feet's CoPs are then asked to sit 7.7 cm downhill, beyond the soles).
    assert closed_loop(None, slope).fell_at_s is not None
    assert closed_loop('posture', slope, share='nominal').fell_at_s is not None


@pytest.mark.slow
def test_the_distributed_share_walks_steep_frontal_ground_and_the_steep_uphill_stop(monkeypatch):
    # 7 deg frontal: the feasible share loads the downhill foot alone; with 'feasible' the
    # unloaded uphill foot gets the nominal share back, the share switches every period and the
    # robot falls. 'distributed' keeps the share off a sole resting unloaded on the ground.
    assert closed_loop('posture', (0.0, 7.0)).fell_at_s is not None
    assert closed_loop('posture', (0.0, 7.0), share='distributed').fell_at_s is None
    # The stop of the 10-step walk 6 deg uphill: without the least load the landed foot's load
    # switches every period and the torques grow to 1e6 N m; with it the foot keeps 80 N. The
    # gyro's check of the base twist (`base_velocity.py`) now catches that growth too, so the
    # floor is shown with the sole's kinematics alone. (The first line is a contrast: a law
    # that stands there without the floor may drop it.)
    uphill = (6.0, 0.0)
    assert closed_loop('posture', uphill, 10, 'distributed', min_load_n=0.0).fell_at_s is None
    monkeypatch.setattr(base_velocity, 'RATE_TOLERANCE_RAD_S', np.inf)
    assert closed_loop('posture', uphill, 10, 'distributed', min_load_n=0.0).fell_at_s
    assert closed_loop('posture', uphill, 10, 'distributed').fell_at_s is None


@pytest.mark.slow
def test_a_held_out_half_step_walked_on_stands_with_the_anti_windup_and_falls_without():
    # Seed 4 of the held-out set at 5 deg on the 3/2 deg slope, walked to the end of its walk:
    # in the half-step the stance sole's CoP sits at its edge; a shift that goes on
    # integrating that ZMP error overloads the limited feedback and the robot falls 0.1 s
    # after the window (bench/heldout_full_walk.py counts the whole set).
    slope = (3.0, 2.0)
    sc = scenarios.build('paper_half_step', seed=4, deviation_max_deg=5.0,
                         slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1])
    rules = yaml.safe_load(desc.config_path(comp.RULES_FILES['posture']).read_text())
    fell = {}
    for anti_windup in (True, False):
        params = comp.CompensatorParams(posture=posture.PostureParams(anti_windup=anti_windup))
        c = comp.from_config(rules, params, learning=False)
        c.garic.explore = False
        hook = CompensatorHook.for_trial(c, sc.gait)
        fell[anti_windup] = run_trial(sc, slope=slope, compensator=hook,
                                      duration_s=float(sc.gait.t[-1]) + 1.0).fell_at_s
    assert fell[True] is None and fell[False] is not None, fell
