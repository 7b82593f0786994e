"""GARIC's core against finite differences, and the cart-pole it is to be verified on."""

from pathlib import Path

from biped_control.garic import cartpole
from biped_control.garic.asn import ASN, RuleBase, softmin, triangular
from biped_control.garic.learner import AEN, Garic, Rates
import numpy as np
import pytest
import yaml

CONFIG = yaml.safe_load((Path(__file__).resolve().parents[1] / 'config' / 'garic_cartpole.yaml')
                        .read_text(encoding='utf-8'))


def test_triangular_labels_and_shoulders():
    x = np.array([0.0, 0.1, -0.3, 5.0, 0.1, -0.05])
    labels = np.array([[0.0, 0.2, 0.2], [0.0, 0.2, 0.2], [0.0, 0.2, 0.2],
                       [0.2, 0.2, 1e9],                    # open right shoulder
                       [0.2, 0.2, 1e9], [0.0, 0.1, 0.3]])
    mu, grad = triangular(x, labels)
    assert mu == pytest.approx([1.0, 0.5, 0.0, 1.0, 0.5, 0.5])
    eps = 1e-7
    for idx in np.ndindex(labels.shape):
        if labels[idx] >= 1e8:
            continue
        up, down = labels.copy(), labels.copy()
        up[idx] += eps
        down[idx] -= eps
        num = (triangular(x, up)[0] - triangular(x, down)[0]) / (2 * eps)
        if idx[0] not in (0, 2):               # not at a kink (the centre) or the zero edge
            assert grad[idx] == pytest.approx(num[idx[0]], abs=1e-6), idx


def test_softmin_tends_to_min_masks_and_its_derivative():
    mu = np.array([[0.3, 0.8, 0.6], [0.7, 0.2, 0.9]])
    mask = np.array([[True, True, True], [True, False, True]])   # row 2 ignores its 0.2
    w, dw = softmin(mu, mask, 50.0)
    assert w == pytest.approx([0.3, 0.7], abs=0.01)
    assert dw[1, 1] == 0.0
    eps = 1e-6
    w, dw = softmin(mu, mask, 10.0)
    for i, j in np.ndindex(mu.shape):
        d = np.zeros_like(mu)
        d[i, j] = eps
        num = (softmin(mu + d, mask, 10.0)[0] - softmin(mu - d, mask, 10.0)[0]) / (2 * eps)
        assert dw[i, j] == pytest.approx(num[i], rel=1e-5, abs=1e-8)


def test_asn_gradients_match_finite_differences():
    asn = ASN(RuleBase.from_dict(CONFIG), softmin_k=10.0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = np.array([rng.uniform(-0.15, 0.15), rng.uniform(-0.6, 0.6),
                      rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5)])
        g_in, g_out = asn.gradients(asn.trace(x))
        eps = 1e-7
        for arr, grad in [(asn.out_labels, g_out)] + list(zip(asn.in_labels, g_in)):
            for idx in np.ndindex(arr.shape):
                if arr[idx] >= 1e8:
                    continue                                   # an open side: not a parameter
                old = arr[idx]
                arr[idx] = old + eps
                f_plus = asn.forward(x)
                arr[idx] = old - eps
                f_minus = asn.forward(x)
                arr[idx] = old
                assert grad[idx] == pytest.approx((f_plus - f_minus) / (2 * eps),
                                                  rel=1e-4, abs=1e-6), idx


def test_aen_updates_move_the_value_with_the_reinforcement():
    aen = AEN(4, 5, np.random.default_rng(1))
    x = np.array([0.1, -0.2, 0.3, 0.05])
    v0, y = aen.value(x)
    aen.learn(+1.0, x, y, beta=0.1, beta_h=0.1)
    assert aen.value(x)[0] > v0
    v1, y = aen.value(x)
    aen.learn(-1.0, x, y, beta=0.1, beta_h=0.1)
    assert aen.value(x)[0] < v1


def test_internal_reinforcement_is_the_td_error():
    agent = Garic(RuleBase.from_dict(CONFIG), 4, Rates(), seed=0, learning=False)
    x0, x1 = np.zeros(4), np.full(4, 0.1)
    agent.step(x0, x0, 0.0)
    assert agent.r_hat == 0.0                         # the first step of a trial
    v0 = agent.prev['v']
    agent.step(x1, x1, 0.0)
    assert agent.r_hat == pytest.approx(0.9 * agent.aen.value(x1)[0] - v0)
    v1 = agent.prev['v']
    agent.step(x0, x0, -1.0, failed=True)
    assert agent.r_hat == pytest.approx(-1.0 - v1)


def test_cartpole_dynamics_fall_the_right_way():
    s = cartpole.step(np.array([0.0, 0.0, 0.05, 0.0]), 0.0)
    assert s[3] > 0                                    # gravity tips the pole further
    s = cartpole.step(np.zeros(4), 10.0)
    assert s[1] > 0 and s[3] < 0                       # pushing +x turns the pole to -theta
    assert cartpole.failed(np.array([2.5, 0, 0, 0])) and cartpole.failed(
        np.array([0, 0, np.radians(12.5), 0]))


def test_the_rule_base_balances_without_learning():
    res = cartpole.run_seed(CONFIG, 'paper', seed=0, max_trials=0, learning=False,
                            success_steps=20_000)
    assert res.trials_to_balance == 0


def test_the_scaled_rule_base_cannot_balance_without_learning():
    # Frozen, under the SAM's exploration (the fair baseline, below): without the noise the
    # x0.1 base's trial from near rest is marginal, and whether it holds 20,000 steps turned
    # on the machine's floating-point rounding.
    res = cartpole.run_seed(CONFIG, 'scaled', seed=0, max_trials=2, learning=False,
                            success_steps=20_000, explore=True)
    assert res.trials_to_balance is None


def test_the_cartpole_command_reports_per_seed_counts(capsys):
    import json

    from biped_control.cli.cartpole import main
    assert main(['--seeds', '2', '--max-trials', '0', '--success-steps', '2000',
                 '--no-learning']) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].startswith('seed 0: balanced after 0 failed trials')
    assert json.loads(out[-1]) == {'rules': 'paper', 'learning': False, 'explore': False,
                                   'rates': {}, 'trials_to_balance': {'0': 0, '1': 0}}
    assert main(['--seeds', '1', '--first-seed', '3', '--max-trials', '0',
                 '--success-steps', '100', '--no-learning']) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])[
        'trials_to_balance'] == {'3': 0}


def test_a_frozen_controller_with_exploration_is_the_fair_baseline():
    # At rest the cart-pole is an equilibrium of any rule base: only the SAM's noise tests it.
    half = {**CONFIG, 'scaled_factor': 0.5}
    still = cartpole.run_seed(half, 'scaled', seed=0, max_trials=0, learning=False,
                              success_steps=5000)
    noisy = cartpole.run_seed(half, 'scaled', seed=0, max_trials=0, learning=False,
                              success_steps=5000, explore=True)
    paper = cartpole.run_seed(CONFIG, 'paper', seed=0, max_trials=0, learning=False,
                              success_steps=5000, explore=True)
    assert still.trials_to_balance == 0 and noisy.trials_to_balance is None
    assert paper.trials_to_balance == 0


def test_the_weak_rule_base_keeps_the_pole_up_but_loses_the_cart():
    rules = cartpole.rule_base(CONFIG, 'weak')
    ze = list(CONFIG['outputs']).index('ZE')
    assert rules.output_labels[ze, 0] == CONFIG['weak_ze_shift_n']
    res = cartpole.run_seed(CONFIG, 'weak', seed=0, max_trials=1, learning=False,
                            explore=True)
    assert res.trials_to_balance is None and max(res.steps_per_trial) < 1000


def test_the_cart_rules_recentre_a_cart_at_rest():
    # A balanced pole with the cart off-centre and at rest must get a push (away from the
    # centre first: the pole then tips towards it), or any bias on the force drifts the cart.
    asn = Garic(cartpole.rule_base(CONFIG, 'paper'), 4, seed=0, learning=False).asn
    assert asn.forward(np.array([0.0, 0.0, 0.5, 0.0])) > 0.3
    assert asn.forward(np.array([0.0, 0.0, -0.5, 0.0])) < -0.3
    assert asn.forward(np.zeros(4)) == pytest.approx(0.0)
    # Frozen, exploring, with 1 N added to ZE, it still balances.
    tolerant = {**CONFIG, 'weak_ze_shift_n': 1.0}
    res = cartpole.run_seed(tolerant, 'weak', seed=0, max_trials=0, learning=False,
                            success_steps=20_000, explore=True)
    assert res.trials_to_balance == 0


@pytest.mark.slow
def test_learning_rescues_the_weak_rule_base_for_100000_steps():
    # Issue 5's check: the weakened base (ZE shifted) fails every trial when frozen under the same
    # exploration, and learning balances the full 100,000 steps within 100 trials.
    for seed in (0, 4):
        frozen = cartpole.run_seed(CONFIG, 'weak', seed, max_trials=5, learning=False,
                                   explore=True)
        assert frozen.trials_to_balance is None and max(frozen.steps_per_trial) < 2000
        learned = cartpole.run_seed(CONFIG, 'weak', seed, max_trials=100, learning=True)
        assert learned.trials_to_balance is not None, max(learned.steps_per_trial)


def test_rate_overrides_reach_the_learner_and_bad_ones_are_refused(capsys):
    from biped_control.cli.cartpole import main
    paper = cartpole.run_seed(CONFIG, 'paper', 0, 0, True, 3000)
    # A huge exploration makes the paper rule base fail: the override is applied.
    loud = cartpole.run_seed(CONFIG, 'paper', 0, 0, True, 3000, {'sigma_scale': 30.0})
    assert paper.trials_to_balance == 0 and loud.trials_to_balance is None
    for bad in (['--rate', 'nope=1'], ['--rate', 'eta=x'], ['--rules', 'strong'],
                ['--rules', 'scaled', '--scale', '0']):
        with pytest.raises(SystemExit) as exc:
            main(bad)
        assert exc.value.code == 2
    assert "--rate 'nope=1': expected NAME=VALUE" in capsys.readouterr().err
    old_names = {k: v for k, v in CONFIG.items() if k != 'weak_ze_shift_n'}
    with pytest.raises(ValueError, match='weak_ze_shift_n'):
        cartpole.rule_base(old_names, 'weak')


def test_command_line_overrides_take_each_fields_type():
    from biped_control.study.overrides import OverrideError, parse_override
    from biped_control.gait.step_recovery import RecoveryParams
    assert parse_override(Rates, 'hidden=7', '--rate') == ('hidden', 7)
    assert parse_override(Rates, 'eta=0.5', '--rate') == ('eta', 0.5)
    assert parse_override(Rates, 'actor_gradient=perturbation', '--rate') == (
        'actor_gradient', 'perturbation')
    assert parse_override(RecoveryParams, 'adapt_timing=False', '-p') == ('adapt_timing', False)
    assert parse_override(RecoveryParams, 'adapt_timing=true', '-p') == ('adapt_timing', True)
    for cls, bad, words in ((Rates, 'hidden=2.5', 'not of type int'),
                            (RecoveryParams, 'adapt_timing=1', 'true or false'),
                            (Rates, 'eta', 'expected NAME=VALUE'),
                            (Rates, 'nope=1', 'expected NAME=VALUE'),
                            (RecoveryParams, 'limits=1', 'expected NAME=VALUE')):   # not a scalar
        with pytest.raises(OverrideError, match=words):
            parse_override(cls, bad, '--x')
    with pytest.raises(ValueError):            # what the tools catch
        parse_override(Rates, 'eta=x', '--rate')


@pytest.mark.slow
def test_learning_keeps_the_paper_rule_base_balancing():
    # Issue 5: <= 20 trials in >= 8 of 10 seeds. The test balances 20,000 steps for speed;
    # bench/RESULTS.md has the 100,000-step run of `biped_cartpole`.
    counts = [cartpole.run_seed(CONFIG, 'paper', seed, max_trials=20, learning=True,
                                success_steps=20_000).trials_to_balance for seed in range(10)]
    assert sum(c is not None and c <= 20 for c in counts) >= 8, counts


def test_a_critic_that_starts_at_zero_does_not_move_the_actor_before_a_failure():
    rates = Rates(critic_output_init=0.0)
    agent = Garic(RuleBase.from_dict(CONFIG), 4, rates, seed=3, learning=True)
    before = agent.asn.out_labels.copy()
    rng = np.random.default_rng(0)
    for _ in range(50):
        x = rng.uniform(-0.05, 0.05, 4)
        agent.step(x, x, 0.0)
    assert agent.r_hat == 0.0
    assert np.array_equal(agent.asn.out_labels, before)


def test_a_decision_period_holds_the_perturbation_and_learns_once_per_period():
    rates = Rates(decision_steps=5, critic_output_init=0.1)
    agent = Garic(RuleBase.from_dict(CONFIG), 4, rates, seed=3, learning=True)
    rng = np.random.default_rng(0)
    xs = rng.uniform(-0.05, 0.05, (11, 4))
    noise, critic = [], []
    for k, x in enumerate(xs):
        if k == 10:      # R of periods 6..10 averaged; the critic's weights of step 5
            expected = -0.5 / 5 + 0.9 * agent.aen.value(x)[0] - agent.prev['v']
        f_applied = agent.step(x, x, -0.5 if k == 7 else 0.0)
        noise.append(f_applied - agent.asn.forward(x))
        critic.append(agent.aen.b.copy())
    # Steps 0, 5 and 10 decide: a fresh perturbation each, held over the periods between.
    assert np.allclose(noise[1:5], noise[0]) and np.allclose(noise[6:10], noise[5])
    assert not np.isclose(noise[5], noise[0]) and not np.isclose(noise[10], noise[5])
    # The critic learns at decisions only, from the mean R of the periods since the last.
    changed = [k for k in range(1, 11) if not np.array_equal(critic[k], critic[k - 1])]
    assert changed == [5, 10]
    assert agent.r_hat == pytest.approx(expected, abs=1e-12)


def test_a_failure_ends_a_decision_period_at_once_and_one_period_is_the_per_step_learner():
    rates = Rates(decision_steps=50)
    agent = Garic(RuleBase.from_dict(CONFIG), 4, rates, seed=3, learning=True)
    x = np.full(4, 0.02)
    agent.step(x, x, 0.0)
    v0 = agent.prev['v']
    b_before = agent.aen.b.copy()
    agent.step(x, x, 0.0)
    assert np.array_equal(agent.aen.b, b_before)          # held: nothing learned
    assert agent.step(x, x, -1.0, failed=True) == 0.0
    assert agent.r_hat == pytest.approx(-1.0 - v0)          # a failure's R is not averaged
    assert not np.array_equal(agent.aen.b, b_before)
    per_step = [Garic(RuleBase.from_dict(CONFIG), 4, r, seed=3, learning=True)
                for r in (Rates(), Rates(decision_steps=1))]
    for k in range(30):
        xk = np.full(4, 0.01 * np.sin(k))
        a, b = (g.step(xk, xk, -float(k % 7 == 0)) for g in per_step)
        assert a == b
    with pytest.raises(ValueError, match='decision_steps'):
        Rates(decision_steps=0)
