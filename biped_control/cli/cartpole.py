"""``biped_cartpole``: GARIC on the cart-pole, trials needed to balance per seed.

Usage: ``biped_cartpole [--seeds N] [--first-seed K] [--max-trials M] [--rules paper|weak|scaled]
[--scale X] [--no-learning [--explore]] [--success-steps S] [--rate NAME=VALUE ...]
[--config FILE]``. Prints one line
per seed, then a JSON line with the per-seed trial counts (null where a seed never balanced).
"""

import argparse
import json
from pathlib import Path
import sys
from typing import List, Optional

from biped_control.garic.cartpole import BALANCED_STEPS, rule_base, RULE_VARIANTS, run_seed
from biped_control.garic.learner import Rates
from biped_control.study.overrides import parse_override
from biped_sim.model.description import config_path
import yaml


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of ``biped_cartpole``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=10)
    ap.add_argument('--first-seed', type=int, default=0,
                    help='seeds K .. K+N-1 (e.g. 10 for seeds held out from a sweep on 0-9)')
    ap.add_argument('--max-trials', type=int, default=100)
    ap.add_argument('--rules', choices=RULE_VARIANTS, default='paper')
    ap.add_argument('--no-learning', action='store_true')
    ap.add_argument('--explore', action='store_true',
                    help="with --no-learning: keep the SAM's exploration (the same stochastic "
                    'controller, frozen); without it the frozen controller is deterministic')
    ap.add_argument('--scale', type=float, default=None,
                    help="the scaled variant's consequent factor (default: scaled_factor of the "
                    'config)')
    ap.add_argument('--success-steps', type=int, default=BALANCED_STEPS)
    ap.add_argument('--rate', action='append', default=[], metavar='NAME=VALUE',
                    help='override one of the configured rates (e.g. eta=0.1); repeatable')
    ap.add_argument('--config', type=Path, default=config_path('garic_cartpole.yaml'))
    args = ap.parse_args(argv)
    try:
        rates = dict(parse_override(Rates, item, '--rate') for item in args.rate)
    except ValueError as err:
        ap.error(str(err))
    if not args.config.is_file():
        ap.error(f'no rule-base file {args.config} (installed under share/biped_garic/config)')
    config = yaml.safe_load(args.config.read_text(encoding='utf-8'))
    if args.scale is not None:
        if not 0.0 < args.scale <= 1.0:
            ap.error(f'--scale {args.scale}: expected a factor in (0, 1]')
        config['scaled_factor'] = args.scale
    try:
        rule_base(config, args.rules)
    except KeyError as exc:
        ap.error(f'{args.config}: not a rule-base file, it has no entry {exc}')
    except (TypeError, ValueError) as exc:
        ap.error(f'{args.config}: {exc}')
    counts = {}
    if args.first_seed < 0:
        ap.error(f'--first-seed {args.first_seed}: expected a seed >= 0')
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        res = run_seed(config, args.rules, seed, args.max_trials, not args.no_learning,
                       args.success_steps, rates, True if args.explore else None)
        counts[seed] = res.trials_to_balance
        outcome = (f'balanced after {res.trials_to_balance} failed trials'
                   if res.trials_to_balance is not None
                   else f'not balanced in {args.max_trials + 1} trials')
        print(f'seed {seed}: {outcome} (longest trial {max(res.steps_per_trial)} steps)',
              flush=True)
    print(json.dumps({'rules': args.rules, 'learning': not args.no_learning,
                      'explore': args.explore or not args.no_learning, 'rates': rates,
                      'trials_to_balance': counts}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
