"""Cart-pole: does GARIC's estimate sign(dv/dF) carry the direction the ASN should move.

    .venv/bin/python bench/garic_sign_estimate.py [--trials 60] [--seed 0]

The ASN's update is eta r_hat s sign(dv/dF) dF/dp. r_hat(t+1) s(t) alone already says whether
the SAM's perturbation at t was good (REINFORCE-like); the sign factor, estimated from the last
two steps as sign((v(t) - v(t-1)) / (F(t) - F(t-1))), is meant to add the direction of dv/dF.
This records, for every learning step of `--trials` trials on the cart-pole, how often the sign
estimate agrees with sign(r_hat s), and the mean of r_hat s with and without it.
"""

import argparse

from biped_control.garic import cartpole as cp
from biped_control.garic.learner import Garic, Rates
from biped_sim.model.description import config_path
import numpy as np
import yaml


def sign_statistics(variant: str, scale: float, trials: int, seed: int) -> str:
    """Run `trials` learning trials; return one line of statistics."""
    with open(config_path('garic_cartpole.yaml'), encoding='utf-8') as f:
        config = yaml.safe_load(f)
    config['scaled_factor'] = scale
    agent = Garic(cp.rule_base(config, variant), 4, Rates(**config['rates']), seed=seed)
    samples = []
    critic_learn = agent.aen.learn

    def recording_learn(r_hat, *args):
        # Called once per learning step, before the ASN's update, with the step's r_hat.
        samples.append((r_hat * agent.prev['s'][0], agent.prev['dv_df_sign'][0]))
        return critic_learn(r_hat, *args)

    agent.aen.learn = recording_learn
    steps = []
    for _ in range(trials):
        state = np.zeros(4)
        agent.start_trial()
        for k in range(5000):
            obs = np.array([state[2], state[3], state[0], state[1]])
            state = cp.step(state, agent.step(obs * cp.CRITIC_SCALE, obs, 0.0))
            if cp.failed(state):
                obs = np.array([state[2], state[3], state[0], state[1]])
                agent.step(obs * cp.CRITIC_SCALE, obs, -1.0, failed=True)
                break
        steps.append(k + 1)
    rs, sign = np.array(samples).T if samples else (np.zeros(1), np.zeros(1))
    moved = (sign != 0) & (rs != 0)
    agree = np.mean(np.sign(rs[moved]) == sign[moved]) if moved.any() else float('nan')
    name = f'{variant} x{scale:g}' if variant == 'scaled' else variant
    return (f'{name}: {len(rs)} learning steps in {trials} trials (mean {np.mean(steps):.0f} '
            f'steps), r_hat s non-zero in {100 * np.mean(rs != 0):.0f} %; sign(dv/dF) agrees '
            f'with sign(r_hat s) in {100 * agree:.0f} % of them; mean r_hat s {rs.mean():+.5f}, '
            f'mean r_hat s sign(dv/dF) {(rs * sign).mean():+.5f}, mean |r_hat s| '
            f'{np.abs(rs).mean():.5f}')


def main() -> None:
    """Print one line per rule base."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--trials', type=int, default=60)
    ap.add_argument('--seed', type=int, default=0)
    args = ap.parse_args()
    for variant, scale in (('paper', 1.0), ('scaled', 0.1), ('scaled', 0.5), ('weak', 1.0)):
        print(sign_statistics(variant, scale, args.trials, args.seed), flush=True)


if __name__ == '__main__':
    main()
