"""Does training change the posture compensator? Fuzzy (untrained) against trained GARIC.

    .venv/bin/python bench/posture_learning.py [--trials 20] [--rules FILE]
        [--reinforcement failure|continuous] [--zmp-error-limit-m L] [--rate NAME=VALUE ...]
        [--seeds 20] [--out DIR]

Trains `biped_train`'s way (paper_half_step on the 3/2 deg slope, |dq| <= 10 deg, seeds from
1000, each half-step resumed from one walk-in) into DIR (default: a temporary folder), then
runs the rule base untrained and the trained weights (learning off) on the 10-step slope walk
and the held-out seeds 0..N-1 of the paper's set (shared walk-ins, as the main job), and
prints a Markdown table. `--rate` overrides one of the file's rates (`learner.Rates`, e.g.
`decision_steps=50`); `--zmp-error-limit-m` the ZMP error beyond which R is a failure (the
node's `zmp_error_limit_m`; it also scales the critic's ZMP inputs, and changes nothing with
learning off).
"""

import argparse
import copy
from pathlib import Path
import tempfile

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.garic.learner import Rates
from biped_control.study import cases as study
from biped_control.study import training
from biped_control.study.experiment import Settings
from biped_control.study.overrides import parse_override
from biped_control.study.shared_walk_in import run_seeds
import numpy as np
import yaml

SETTINGS = Settings()
SLOPE = tuple(SETTINGS.slope_deg)


def evaluate(c, seeds: int):
    """Return {run: (RMS x, RMS y, falls)} of one compensator (None: tracking)."""
    case = 'fuzzy' if c else 'tracking'
    on_slope = {'slope_sagittal_deg': SLOPE[0], 'slope_frontal_deg': SLOPE[1]}
    walk = study.run(case, scenarios.build('walk', **on_slope), SLOPE, 0, c)
    scs = [scenarios.build('paper_half_step', seed=k,
                           deviation_max_deg=SETTINGS.deviation_max_deg, **on_slope)
           for k in range(seeds)]
    held = run_seeds(case, scs, SLOPE, list(range(seeds)), c)
    rms = np.array([r.rms_zmp_m for r in held])
    return {'walk_slope': (*walk.rms_zmp_m, int(walk.fell)),
            f'held-out 0-{seeds - 1} (mean)': (*rms.mean(axis=0), sum(r.fell for r in held))}


def rules_file(args, out: Path) -> Path:
    """Write the rule base to train (the file's, with --rate) into `out`."""
    config = copy.deepcopy(study.load_rules(args.rules, 'posture'))
    try:
        config.setdefault('rates', {}).update(
            parse_override(Rates, item, '--rate') for item in args.rate)
    except ValueError as err:
        raise SystemExit(str(err)) from None
    path = out / 'rules.yaml'
    path.write_text(yaml.safe_dump(config, sort_keys=False), encoding='utf-8')
    return path


def main() -> None:
    """Train, evaluate and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--trials', type=int, default=20)
    ap.add_argument('--rules', type=Path, default=None)
    ap.add_argument('--reinforcement', choices=comp.REINFORCEMENTS, default='failure')
    ap.add_argument('--zmp-error-limit-m', type=float,
                    default=comp.CompensatorParams().zmp_error_limit_m)
    ap.add_argument('--rate', action='append', default=[], metavar='NAME=VALUE')
    ap.add_argument('--seeds', type=int, default=20)
    ap.add_argument('--out', type=Path, default=None)
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix='posture_learning_'))
    out.mkdir(parents=True, exist_ok=True)
    path = rules_file(args, out)
    params = comp.CompensatorParams(reinforcement=args.reinforcement,
                                    zmp_error_limit_m=args.zmp_error_limit_m)
    weights = out / 'garic_weights.npz'
    rows = training.train(args.trials, weights, out, fresh=True, rules=path, params=params,
                          progress=lambda _m: None)
    rules = study.load_rules(path)
    fuzzy = study.make_compensator('fuzzy', rules, 0)
    trained = study.make_compensator('garic', rules, 0, weights)
    results = {'tracking': evaluate(None, args.seeds), 'fuzzy': evaluate(fuzzy, args.seeds),
               'garic': evaluate(trained, args.seeds)}
    curve = ' '.join(f"{100 * float(r['rms_zmp_x_m']):.1f}" for r in rows)
    print(f'training: {len(rows)} trials into {out}; RMS x per trial [cm]: {curve}')
    print('| run | tracking x / y [cm] (falls) | fuzzy | trained | trained / fuzzy x, y |')
    print('| --- | --- | --- | --- | --- |')
    for name in results['tracking']:
        cells = [f'{100 * x:.2f} / {100 * y:.2f} ({falls})'
                 for x, y, falls in (results[c][name] for c in ('tracking', 'fuzzy', 'garic'))]
        ratio = np.array(results['garic'][name][:2]) / np.array(results['fuzzy'][name][:2])
        print(f'| {name} | ' + ' | '.join(cells) + f' | {ratio[0]:.2f}, {ratio[1]:.2f} |',
              flush=True)


if __name__ == '__main__':
    main()
