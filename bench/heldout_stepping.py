"""The paper's held-out half-step set with and without balance recovery by stepping.

    .venv/bin/python bench/heldout_stepping.py [--seeds 20] [--deviations 10,5]
        [--threshold-m 0.03] [--nominal-timing] [--timing-readings N] [--true-com-velocity]
        [--workers N]

`paper_half_step` on the 3°/2° slope, seeds 0..N-1 (the experiment's held-out seeds), initial
joint deviations up to each `--deviations` [deg], tracking alone (the case whose falls the issue
counts), `recovery` none and stepping, run and measured as the experiment does (`cases.run`:
the ZMP error against the nominal the tracking law published, a recovery's shifted one
included). Prints falls, trials that ended astray (a joint more than `cases.ASTRAY_DEG` off its
reference at the end, no fall), the mean RMS ZMP error of the trials that did not fall and the
trials in which a foothold moved. `--nominal-timing` keeps the nominal's touchdowns
(`recovery_step_timing:=false`; by default one comes earlier where the foothold is out of
reach; `--timing-readings N` on the N-th reading of a step that calls for it, by default the
first). `--true-com-velocity` gives the recovery the simulator's true CoM velocity instead of
its estimate (`true_com_velocity.py`).
"""

import argparse
from dataclasses import dataclass
import time

from biped_control.gait import scenarios
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.study import cases
from biped_control.study.parallel import default_workers, map_ordered
import numpy as np
import true_com_velocity

SLOPE_DEG = (3.0, 2.0)
#: The title's note for `--nominal-timing`.
NOMINAL_TIMING_LABEL = ", the nominal's touchdowns"


@dataclass(frozen=True)
class Trial:
    """One held-out trial."""

    seed: int
    deviation_deg: float
    recovery: str
    threshold_m: float = RecoveryParams.step_threshold_m
    timing: bool = RecoveryParams.adapt_timing
    timing_readings: int = RecoveryParams.timing_readings
    true_velocity: bool = False


def run(trial: Trial):
    """Return (fell, astray, RMS ZMP error x, y [m], steps moved) of one trial (`cases.run`)."""
    if trial.true_velocity:
        true_com_velocity.install()
    sc = scenarios.build('paper_half_step', seed=trial.seed,
                         deviation_max_deg=trial.deviation_deg)
    recovery = (RecoveryParams(step_threshold_m=trial.threshold_m, adapt_timing=trial.timing,
                               timing_readings=trial.timing_readings)
                if trial.recovery == 'stepping' else None)
    r = cases.run('tracking', sc, SLOPE_DEG, trial.seed, None, recovery=recovery)
    return r.fell, r.astray, r.rms_zmp_m, len({s[0] for s in r.recovery_steps})


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=20)
    ap.add_argument('--deviations', default='10,5')
    ap.add_argument('--threshold-m', type=float, default=RecoveryParams.step_threshold_m,
                    help='recovery_step_threshold_m')
    ap.add_argument('--nominal-timing', action='store_true',
                    help="recovery_step_timing:=false: the nominal's touchdowns")
    ap.add_argument('--timing-readings', type=int, default=RecoveryParams.timing_readings,
                    help='an earlier touchdown on the N-th reading of a step calling for it')
    true_com_velocity.add_flag(ap)
    ap.add_argument('--workers', type=int, default=default_workers())
    args = ap.parse_args()
    if args.timing_readings < 1:
        ap.error(f'--timing-readings must be at least 1, not {args.timing_readings}')
    deviations = [float(d) for d in args.deviations.split(',')]
    rows = [(d, r) for d in deviations for r in ('none', 'stepping')]
    trials = [Trial(s, d, r, args.threshold_m, not args.nominal_timing, args.timing_readings,
                    args.true_com_velocity)
              for d, r in rows for s in range(args.seeds)]
    t0 = time.monotonic()
    out = list(map_ordered(run, trials, args.workers))
    print(f'paper_half_step, slope {SLOPE_DEG[0]:g}/{SLOPE_DEG[1]:g} deg, '
          f'seeds 0-{args.seeds - 1}, tracking alone'
          f'{NOMINAL_TIMING_LABEL if args.nominal_timing else ""}'
          f'{true_com_velocity.LABEL if args.true_com_velocity else ""}'
          f' ({time.monotonic() - t0:.0f} s, '
          f'{args.workers} workers):\n')
    print('| deviation | recovery | falls | ended astray | RMS ZMP error x / y [cm] '
          '(no fall) | trials with a moved foothold |')
    print('| --- | --- | --- | --- | --- | --- |')
    for i, (d, r) in enumerate(rows):
        part = out[i * args.seeds:(i + 1) * args.seeds]
        kept = np.array([o[2] for o in part if not o[0]]).reshape(-1, 2)
        rms = np.nanmean(kept, axis=0) * 100 if len(kept) else np.full(2, np.nan)
        print(f'| {d:g} deg | {r} | {sum(o[0] for o in part)} / {len(part)} | '
              f'{sum(o[1] for o in part)} | {rms[0]:.2f} / {rms[1]:.2f} | '
              f'{sum(o[3] > 0 for o in part)} |')


if __name__ == '__main__':
    main()
