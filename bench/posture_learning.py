"""Does training change the posture compensator? Fuzzy (untrained) against trained GARIC.

    .venv/bin/python bench/posture_learning.py [--trials 20] [--rules FILE]
        [--reinforcement failure|continuous] [--seeds 5] [--out DIR]

Trains `biped_train`'s way (paper_half_step on the 3/2 deg slope, |dq| <= 10 deg, seeds from
1000) into DIR (default: a temporary folder), then runs the rule base untrained and the trained
weights (learning off) on the 10-step slope walk, the slope-only half-step and held-out seeds
0..N-1 of the paper's set, and prints a Markdown table with the change.
"""

import argparse
from pathlib import Path
import tempfile

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.study import cases as study
from biped_control.study import training
import numpy as np

SLOPE = (3.0, 2.0)


def evaluate(c, seeds: int):
    """Return {run: (RMS x, RMS y, falls)} of one compensator (None: tracking)."""
    out = {}
    runs = [('walk_slope', scenarios.build('walk', slope_sagittal_deg=SLOPE[0],
                                           slope_frontal_deg=SLOPE[1])),
            ('half_step_no_deviation', scenarios.build(
                'paper_half_step', slope_sagittal_deg=SLOPE[0], slope_frontal_deg=SLOPE[1]))]
    runs += [(f'seed{k}', scenarios.build('paper_half_step', seed=k, deviation_max_deg=10.0,
                                          slope_sagittal_deg=SLOPE[0],
                                          slope_frontal_deg=SLOPE[1])) for k in range(seeds)]
    for name, sc in runs:
        res = study.run('fuzzy' if c else 'tracking', sc, SLOPE, 0, c)
        out[name] = (*res.rms_zmp_m, res.fell)
    return out


def main() -> None:
    """Train, evaluate and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--trials', type=int, default=20)
    ap.add_argument('--rules', type=Path, default=None)
    ap.add_argument('--reinforcement', choices=comp.REINFORCEMENTS, default='failure')
    ap.add_argument('--seeds', type=int, default=5)
    ap.add_argument('--out', type=Path, default=None)
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix='posture_learning_'))
    params = comp.CompensatorParams(reinforcement=args.reinforcement)
    weights = out / 'garic_weights.npz'
    rows = training.train(args.trials, weights, out, fresh=True, rules=args.rules,
                          params=params, progress=lambda _m: None)
    rules = study.load_rules(args.rules)
    fuzzy = study.make_compensator('fuzzy', rules, 0)
    trained = study.make_compensator('garic', rules, 0, weights)
    results = {'tracking': evaluate(None, args.seeds), 'fuzzy': evaluate(fuzzy, args.seeds),
               'garic': evaluate(trained, args.seeds)}
    print(f'training: {len(rows)} trials into {out}; first / last trial RMS x '
          f"{100 * float(rows[0]['rms_zmp_x_m']):.2f} / {100 * float(rows[-1]['rms_zmp_x_m']):.2f}"
          ' cm')
    print('| run | tracking x / y [cm] | fuzzy x / y | trained x / y | trained / fuzzy x, y |')
    print('| --- | --- | --- | --- | --- |')
    for name in results['tracking']:
        cells = []
        for case in ('tracking', 'fuzzy', 'garic'):
            x, y, fell = results[case][name]
            cells.append(f'{100 * x:.2f} / {100 * y:.2f}' + (' (fell)' if fell else ''))
        f, g = np.array(results['fuzzy'][name][:2]), np.array(results['garic'][name][:2])
        ratio = g / f
        print(f'| {name} | ' + ' | '.join(cells) + f' | {ratio[0]:.2f}, {ratio[1]:.2f} |',
              flush=True)


if __name__ == '__main__':
    main()
