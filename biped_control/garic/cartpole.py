"""The classic cart-pole benchmark (Barto, Sutton & Anderson 1983; Sutton's pole.c), for GARIC.

Frictionless, Euler steps of tau = 0.02 s, cart 1.0 kg, pole 0.1 kg with half-length 0.5 m,
g = 9.8 m/s^2, force clipped to +/- 10 N (continuous). Failure at |x| > 2.4 m or
|theta| > 12 deg; R = -1 on failure, 0 otherwise; balanced = 100,000 steps. After a failure the
state returns to zero (pole.c's convention) and a new trial starts; the learner keeps its weights.
A positive force pushes the cart to +x and turns the pole towards -theta.
"""

from dataclasses import dataclass
from typing import List, Optional

from biped_control.garic.asn import RuleBase
from biped_control.garic.learner import Garic, Rates
import numpy as np

G, M_CART, M_POLE, HALF_LENGTH, TAU, F_MAX = 9.8, 1.0, 0.1, 0.5, 0.02, 10.0
X_LIMIT, THETA_LIMIT = 2.4, np.radians(12.0)
BALANCED_STEPS = 100_000           # a trial this long counts as balanced
CRITIC_SCALE = np.array([1 / THETA_LIMIT, 1 / 2.0, 1 / X_LIMIT, 1 / 2.0])


def step(state: np.ndarray, force: float) -> np.ndarray:
    """Advance (x, x_dot, theta, theta_dot) by one Euler step under `force` [N]."""
    x, x_dot, th, th_dot = state
    f = float(np.clip(force, -F_MAX, F_MAX))
    total = M_CART + M_POLE
    temp = (f + M_POLE * HALF_LENGTH * th_dot**2 * np.sin(th)) / total
    th_acc = (G * np.sin(th) - np.cos(th) * temp) / (
        HALF_LENGTH * (4.0 / 3.0 - M_POLE * np.cos(th)**2 / total))
    x_acc = temp - M_POLE * HALF_LENGTH * th_acc * np.cos(th) / total
    return np.array([x + TAU * x_dot, x_dot + TAU * x_acc, th + TAU * th_dot,
                     th_dot + TAU * th_acc])


def failed(state: np.ndarray) -> bool:
    """Return whether the cart left the track or the pole fell past 12 deg."""
    return bool(abs(state[0]) > X_LIMIT or abs(state[2]) > THETA_LIMIT)


@dataclass
class Result:
    """Per seed: trials (failures) before balancing, or None if it never balanced."""

    seed: int
    trials_to_balance: Optional[int]
    steps_per_trial: List[int]


RULE_VARIANTS = ('paper', 'weak', 'scaled')


def rule_base(config: dict, variant: str) -> RuleBase:
    """Return the named variant of the configured rule base.

    'paper' as configured; 'weak': the ZE consequent's centre shifted by `weak_ze_shift_n` [N]
    (the pole stays up, the cart drifts off the track; issue 5's weakened base); 'scaled': every
    consequent scaled by `scaled_factor`.
    """
    if variant not in RULE_VARIANTS:
        raise ValueError(f'rule base must be one of {RULE_VARIANTS}, not {variant!r}')
    key = {'weak': 'weak_ze_shift_n', 'scaled': 'scaled_factor'}.get(variant)
    if key is not None and key not in config:
        # Until session 5 these were `biased_ze_shift_n` (variant 'biased') and `weak_scale`.
        raise ValueError(f"the rule-base file has no '{key}', which the '{variant}' variant needs")
    rules = RuleBase.from_dict(config)
    if variant == 'scaled':
        rules.output_labels = rules.output_labels * float(config[key])
    elif variant == 'weak':
        rules.output_labels[list(config['outputs']).index('ZE'), 0] += float(config[key])
    return rules


def run_seed(config: dict, variant: str, seed: int, max_trials: int, learning: bool = True,
             success_steps: int = BALANCED_STEPS, rates: Optional[dict] = None,
             explore: Optional[bool] = None) -> Result:
    """Run trials until one balances `success_steps` or `max_trials` failures happen.

    `rates` overrides entries of the configured rates (unknown names raise TypeError).
    `explore` switches the SAM's exploration (default: on exactly when learning). Without it
    the cart-pole starts at rest in an equilibrium of any rule base, so a frozen controller
    is only put to the test with the exploration it would learn under.
    """
    agent = Garic(rule_base(config, variant), n_critic_inputs=4,
                  rates=Rates(**{**config.get('rates', {}), **(rates or {})}), seed=seed,
                  learning=learning)
    if explore is not None:
        agent.explore = explore
    lengths = []
    for trial in range(max_trials + 1):
        state = np.zeros(4)
        agent.start_trial()
        reinforcement = 0.0
        for k in range(success_steps):
            obs = np.array([state[2], state[3], state[0], state[1]])
            force = agent.step(obs * CRITIC_SCALE, obs, reinforcement)
            state = step(state, force)
            if failed(state):
                obs = np.array([state[2], state[3], state[0], state[1]])
                agent.step(obs * CRITIC_SCALE, obs, -1.0, failed=True)
                lengths.append(k + 1)
                break
        else:
            lengths.append(success_steps)
            return Result(seed, trial, lengths)
    return Result(seed, None, lengths)
