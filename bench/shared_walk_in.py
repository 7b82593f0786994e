"""Time the held-out set of one case fresh (one walk-in per seed) and from one shared walk-in.

    .venv/bin/python bench/shared_walk_in.py [--case fuzzy] [--seeds 20]

Both runs in this process, one after the other, with the main job's scenarios and compensator
(posture mode; no bags); prints the wall times and whether every result agrees bit for bit.
"""

import argparse
import time

from biped_control.gait import scenarios
from biped_control.study import cases
from biped_control.study.experiment import Settings
from biped_control.study.jobs import EVAL_COMPENSATOR_SEED
from biped_control.study.shared_walk_in import run_seeds
import numpy as np


def main() -> None:
    """Run the comparison and print it."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--case', default='fuzzy', choices=('tracking', 'fuzzy'))
    ap.add_argument('--seeds', type=int, default=20)
    args = ap.parse_args()
    study = Settings()                   # the main job's held-out set
    slope = tuple(study.slope_deg)
    scs = [scenarios.build('paper_half_step', seed=k, deviation_max_deg=study.deviation_max_deg,
                           slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1])
           for k in range(args.seeds)]
    rules = cases.load_rules()

    def compensator():
        return cases.make_compensator(args.case, rules, EVAL_COMPENSATOR_SEED)

    t0 = time.perf_counter()
    fresh = [cases.run(args.case, sc, slope, k, compensator()) for k, sc in enumerate(scs)]
    t1 = time.perf_counter()
    shared = run_seeds(args.case, scs, slope, list(range(args.seeds)), compensator())
    t2 = time.perf_counter()
    same = all(np.array_equal(a.zmp_error_m, b.zmp_error_m, equal_nan=True)
               and np.array_equal(a.learning, b.learning, equal_nan=True)
               and a.fell_at_s == b.fell_at_s for a, b in zip(fresh, shared))
    print(f'{args.case}, {args.seeds} held-out half-steps: fresh {t1 - t0:.1f} s, shared walk-in '
          f'{t2 - t1:.1f} s ({(t1 - t0) / (t2 - t1):.2f}x); bit for bit the same: {same}; '
          f'falls {sum(r.fell for r in shared)}')


if __name__ == '__main__':
    main()
