"""``biped_experiment``: the paper's study end to end, headless (the main job).

Usage: ``biped_experiment [--quick] [--report DIR] [--video] [--retrain] [--seeds N]
[--train-trials N] [--deviation-max-deg D] [--workers N] [--ray [ADDRESS]]``. Prints progress
and where the report is. The trials run in N worker processes (default: one per core), or on
a Ray cluster with ``--ray`` (the optional ``ray`` package; an instance of its own on this
machine, or ``--ray auto`` / ``--ray HOST:PORT`` to join one whose workers see DIR under
the same path); the results do not depend on where they run.
"""

import argparse
from contextlib import nullcontext
from pathlib import Path
import sys
import time
from typing import List, Optional

from biped_control.garic.weights import WeightsError
from biped_control.study.experiment import Experiment, Settings
from biped_control.study.parallel import default_workers
from biped_control.study.ray_pool import LOCAL_RAY, ray_pool, RayPoolError


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of ``biped_experiment``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='a smoke run of about two minutes')
    ap.add_argument('--report', type=Path, default=Path('report'))
    ap.add_argument('--video', action='store_true', help='also render the slope walk as GIF')
    ap.add_argument('--retrain', action='store_true',
                    help='train even if REPORT/garic_weights.npz exists')
    ap.add_argument('--seeds', type=int, help='held-out seeds per case')
    ap.add_argument('--train-trials', type=int)
    ap.add_argument('--deviation-max-deg', type=float)
    ap.add_argument('--workers', type=int, default=default_workers(),
                    help='worker processes for the trials (default: the number of cores)')
    ap.add_argument('--ray', nargs='?', const=LOCAL_RAY, metavar='ADDRESS',
                    help='run the trials on Ray: alone, an instance of its own with --workers '
                         "CPUs; 'auto' or HOST:PORT joins a running cluster")
    args = ap.parse_args(argv)
    s = Settings.quick() if args.quick else Settings()
    s.retrain = args.retrain
    if args.seeds is not None:
        s.eval_seeds = args.seeds
    if args.train_trials is not None:
        s.train_trials = args.train_trials
    if args.deviation_max_deg is not None:
        s.deviation_max_deg = args.deviation_max_deg
    if s.eval_seeds < 1 or s.train_trials < 1 or not 0.0 <= s.deviation_max_deg <= 10.0:
        ap.error('--seeds and --train-trials must be >= 1, --deviation-max-deg in [0, 10]')
    if args.workers < 1:
        ap.error('--workers must be >= 1')
    t0 = time.monotonic()
    video = args.report / 'walk_slope.gif' if args.video else None
    try:
        with ray_pool(args.ray, args.workers) if args.ray else nullcontext() as pool:
            # Flushed: a log redirected to a file shows the progress as it comes.
            # Absolute: a Ray worker's working directory is not this one.
            outcome = Experiment(args.report.resolve(), s,
                                 progress=lambda line: print(line, flush=True),
                                 workers=args.workers, video=video, executor=pool).execute()
    except (WeightsError, RayPoolError) as err:
        print(f'biped_experiment: {err}', file=sys.stderr)
        return 2
    print((args.report / 'summary.md').read_text(encoding='utf-8'))
    print(f'report: {args.report.resolve()} ({len(outcome.figures)} figures, '
          f"{len(outcome.bags)} bags, {f'Ray at {args.ray}' if args.ray else args.workers} "
          f'workers, {time.monotonic() - t0:.0f} s)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
