"""A touchdown brought forward (`gait.plan_clock`, `adapt_timing` of `gait.step_recovery`)."""

from pathlib import Path
import sys

from biped_control.gait import footsteps as fs
from biped_control.gait import scenarios
from biped_control.gait.plan_clock import (gentlest_warp, PlanClock, trial_derivatives, Warp,
                                           warp_com_deviation)
from biped_control.gait.preview_control import preview_gains
from biped_control.gait.shifted_plan import ShiftedPlan
from biped_control.gait.step_recovery import RecoveryParams, StepRecovery
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'bench'))
from step_recovery_cost import nominal_state  # noqa: E402, I100


@pytest.fixture(scope='module')
def gait():
    return scenarios.build('walk', steps=5).gait


def test_a_warp_brings_the_touchdown_forward_by_its_lead_within_its_limits():
    warp = gentlest_warp(1.0, 0.55, 0.45, max_rate=1.5, max_rate_dot=4.0)
    assert warp is not None and warp.end_s == pytest.approx(1.45)
    assert warp.lead_s == pytest.approx(0.10)
    clock = PlanClock()
    clock.add(warp)
    assert clock.nominal_time(0.5) == 0.5 and clock.nominal_time(1.0) == 1.0
    # The nominal's touchdown (1.55 s) comes at the warp's end, and everything after it early.
    assert clock.nominal_time(1.45) == pytest.approx(1.55, abs=1e-12)
    assert clock.nominal_time(2.0) == pytest.approx(2.10, abs=1e-12)
    t = np.arange(0.9, 1.6, 1e-4)
    t_n, rate, rate_dot = np.array([clock.rates(x) for x in t]).T
    assert np.all(np.diff(t_n) > 0.0)
    assert rate.max() <= 1.5 + 1e-9 and np.abs(rate_dot).max() <= 4.0 + 1e-9
    # The rates are those of t_n (continuous: no step in the reference's velocity).
    assert np.allclose(np.gradient(t_n, t), rate, atol=1e-6)
    assert np.allclose(np.gradient(rate, t), rate_dot, atol=2e-3)
    assert rate[0] == rate[-1] == 1.0 and rate_dot[0] == rate_dot[-1] == 0.0


def test_no_warp_beyond_the_clocks_limits_and_the_clock_refuses_bad_ones():
    assert gentlest_warp(1.0, 0.55, 0.30, max_rate=1.5, max_rate_dot=4.0) is None   # pace
    assert gentlest_warp(1.0, 0.30, 0.20, max_rate=3.0, max_rate_dot=4.0) is None   # its rate
    assert gentlest_warp(1.0, 0.30, 0.40, max_rate=1.5, max_rate_dot=4.0) is None   # later
    clock = PlanClock()
    for bad in (Warp(1.0, 1.4, float('nan')), Warp(1.0, 1.4, -0.1), Warp(1.0, 1.05, 0.01)):
        with pytest.raises(ValueError):
            clock.add(bad)
    clock.add(Warp(1.0, 1.4, 0.1))
    with pytest.raises(ValueError, match='overlaps'):
        clock.add(Warp(1.3, 1.8, 0.1))
    assert len(clock.warps) == 1


def test_trial_derivatives_are_the_chain_rule():
    clock = PlanClock()
    clock.add(Warp(0.2, 0.6, 0.12))
    t = np.arange(0.0, 0.8, 1e-4)
    t_n, rate, rate_dot = np.array([clock.rates(x) for x in t]).T
    x = np.sin(3.0 * t_n)
    xd, xdd = trial_derivatives(3.0 * np.cos(3.0 * t_n), -9.0 * np.sin(3.0 * t_n), rate,
                                rate_dot)
    assert np.allclose(np.gradient(x, t)[1:-1], xd[1:-1], atol=1e-5)
    assert np.allclose(np.gradient(np.gradient(x, t), t)[5:-5], xdd[5:-5], atol=2e-2)


def test_the_com_keeps_the_pendulums_pace_through_a_warp():
    # A CoM at constant velocity: through the warp the plan's CoM c(t_n) + D must be c(t + L0).
    dt, v = 0.002, np.array([0.5, -0.1])
    t = np.arange(0.0, 4.0, dt)
    c = t[:, None] * v
    com = (c, np.tile(v, (t.size, 1)), np.zeros_like(c))
    lead_before, warp = 0.05, Warp(1.0, 1.4, 0.12)
    clock = PlanClock()
    clock.add(Warp(0.2, 0.5, lead_before))
    clock.add(warp)
    k0 = int(round(clock.nominal_time(1.0) / dt))
    dev = warp_com_deviation(com, t, k0, t.size, warp, lead_before,
                             preview_gains(dt, 0.88, 1.6))
    for t_s in (1.1, 1.2, 1.3):
        t_n = clock.nominal_time(t_s)
        k = int(round(t_n / dt))
        assert c[k] + dev[k - k0, :, 0] == pytest.approx((t_s + lead_before) * v, abs=2e-3)
    assert np.max(np.abs(dev[-1, :, 0])) < 1e-3         # then onto the plan ahead
    assert np.all(np.isfinite(dev))


def test_off_the_nominals_samples_the_deviation_stays_smooth_and_the_plans_zmp_sane(gait):
    # A first warp off the 2 ms grid, then a second decision off it too: the CoM deviation's
    # derivatives come from the chain rule, not from differences across the warp's ends.
    com = ShiftedPlan(gait).com
    dt = float(gait.t[1] - gait.t[0])
    lead_before, warp = 0.0009, Warp(3.2513, 3.6513, 0.1)
    k0 = int(round((warp.start_s + lead_before) / dt))
    dev = warp_com_deviation(com, gait.t, k0, k0 + 1000, warp, lead_before,
                             preview_gains(dt, 0.88, 1.6))
    assert np.max(np.abs(dev[:, :, 2])) < 10.0              # m/s² (without the chain rule: 59)
    assert np.max(np.abs(np.diff(dev[:, :, 0], axis=0))) < 2e-3     # no jump between samples
    assert np.max(np.abs(dev[0, :, :2])) < 1e-3 and np.max(np.abs(dev[-1, :, 0])) < 5e-3
    k, stance, st = early_single_support(gait)
    q, v = nominal_state(gait, k, (0.3, 0.0, 0.0))
    rec = StepRecovery(gait, RecoveryParams(adapt_timing=True, timing_readings=1,
                                            max_clock_rate=3.0, max_clock_rate_dot=50.0))
    early = rec.update(float(gait.t[k]) + 0.0013, q, v, stance)
    assert early.warp is not None
    # The plan's ZMP (/zmp/nominal) moves by centimetres per period, as the nominal's does at
    # its contact changes, sped up by the clock (with differences across the warp's ends, by
    # metres at the decision).
    t = np.arange(early.warp.start_s, early.warp.end_s + 0.3, 0.002)
    zmp = np.array([rec.reference_at(x)[3] for x in t])
    assert np.all(np.isfinite(zmp)) and np.max(np.abs(np.diff(zmp, axis=0))) < 0.15


def early_single_support(gait, step=2, after_s=0.05):
    st = fs.plan_steps(fs.GaitParams(**gait.params))[step]
    return int(round((st.liftoff_s + after_s) / (gait.t[1] - gait.t[0]))), fs.OTHER[st.side], st


def test_a_foothold_out_of_reach_comes_within_it_by_landing_earlier(gait):
    k, stance, st = early_single_support(gait)
    q, v = nominal_state(gait, k, (0.3, 0.0, 0.0))
    t = float(gait.t[k])
    loose = {'max_clock_rate': 3.0, 'max_clock_rate_dot': 50.0}
    late = StepRecovery(gait, RecoveryParams(adapt_timing=False, **loose)).update(t, q, v, stance)
    rec = StepRecovery(gait, RecoveryParams(adapt_timing=True, timing_readings=1, **loose))
    early = rec.update(t, q, v, stance)
    limit = rec.params.limits.max_forward_m - rec.p.step_length_m
    # The nominal's timing puts the foot at the legs' limit; the latest touchdown that brings
    # it within their reach is taken (just within: the latest of the candidate times).
    assert late.warp is None and late.du_m[0] == pytest.approx(limit)
    assert early.warp is not None and 0.0 < early.du_m[0] < limit - 1e-6
    assert early.warp.start_s == t and early.warp.end_s < st.touchdown_s - 0.01
    assert early.warp.end_s - t >= rec.params.limits.min_time_s - 1e-9
    # The plan's touchdown comes at the warp's end: double support just after it.
    assert rec.nominal_time(early.warp.end_s) == pytest.approx(st.touchdown_s)
    k_after = rec.plan.sample(rec.nominal_time(early.warp.end_s + 0.01))
    assert gait.stance[k_after] == fs.DSP
    # The reference's velocity is in trial time, the rate of its angles (over 10 ms: the plan
    # is read at the nominal's 2 ms samples, which a faster clock skips).
    mid = 0.5 * (t + early.warp.end_s)
    _, qd0, _, _, _ = rec.reference_at(mid)
    q1, _, _, _, _ = rec.reference_at(mid + 0.01)
    q_1, _, _, _, _ = rec.reference_at(mid - 0.01)
    assert np.allclose((q1 - q_1) / 0.02, qd0, atol=0.1 * np.abs(qd0).max())
    assert rec.plan.clock.rates(mid)[1] > 1.5


def test_with_two_timing_readings_a_touchdown_comes_earlier_only_on_the_second(gait):
    k, stance, st = early_single_support(gait)
    rec = StepRecovery(gait, RecoveryParams(timing_readings=2))
    assert rec.params.adapt_timing
    q, v = nominal_state(gait, k, (0.3, 0.0, 0.0))
    first = rec.update(float(gait.t[k]), q, v, stance)
    # The first reading that calls for an earlier touchdown moves the foothold alone, to the
    # legs' limit: a clock run ahead is not taken back, a foothold is moved again.
    assert first is not None and first.warp is None and rec.plan.clock.warps == []
    assert first.du_m[0] == pytest.approx(rec.params.limits.max_forward_m - rec.p.step_length_m)
    # A later reading of the same step still beyond the legs' reach lands it earlier.
    later = k + int(round(rec.params.min_interval_s / (gait.t[1] - gait.t[0])))
    q, v = nominal_state(gait, later, (0.6, 0.0, 0.0))
    second = rec.update(float(gait.t[later]), q, v, stance)
    assert second is not None and second.warp is not None and second.warp.lead_s > 0.0
    assert rec.plan.clock.warps == [second.warp]
    assert second.warp.end_s < st.touchdown_s - 0.01


def test_the_clocks_limits_bound_the_earlier_touchdown(gait):
    k, stance, st = early_single_support(gait)
    q, v = nominal_state(gait, k, (0.3, 0.0, 0.0))
    rec = StepRecovery(gait, RecoveryParams(adapt_timing=True, timing_readings=1))
    adj = rec.update(float(gait.t[k]), q, v, stance)
    assert adj.warp is not None and adj.warp.lead_s > 0.0
    assert adj.warp.peak_rate <= rec.params.max_clock_rate + 1e-9
    assert 1.875 * adj.warp.lead_s / ((adj.warp.end_s - adj.warp.start_s - adj.warp.blend_s)
                                      * adj.warp.blend_s) <= rec.params.max_clock_rate_dot + 1e-9
    rec.reset()
    assert rec.plan.clock.warps == [] and rec.nominal_time(5.0) == 5.0


def test_without_a_push_nothing_comes_early(gait):
    rec = StepRecovery(gait, RecoveryParams(adapt_timing=True))
    for k in range(0, gait.t.size, 5):
        code = int(gait.stance[k])
        if code != fs.DSP:
            q, v = nominal_state(gait, k)
            assert rec.update(float(gait.t[k]), q, v, fs.STANCE_NAME[code]) is None
    assert rec.plan.clock.warps == []


@pytest.mark.slow
def test_the_closed_loop_walks_on_through_an_earlier_touchdown():
    from push_recovery import push_time_ns, trunk_push
    from biped_control.study.trials import run_trial
    sc = scenarios.build('walk', steps=5)
    # Forward in mid single support of step 3: the second adjustment of that step needs more
    # than the legs reach at the nominal's time and lands it earlier (bench/RESULTS.md).
    push = trunk_push(340.0, 0.0, push_time_ns(sc.gait, 3))
    log = run_trial(sc, pushes=[push], recovery=RecoveryParams(adapt_timing=True))
    leads = [lead for *_, lead in log.recovery_steps]
    assert max(leads) > 0.005
    assert log.fell_at_s is None and log.base_position_m[-1][2] > 0.8
    assert np.all(np.isfinite(log.joint_error_rad))


@pytest.mark.slow
def test_the_earlier_touchdown_holds_a_push_towards_the_stance_side():
    from push_recovery import push_time_ns, trunk_push
    from biped_control.study.trials import run_trial
    sc = scenarios.build('walk', steps=5)
    # 206.25 N towards the stance side (right foot standing; the push table's bisection point
    # between its 188 and 206 N entries): the outward step after the crossing one is at the
    # legs' width limit; only landing it earlier saves the walk (bench/RESULTS.md).
    push = trunk_push(206.25, 270.0, push_time_ns(sc.gait, 3))
    nominal = run_trial(sc, pushes=[push], recovery=RecoveryParams(adapt_timing=False))
    earlier = run_trial(sc, pushes=[push], recovery=RecoveryParams(adapt_timing=True))
    assert nominal.fell_at_s is not None
    assert earlier.fell_at_s is None and earlier.base_position_m[-1][2] > 0.8
    assert max((lead for *_, lead in earlier.recovery_steps), default=0.0) > 0.05
