"""How much better than the untrained rule base can any retuning of it be? A direct search.

    .venv/bin/python bench/rule_base_search.py [--seeds 20] [--workers 2]
        [--out-scales 0.75 1 1.25] [--dm-spreads 0.5 1 2] [--rate-spreads 0.5 1 2]
        [--slope-walk]

GARIC's learning moves the labels of the posture compensator's rule base (config/
garic_posture.yaml). This bench asks what the best such move could give, without GARIC: it
evaluates the fuzzy compensator (learning off) over a grid of rule bases — every consequent
label scaled by `out`, the ZMP-moment input's labels (centres and spreads) by `dm`, the rate
input's by `rate` — on the training seeds (`paper_half_step`, 3/2 deg, |dq| <= 10 deg, seeds
1000 on, as `biped_train` uses), picks the best mean RMS ZMP error there, and runs it on the
held-out seeds 0.. of the main job. If the best rule base of the grid is not 15 % better on
the held-out set, a learner that tunes those labels has no 15 % to find in that family.
`--slope-walk` evaluates every base of the grid on the main job's 10-step walk on the 3/2 deg
slope instead (one deterministic walk: no training or held-out seeds) and prints each one's
ratio to the file's.
"""

import argparse
import copy
import itertools

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.study import cases as study
from biped_control.study import parallel
from biped_control.study.experiment import Settings
from biped_control.study.shared_walk_in import run_seeds
import numpy as np


def scaled_rules(out: float, dm: float, rate: float) -> dict:
    """Return the posture rule base with its labels scaled (None: an open side stays open)."""
    config = copy.deepcopy(study.load_rules(None, 'posture'))
    for variable, factor in zip(config['inputs'], (dm, rate)):
        for label in variable['labels'].values():
            label[:] = [None if v is None else v * factor for v in label]
    for label in config['outputs'].values():
        label[:] = [v * out for v in label]
    return config


def evaluate(job) -> tuple:
    """Return (mean RMS x, mean RMS y, falls) of one rule base over one set of seeds."""
    (out, dm, rate), seeds = job
    s = Settings()
    slope = tuple(s.slope_deg)
    c = comp.from_config(scaled_rules(out, dm, rate),
                         comp.CompensatorParams(compensation='posture'), seed=0, learning=False)
    if seeds == 'walk':
        sc = scenarios.build('walk', steps=s.walk_steps, slope_sagittal_deg=slope[0],
                             slope_frontal_deg=slope[1])
        r = study.run('fuzzy', sc, slope, 0, c)
        return float(r.rms_zmp_m[0]), float(r.rms_zmp_m[1]), int(r.fell)
    # The training and the held-out seeds share one deviation bound (both 10 deg).
    assert s.train_deviation_max_deg == s.deviation_max_deg
    scs = [scenarios.build('paper_half_step', seed=k, deviation_max_deg=s.deviation_max_deg,
                           slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1])
           for k in seeds]
    res = run_seeds('fuzzy', scs, slope, list(seeds), c)
    rms = np.array([r.rms_zmp_m for r in res])
    return float(np.mean(rms[:, 0])), float(np.mean(rms[:, 1])), sum(r.fell for r in res)


def cell(result) -> str:
    """Format one evaluation (cm)."""
    x, y, falls = result
    if not np.isfinite(x):
        return f'a trial falls before its window ({falls} falls)'
    return f'{100 * x:.2f} / {100 * y:.2f} ({falls} falls)'


def main() -> None:
    """Search the grid on the training seeds, then run the best and the file on held-out."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=20)
    ap.add_argument('--workers', type=int, default=parallel.default_workers())
    ap.add_argument('--out-scales', type=float, nargs='+', default=[0.75, 1.0, 1.25])
    ap.add_argument('--dm-spreads', type=float, nargs='+', default=[0.5, 1.0, 2.0])
    ap.add_argument('--rate-spreads', type=float, nargs='+', default=[0.5, 1.0, 2.0])
    ap.add_argument('--slope-walk', action='store_true',
                    help='evaluate on the 10-step walk on the 3/2 deg slope')
    args = ap.parse_args()
    if args.slope_walk:
        slope_walk(args)
        return
    train = tuple(range(1000, 1000 + args.seeds))
    held_out = tuple(range(args.seeds))
    grid = list(itertools.product(args.out_scales, args.dm_spreads, args.rate_spreads))
    results = list(parallel.map_ordered(evaluate, [(g, train) for g in grid], args.workers))
    print('| out x | dm labels x | rate labels x | training seeds: RMS x / y [cm] (falls) |')
    print('| --- | --- | --- | --- |')
    for g, r in zip(grid, results):
        print(f'| {g[0]:g} | {g[1]:g} | {g[2]:g} | {cell(r)} |')

    def score(r):
        return r[0] + r[1] if np.isfinite(r[0]) else np.inf
    best = grid[int(np.argmin([score(r) for r in results]))]
    file_rules = (1.0, 1.0, 1.0)
    pair = list(parallel.map_ordered(evaluate, [(file_rules, held_out), (best, held_out)],
                                     args.workers))
    print(f'\nheld-out seeds 0-{args.seeds - 1}: the file {cell(pair[0])}; the best on the '
          f'training seeds (out x {best[0]:g}, dm x {best[1]:g}, rate x {best[2]:g}) '
          f'{cell(pair[1])}; ratio x {pair[1][0] / pair[0][0]:.3f}, '
          f'y {pair[1][1] / pair[0][1]:.3f}')


def slope_walk(args) -> None:
    """Print every base of the grid on the slope walk, with its ratio to the file's."""
    grid = list(itertools.product(args.out_scales, args.dm_spreads, args.rate_spreads))
    if (1.0, 1.0, 1.0) not in grid:
        grid.append((1.0, 1.0, 1.0))
    results = list(parallel.map_ordered(evaluate, [(g, 'walk') for g in grid], args.workers))
    ref = results[grid.index((1.0, 1.0, 1.0))]
    print('| out x | dm labels x | rate labels x | 10-step 3/2 deg walk: RMS x / y [cm] | '
          '/ the file |')
    print('| --- | --- | --- | --- | --- |')
    for g, r in zip(grid, results):
        walk = f'{100 * r[0]:.2f} / {100 * r[1]:.2f}' + (' (fell)' if r[2] else '')
        print(f'| {g[0]:g} | {g[1]:g} | {g[2]:g} | {walk} | '
              f'{r[0] / ref[0]:.2f} / {r[1] / ref[1]:.2f} |')


if __name__ == '__main__':
    main()
