"""GARIC on the cart-pole: trial lengths with learning against the same controller frozen.

    .venv/bin/python bench/cartpole_learning.py [--rules weak] [--seeds 10] [--first-seed 0]
        [--max-trials 100] [--jobs 2] [--out docs/cartpole_learning]

Issue 5's check: a weakened rule base fails without learning, and learning balances it
(100,000 steps) within 100 trials. Per seed this runs `cartpole.run_seed` twice, learning and
frozen with the same exploration (the fair baseline: at rest the cart-pole is an equilibrium of
any rule base), and writes OUT.csv (seed, mode, trial, steps) and OUT.png (steps per trial, log
scale, one line per seed), then prints the trials each seed needed.
"""

import argparse
import csv
from multiprocessing import Pool
from pathlib import Path
from typing import List, Tuple

from biped_control.garic import cartpole
from biped_sim.model.description import config_path
import yaml

MODES = ('learning', 'frozen')


def _run(job: Tuple[dict, str, int, int, str]) -> Tuple[int, str, List[int], object]:
    config, rules, seed, max_trials, mode = job
    res = cartpole.run_seed(config, rules, seed, max_trials, learning=mode == 'learning',
                            explore=True)
    return seed, mode, res.steps_per_trial, res.trials_to_balance


def main() -> None:
    """Run both modes for every seed, write the CSV and the figure, print the counts."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--rules', choices=cartpole.RULE_VARIANTS, default='weak')
    ap.add_argument('--seeds', type=int, default=10)
    ap.add_argument('--first-seed', type=int, default=0)
    ap.add_argument('--max-trials', type=int, default=100)
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--out', type=Path, default=Path('docs/cartpole_learning'))
    args = ap.parse_args()
    with open(config_path('garic_cartpole.yaml'), encoding='utf-8') as f:
        config = yaml.safe_load(f)
    jobs = [(config, args.rules, seed, args.max_trials, mode)
            for seed in range(args.first_seed, args.first_seed + args.seeds) for mode in MODES]
    with Pool(max(1, args.jobs)) as pool:
        results = sorted(pool.map(_run, jobs))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix('.csv'), 'w', newline='', encoding='utf-8') as f:
        writer = csv.writer(f)
        writer.writerow(['seed', 'mode', 'trial', 'steps'])
        for seed, mode, lengths, _ in results:
            writer.writerows([seed, mode, k, n] for k, n in enumerate(lengths))
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, mode in zip(axes, MODES):
        rows = [r for r in results if r[1] == mode]
        for seed, _, lengths, _ in rows:
            ax.plot(range(len(lengths)), lengths, lw=1, label=f'seed {seed}')
        balanced = sum(r[3] is not None for r in rows)
        ax.set_title(f'{args.rules} rule base, {mode}: {balanced} of {len(rows)} balanced')
        ax.set_xlabel('trial')
        ax.set_yscale('log')
        ax.axhline(cartpole.BALANCED_STEPS, color='k', ls=':', lw=1)
    axes[0].set_ylabel(f'steps before failure ({cartpole.BALANCED_STEPS:,} = balanced)')
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(args.out.with_suffix('.png'), dpi=110)
    for seed, mode, lengths, trials in results:
        outcome = (f'balanced after {trials} failed trials' if trials is not None
                   else f'not balanced (longest {max(lengths)} steps)')
        print(f'seed {seed} {mode}: {outcome}')
    print(f'wrote {args.out.with_suffix(".csv")} and {args.out.with_suffix(".png")}')


if __name__ == '__main__':
    main()
