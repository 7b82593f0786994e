"""ZMP from sole wrenches (property-based) and the torque sum."""

from biped_control.tracking.torque_mux import MuxInputError, StampPolicy, TorqueMux
from biped_sim.model.description import effort_limits_nm, JOINT_NAMES
from biped_sim.physics.sole_wrench import estimate_zmp, foot_cop_m
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

finite = st.floats(-200.0, 200.0, allow_nan=False)
IDENTITY = np.eye(3)


def flat_poses(dx=0.3, dy=0.18):
    return {'left': (np.array([dx, dy / 2, 0.0]), IDENTITY),
            'right': (np.array([0.0, -dy / 2, 0.0]), IDENTITY)}


@settings(max_examples=200, deadline=None)
@given(fl=st.floats(20.0, 1000.0), fr=st.floats(20.0, 1000.0), tl=st.tuples(finite, finite),
       tr=st.tuples(finite, finite))
def test_zmp_lies_between_the_two_cops(fl, fr, tl, tr):
    wrenches = {'left': (np.array([0, 0, fl]), np.array([tl[0], tl[1], 0.0])),
                'right': (np.array([0, 0, fr]), np.array([tr[0], tr[1], 0.0]))}
    poses = flat_poses()
    est = estimate_zmp(wrenches, poses, 10.0)
    cops = {s: poses[s][0][:2] + foot_cop_m(*wrenches[s], 10.0) for s in wrenches}
    # On the segment between the CoPs: the convex hull of two points.
    a, b = cops['right'], cops['left']
    s = (est.zmp_m[:2] - a) @ (b - a) / ((b - a) @ (b - a))
    assert -1e-9 <= s <= 1 + 1e-9
    assert np.allclose(a + s * (b - a), est.zmp_m[:2], atol=1e-9)
    assert est.stance == ('left' if fl >= fr else 'right')


@given(fz=st.floats(-1000.0, 10.0), t=st.tuples(finite, finite))
def test_unloaded_feet_never_divide(fz, t):
    assert foot_cop_m(np.array([0, 0, fz]), np.array([t[0], t[1], 0.0]), 10.0) is None
    est = estimate_zmp({'left': (np.array([0, 0, fz]), np.zeros(3)),
                        'right': (np.array([0, 0, 0.0]), np.zeros(3))}, flat_poses())
    assert est.zmp_m is None and not any(est.in_contact.values())


def test_known_wrenches_give_the_analytic_zmp():
    # 400 N at 2 cm ahead of the left sole centre, 200 N at the right sole centre.
    wrenches = {'left': (np.array([0, 0, 400.0]), np.array([0.0, -8.0, 0.0])),
                'right': (np.array([0, 0, 200.0]), np.zeros(3))}
    est = estimate_zmp(wrenches, flat_poses())
    expected = (400 * np.array([0.32, 0.09]) + 200 * np.array([0.0, -0.09])) / 600
    assert est.zmp_m[:2] == pytest.approx(expected)
    assert est.zmp_stance_m == pytest.approx(expected - [0.3, 0.09])


def test_mux_sums_by_name_and_clips():
    mux = TorqueMux()
    p1 = list(np.arange(18.0))
    mux.add_p2(5, ['l_ankle_roll', 'waist_roll'], [1.0, -2.0])
    out = mux.combine(5, list(JOINT_NAMES), p1)
    assert out[JOINT_NAMES.index('l_ankle_roll')] == p1[5] + 1.0
    assert out[JOINT_NAMES.index('waist_roll')] == p1[13] - 2.0
    assert mux.combine(6, list(JOINT_NAMES), p1)[5] == p1[5]    # no P2 of that stamp
    assert mux.counters['sent_p1_only'] == 1
    big = mux.combine(7, list(JOINT_NAMES), [1e5] * 18)
    assert np.allclose(big, effort_limits_nm()) and mux.counters['clipped'] == 1


@pytest.mark.parametrize('names, efforts, match', [
    (list(JOINT_NAMES), [0.0] * 17, 'names but'),
    (list(JOINT_NAMES[:-1]), [0.0] * 17, 'missing'),
    (list(JOINT_NAMES), [np.nan] + [0.0] * 17, 'non-finite'),
])
def test_mux_refuses_bad_p1(names, efforts, match):
    mux = TorqueMux()
    with pytest.raises(MuxInputError, match=match):
        mux.combine(1, names, efforts)
    assert mux.counters['rejected_p1'] == 1 and mux.counters['sent'] == 0


def test_mux_refuses_bad_p2():
    mux = TorqueMux()
    with pytest.raises(MuxInputError, match='unknown'):
        mux.add_p2(1, ['tail'], [1.0])
    with pytest.raises(MuxInputError, match='non-finite'):
        mux.add_p2(1, ['waist_roll'], [np.inf])
    assert mux.counters['rejected_p2'] == 2 and not mux.has_p2(1)


def test_feasible_fraction_keeps_the_cop_in_the_sole():
    from biped_control.dynamics.zmp_feasible import feasible_fraction
    hl, hw = 0.1, 0.05
    inside = np.array([0, 0, 700.0, 0, 0, 0])                 # CoP at the centre
    beyond = np.array([0, 0, 700.0, 0, -0.2 * 700.0, 0])     # CoP x = +0.2 m
    a = feasible_fraction(inside, beyond, hl, hw)
    assert a == pytest.approx(0.5)                             # CoP x = 0.1 at a = 0.5
    assert feasible_fraction(inside, inside, hl, hw) == 1.0
    assert feasible_fraction(beyond, inside, hl, hw) == 0.0   # starts outside
    assert feasible_fraction(np.zeros(6), inside, hl, hw) == 0.0
    from biped_control.dynamics.zmp_feasible import cop_inside
    assert cop_inside(inside, hl, hw) and not cop_inside(beyond, hl, hw)
    assert not cop_inside(np.zeros(6), hl, hw)                 # unloaded: no CoP


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-300, 300), min_size=6, max_size=6),
       st.floats(50, 1500))
def test_feasible_fraction_is_the_largest_inside(torques, fz):
    from biped_control.dynamics.zmp_feasible import feasible_fraction
    hl, hw = 0.1, 0.05
    w0 = np.array([0, 0, 700.0, 0, 0, 0])
    w1 = np.array([0, 0, fz, torques[0], torques[1], 0])
    a = feasible_fraction(w0, w1, hl, hw)
    w = w0 + a * (w1 - w0)
    cop = np.array([-w[4] / w[2], w[3] / w[2]])
    assert abs(cop[0]) <= hl + 1e-9 and abs(cop[1]) <= hw + 1e-9
    if a < 1.0:                                    # a little more leaves the sole
        w = w0 + min(1.0, a + 1e-6) * (w1 - w0)
        cop = np.array([-w[4] / w[2], w[3] / w[2]])
        assert abs(cop[0]) > hl - 1e-7 or abs(cop[1]) > hw - 1e-7


def _cop(w):
    return np.array([-w[4] / w[2], w[3] / w[2]])


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.09), st.floats(-0.04, 0.04))
def test_feasible_correction_is_the_nearest_inside(seed, cop_x, cop_y):
    from biped_control.dynamics.zmp_feasible import feasible_correction
    from scipy.optimize import minimize
    hl, hw = 0.1, 0.05
    rng = np.random.default_rng(seed)
    w_ff = np.array([0, 0, 700.0, 700.0 * cop_y, -700.0 * cop_x, 0])     # CoP inside
    jac = rng.normal(size=(6, 18)) * np.array([5, 5, 20, 4, 4, 2])[:, None]
    target = rng.normal(size=18) * 3.0
    a = feasible_correction(w_ff, jac, target, hl, hw)
    w = w_ff + jac @ a
    assert w[2] > 0 and np.all(np.abs(_cop(w)) <= np.array([hl, hw]) + 1e-9)
    if np.all(np.abs(_cop(w_ff + jac @ target)) <= [hl, hw]):
        assert np.array_equal(a, target)            # feasible: eq. 2 unchanged
    # The same QP solved by a general-purpose solver is no nearer.
    edges = [lambda x, i=i, s=s, h=h: h * (w_ff + jac @ x)[2] - s * (w_ff + jac @ x)[i]
             for i, s, h in ((4, -1, hl), (4, 1, hl), (3, 1, hw), (3, -1, hw))]
    ref = minimize(lambda x: np.sum((x - target) ** 2), np.zeros(18), method='SLSQP',
                   constraints=[{'type': 'ineq', 'fun': f} for f in edges])
    assert np.sum((a - target) ** 2) <= ref.fun + 1e-6 * (1 + ref.fun)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(-400.0, 100.0), st.floats(10.0, 300.0))
def test_feasible_correction_loads_a_sole_the_feedforward_lifts(seed, fz_ff, floor):
    """Where the nominal's accelerations alone lift the sole, the nearest loaded one is found."""
    from biped_control.dynamics.zmp_feasible import feasible_correction
    from scipy.optimize import minimize
    hl, hw = 0.1, 0.05
    rng = np.random.default_rng(seed)
    w_ff = np.array([0.0, 0.0, fz_ff, 5.0, -3.0, 0.0])
    jac = rng.normal(size=(6, 18)) * np.array([5, 5, 20, 4, 4, 2])[:, None]
    target = rng.normal(size=18) * 3.0
    a = feasible_correction(w_ff, jac, target, hl, hw, floor)
    assert a is not None
    w = w_ff + jac @ a
    assert w[2] >= floor - 1e-6 and np.all(np.abs(_cop(w)) <= np.array([hl, hw]) + 1e-9)
    cons = [lambda x, i=i, s=s, h=h: h * (w_ff + jac @ x)[2] - s * (w_ff + jac @ x)[i]
            for i, s, h in ((4, -1, hl), (4, 1, hl), (3, 1, hw), (3, -1, hw))]
    cons.append(lambda x: (w_ff + jac @ x)[2] - floor)
    ref = minimize(lambda x: np.sum((x - target) ** 2), np.zeros(18), method='SLSQP',
                   constraints=[{'type': 'ineq', 'fun': f} for f in cons])
    assert np.sum((a - target) ** 2) <= ref.fun + 1e-6 * (1 + ref.fun)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(20.0, 200.0))
def test_feasible_correction_with_torque_limits_is_the_nearest_within_them(seed, limit_nm):
    from biped_control.dynamics.zmp_feasible import feasible_correction
    from scipy.optimize import minimize
    hl, hw = 0.1, 0.05
    rng = np.random.default_rng(seed)
    w_ff = np.array([0.0, 0.0, 700.0, 10.0, -20.0, 0.0])
    jac = rng.normal(size=(6, 18)) * np.array([5, 5, 20, 4, 4, 2])[:, None]
    tau_ff, tau_jac = rng.normal(size=18) * 5.0, rng.normal(size=(18, 18)) * 10.0
    limit = np.full(18, limit_nm)
    target = rng.normal(size=18) * 3.0
    a = feasible_correction(w_ff, jac, target, hl, hw, 30.0, (tau_ff, tau_jac, limit))
    assert a is not None
    w = w_ff + jac @ a
    assert np.all(np.abs(tau_ff + tau_jac @ a) <= limit + 1e-6)
    assert w[2] >= 30.0 - 1e-6 and np.all(np.abs(_cop(w)) <= np.array([hl, hw]) + 1e-9)
    cons = [lambda x, i=i, s=s, h=h: h * (w_ff + jac @ x)[2] - s * (w_ff + jac @ x)[i]
            for i, s, h in ((4, -1, hl), (4, 1, hl), (3, 1, hw), (3, -1, hw))]
    cons += [lambda x: (w_ff + jac @ x)[2] - 30.0,
             lambda x: limit - tau_ff - tau_jac @ x, lambda x: limit + tau_ff + tau_jac @ x]
    ref = minimize(lambda x: np.sum((x - target) ** 2), np.zeros(18), method='SLSQP',
                   constraints=[{'type': 'ineq', 'fun': f} for f in cons])
    assert np.sum((a - target) ** 2) <= ref.fun + 1e-6 * (1 + ref.fun)


def test_feasible_correction_under_limits_that_cannot_hold_the_sole_is_none():
    from biped_control.dynamics.zmp_feasible import feasible_correction
    w_ff = np.array([0.0, 0.0, 700.0, 0.0, 0.0, 0.0])
    jac = np.zeros((6, 18))
    jac[2, 0] = 1.0                                             # a_0 loads the sole
    tau = (np.full(18, 50.0), np.eye(18), np.full(18, 10.0))    # the feedforward alone is 50
    assert feasible_correction(w_ff, jac, np.zeros(18), 0.1, 0.05, 30.0, tau) is not None
    tau = (np.full(18, 50.0), np.zeros((18, 18)), np.full(18, 10.0))  # and no a changes it
    assert feasible_correction(w_ff, jac, np.zeros(18), 0.1, 0.05, 30.0, tau) is None
    jac[2, 0] = 20.0         # within the limits a_0 is in [-60, -40]: f_z in [-500, -100] N
    tau = (np.full(18, 50.0), np.eye(18), np.full(18, 10.0))
    assert feasible_correction(w_ff, jac, np.zeros(18), 0.1, 0.05, 30.0, tau) is None


def test_least_distance_is_exact_near_and_far():
    from biped_control.dynamics.zmp_feasible import least_distance
    box = np.vstack([np.eye(2), -np.eye(2)])
    for d in (1.0, 1e3, 1e6):
        a = least_distance(np.array([d, 3.0]), box, np.ones(4))
        assert np.allclose(a, [1.0, 1.0], atol=1e-9 * d)
    assert least_distance(np.array([0.5, 0.0]), box, np.ones(4)).tolist() == [0.5, 0.0]
    assert least_distance(np.zeros(2), np.array([[1.0, 0.0], [-1.0, 0.0]]),
                          np.array([-1.0, -1.0])) is None           # x <= -1 and x >= 1
    assert least_distance(np.zeros(2), np.zeros((1, 2)), np.array([-1.0])) is None


def test_feasible_correction_with_no_floor_refuses_a_sole_left_unloaded():
    from biped_control.dynamics.zmp_feasible import feasible_correction
    rng = np.random.default_rng(5)
    w_ff = np.array([0.0, 0.0, -100.0, 0.0, 0.0, 0.0])     # the feedforward lifts the sole
    jac = rng.normal(size=(6, 18)) * np.array([5, 5, 20, 4, 4, 2])[:, None]
    assert feasible_correction(w_ff, jac, np.zeros(18), 0.1, 0.05) is None      # f_z = 0
    assert feasible_correction(w_ff, jac, np.zeros(18), 0.1, 0.05, 30.0) is not None


def test_feasible_correction_moves_continuously_through_the_floor():
    """Lowering the feedforward's normal force through zero moves the correction by little."""
    from biped_control.dynamics.zmp_feasible import feasible_correction
    rng = np.random.default_rng(3)
    jac = rng.normal(size=(6, 18)) * np.array([5, 5, 20, 4, 4, 2])[:, None]
    target = rng.normal(size=18)
    out = [feasible_correction(np.array([0.0, 0.0, fz, 2.0, -1.0, 0.0]), jac, target, 0.1,
                               0.05, 30.0) for fz in np.linspace(60.0, -60.0, 121)]
    assert all(a is not None for a in out)
    steps = [np.max(np.abs(b - a)) for a, b in zip(out, out[1:])]
    assert max(steps) < 0.05    # 1 N of feedforward per step: no jump to another branch


def test_feasible_correction_without_a_feasible_wrench_is_none():
    from biped_control.dynamics.zmp_feasible import feasible_correction
    unloaded = np.zeros(6)
    no_effect = np.zeros((6, 18))
    assert feasible_correction(unloaded, no_effect, np.ones(18), 0.1, 0.05) is None


def test_mux_refuses_a_p2_beyond_its_bound():
    mux = TorqueMux()
    with pytest.raises(MuxInputError, match='bound'):
        mux.add_p2(1, ['waist_roll'], [1e9])
    assert mux.counters['rejected_p2'] == 1 and not mux.has_p2(1)
    mux.p2_limits_nm = mux.limits_nm * 0.1
    limit = mux.p2_limits_nm[JOINT_NAMES.index('waist_roll')]
    mux.add_p2(2, ['waist_roll'], [0.99 * limit])
    with pytest.raises(MuxInputError, match='bound'):
        mux.add_p2(3, ['waist_roll'], [1.01 * limit])


def test_stamps_far_from_the_newest_state_are_not_believed():
    mux = TorqueMux()
    policy = StampPolicy(horizon_ns=10**9, stale_ns=10**8)
    assert policy.judge(5) is None                       # no state yet: nothing to judge by
    policy.on_state(2 * 10**9, mux)
    assert policy.judge(2 * 10**9 + 2_000_000) is None   # a P1 a period ahead of /clock
    assert policy.judge(10**15) == 'future'
    assert policy.judge(0) == 'stale'


def test_realtime_a_future_p2_does_not_keep_garic_alive_and_a_dead_garic_costs_one_wait():
    mux = TorqueMux()
    policy = StampPolicy(horizon_ns=10**9, stale_ns=10**8)
    policy.on_state(10**9, mux)
    mux.add_p2(10**9, ['waist_roll'], [1.0])
    assert policy.should_wait(10**9 + 2_000_000, mux, 1)    # GARIC alive, P2 not yet there
    assert not policy.should_wait(10**9, mux, 1)            # its P2 is there: send
    # A wait timed out: no more waiting until a P2 arrives.
    policy.suspect = True
    assert not policy.should_wait(10**9 + 4_000_000, mux, 1)
    policy.suspect = False
    # Older than garic_stale_s: absent. A P2 'from the future' (stored before the policy
    # could judge it) never makes a P1 wait.
    assert not policy.should_wait(10**9 + 2 * 10**8, mux, 1)
    mux.add_p2(10**15, ['waist_roll'], [1.0])
    assert not policy.should_wait(10**9 + 6_000_000, mux, 1)


def test_in_lockstep_every_p1_waits_for_its_p2_while_garic_publishes():
    mux = TorqueMux()
    policy = StampPolicy(horizon_ns=10**9, stale_ns=10**8, lockstep=True)
    policy.on_state(0, mux)
    # The first state of an episode too: no P2 seen before is needed, only a publisher.
    assert policy.should_wait(0, mux, 1)
    assert not policy.should_wait(0, mux, 0)             # no GARIC in the graph: P1 alone
    mux.add_p2(0, [], [])                                # GARIC's "nothing for this state"
    assert not policy.should_wait(0, mux, 1)
    assert np.array_equal(mux.combine(0, JOINT_NAMES, np.ones(len(JOINT_NAMES))),
                          np.ones(len(JOINT_NAMES)))
    assert mux.counters['sent_p1_only'] == 0
    # However old GARIC's last P2 is, and after a wait that a realtime mux gave up on.
    policy.suspect = True
    assert policy.should_wait(10**12, mux, 1)


def test_a_clock_that_goes_back_forgets_the_old_runs_p2():
    mux = TorqueMux()
    policy = StampPolicy(horizon_ns=10**9, stale_ns=10**8)
    for k in range(1, 20):
        policy.on_state(k * 10**9, mux)
        mux.add_p2(k * 10**9, ['waist_roll'], [1.0])
    assert policy.on_state(2_000_000, mux)               # a restarted simulator
    assert mux.counters['clock_back'] == 1 and mux.latest_p2_stamp() is None
    mux.add_p2(2_000_000, ['waist_roll'], [1.0])
    assert mux.has_p2(2_000_000)                         # kept, not dropped as the oldest
    assert not policy.on_state(4_000_000, mux)
