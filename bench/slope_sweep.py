"""The 10-step walk on ground inclined in either direction, per case.

    .venv/bin/python bench/slope_sweep.py [--slopes "s,f s,f ..."] [--steps 10]
        [--cases tracking,fuzzy] [--weights report/garic_weights_posture.npz]
        [--share feasible|nominal|distributed] [--recovery none|stepping] [--workers N]

Each slope is a pair (sagittal, frontal) [deg] (positive: uphill ahead, downhill to the right,
as `slope_sagittal_deg` / `slope_frontal_deg`); the robot starts at rest in the nominal's first
posture on the slope, as in the main job. `fuzzy` and `garic` run the posture compensation
(`garic` with the weights file; learning off). `--share` is the tracking law's
`double_support_share` (for P1 and the compensator's copy of the law); `--recovery stepping`
walks with balance recovery by stepping on (nothing pushes: a moved foothold is a spurious
step). Prints, per slope and case, the RMS ZMP error of the walk [cm] and the least stability
margin [cm], or the time of a fall; with stepping, also the steps whose foothold moved.
"""

import argparse
from dataclasses import dataclass
import math
from pathlib import Path
import time
from typing import Optional

from biped_control.gait import scenarios
from biped_control.gait.step_recovery import RECOVERY_MODES, RecoveryParams
from biped_control.study import cases
from biped_control.study.parallel import default_workers, map_ordered
from biped_control.tracking.double_support_law import DEFAULT_SHARE, SHARES

#: Each direction alone, both signs, up to where the posture mode falls uphill and frontally,
#: and a few combinations.
DEFAULT_SLOPES = ('3,0 -3,0 5,0 -5,0 6,0 -6,0 7,0 0,3 0,-3 0,5 0,-5 0,6 0,-6 0,7 0,-7 0,8 '
                  '4,3 -4,-3 3,-6 -3,6')


@dataclass(frozen=True)
class Walk:
    """One walk of the sweep."""

    case: str
    slope_deg: tuple
    steps: int
    weights: Optional[str] = None
    share: str = DEFAULT_SHARE
    recovery: str = 'none'


def run(walk: Walk):
    """Return (fell at [s] or None, RMS ZMP error x, y [m], least margin [m], steps moved)."""
    sc = scenarios.build('walk', steps=walk.steps, slope_sagittal_deg=walk.slope_deg[0],
                         slope_frontal_deg=walk.slope_deg[1])
    compensator = None
    if walk.case != 'tracking':
        compensator = cases.make_compensator(
            walk.case, cases.load_rules(compensation='posture'), 0,
            Path(walk.weights) if walk.weights else None, compensation='posture')
    r = cases.run(walk.case, sc, walk.slope_deg, 0, compensator,
                  double_support_share=walk.share,
                  recovery=RecoveryParams() if walk.recovery == 'stepping' else None)
    moved = len({s[0] for s in r.recovery_steps}) if walk.recovery == 'stepping' else None
    return r.fell_at_s, r.rms_zmp_m, r.min_margin_m, moved


def cell(out) -> str:
    """Return a table cell: 'falls at t s' or 'x / y (margin)' [cm], and the steps moved."""
    fell, rms, margin, moved = out
    text = (f'falls at {fell:.2f} s' if fell is not None
            else f'{100 * rms[0]:.2f} / {100 * rms[1]:.2f} ({100 * margin:.2f})')
    return text if moved is None else f'{text}, {moved} moved'


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--slopes', default=DEFAULT_SLOPES,
                    help='space-separated sagittal,frontal pairs [deg]')
    ap.add_argument('--steps', type=int, default=10)
    ap.add_argument('--cases', default='tracking,fuzzy')
    ap.add_argument('--weights', help="trained GARIC's weights: adds the case 'garic'")
    ap.add_argument('--share', default=DEFAULT_SHARE, choices=SHARES,
                    help="the tracking law's double_support_share")
    ap.add_argument('--recovery', default='none', choices=RECOVERY_MODES,
                    help='balance recovery (stepping: spurious steps are counted)')
    ap.add_argument('--workers', type=int, default=default_workers())
    args = ap.parse_args()
    try:
        slopes = [tuple(float(v) for v in pair.split(',')) for pair in args.slopes.split()]
    except ValueError:
        slopes = []
    if not slopes or any(len(s) != 2 or not all(map(math.isfinite, s)) for s in slopes):
        ap.error(f'--slopes takes sagittal,frontal pairs [deg], e.g. "3,0 0,5", '
                 f'not {args.slopes!r}')
    if args.steps < 1:
        ap.error('--steps must be at least 1')
    names = list(dict.fromkeys(args.cases.split(',') + (['garic'] if args.weights else [])))
    unknown = sorted(set(names) - set(cases.CASES))
    if unknown:
        ap.error(f'unknown case(s) {unknown}: expected some of {cases.CASES}')
    if 'garic' in names and not (args.weights and Path(args.weights).is_file()):
        ap.error(f"case 'garic' needs --weights, an existing file (not {args.weights!r})")
    walks = [Walk(c, s, args.steps, args.weights if c == 'garic' else None, args.share,
                  args.recovery) for s in slopes for c in names]
    t0 = time.monotonic()
    out = list(map_ordered(run, walks, args.workers))
    print(f'{args.steps}-step walks, compensators in posture mode, double_support_share '
          f'{args.share}, recovery {args.recovery} ({time.monotonic() - t0:.0f} s, '
          f'{args.workers} workers); '
          'RMS ZMP error x / y [cm] '
          f'(least margin [cm]):\n')
    print('| sagittal / frontal [deg] | ' + ' | '.join(names) + ' |')
    print('| --- |' + ' --- |' * len(names))
    for i, s in enumerate(slopes):
        row = out[i * len(names):(i + 1) * len(names)]
        print(f'| {s[0]:g} / {s[1]:g} | ' + ' | '.join(cell(o) for o in row) + ' |')


if __name__ == '__main__':
    main()
