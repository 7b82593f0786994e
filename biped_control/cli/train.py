"""``biped_train``: train GARIC on repeated trials, with a learning curve, resumable.

Usage: ``biped_train [--trials N] [--weights FILE] [--out DIR] [--fresh] [--scenario S]
[--deviation-max-deg D] [--slope SAG FRONT] [--seed-base B] [--rules FILE]
[--compensation posture|additive] [--reinforcement failure|continuous]``.
Each trial is a `paper_half_step` (default) on the 3/2 deg slope, with initial deviations
uniform in +/- D deg (default 10, the paper's) drawn from seed B + k (held-out evaluation seeds
start at 0; B defaults to 1000), run in-process in lockstep: a `paper_half_step` trial is the
half-step from the deviation on, resumed from one shared walk-in, a `walk` the whole walk
(`biped_control.study.training`); the learner keeps its weights. After every trial the weights
are saved (atomically) and a row is appended to DIR/learning_curve.csv; a rerun continues from
both unless --fresh. DIR/learning_curve.png plots the curve.
"""

import argparse
from pathlib import Path
import sys
from typing import List, Optional

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.garic import weights as garic_weights
from biped_control.study.training import CurveError, train


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of ``biped_train``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--trials', type=int, default=40)
    ap.add_argument('--weights', type=Path, default=Path('garic_weights.npz'))
    ap.add_argument('--out', type=Path, default=Path('training'))
    ap.add_argument('--fresh', action='store_true', help='ignore earlier weights and curve')
    ap.add_argument('--scenario', choices=scenarios.SCENARIOS, default='paper_half_step')
    ap.add_argument('--deviation-max-deg', type=float, default=10.0,
                    help='initial joint deviations, uniform in +/- this [deg]')
    ap.add_argument('--slope', type=float, nargs=2, default=(3.0, 2.0),
                    metavar=('SAGITTAL_DEG', 'FRONTAL_DEG'))
    ap.add_argument('--seed-base', type=int, default=1000)
    ap.add_argument('--rules', type=Path, default=None)
    ap.add_argument('--compensation', choices=comp.COMPENSATIONS, default='posture')
    ap.add_argument('--reinforcement', choices=comp.REINFORCEMENTS, default='failure')
    args = ap.parse_args(argv)
    if args.trials < 0 or not 0.0 <= args.deviation_max_deg <= 10.0:
        ap.error('--trials must be >= 0 and --deviation-max-deg in [0, 10]')
    try:
        train(args.trials, args.weights, args.out, args.fresh, args.scenario,
              args.deviation_max_deg, tuple(args.slope), args.seed_base, args.rules,
              params=comp.CompensatorParams(compensation=args.compensation,
                                            reinforcement=args.reinforcement))
    except (garic_weights.WeightsError, CurveError) as err:
        print(f'biped_train: {err}', file=sys.stderr)
        return 2
    print(f'weights: {args.weights}; learning curve: {args.out / "learning_curve.csv"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
