"""The held-out half-steps walked to the end: do trials that stand at the window's end fall later.

    .venv/bin/python bench/heldout_full_walk.py [--seeds 20] [--deviations 10,5]
        [--cases tracking,fuzzy] [--modes posture] [--recovery none,stepping]
        [--no-anti-windup] [--nominal-timing] [--timing-readings N] [--workers N]

The paper evaluates one half-step (`paper_half_step`'s window, 0.75 s from the third liftoff),
and so does the main job. The half-step is the third step of a 5-step walk; here each held-out
trial (3°/2° slope, seeds 0..N-1, initial joint deviations up to each `--deviations` [deg])
goes on through the walk's last two steps, its stop in double support and 1 s of standing
(`cases.run` with `duration_s`), for each case (`fuzzy` and `garic` need a compensation mode;
`garic` also `--weights`) and `recovery` setting. Per row: falls within the window (what the
main job counts), falls by the end, trials that ended the window astray (a joint more than
`cases.ASTRAY_DEG` from the nominal, no fall in the window) and trials that end the run
standing with every joint within `cases.ASTRAY_DEG` of the nominal. `--no-anti-windup` runs
the posture law without its hold (`posture_anti_windup:=false`); `--nominal-timing` keeps
the nominal's touchdowns (`recovery_step_timing:=false`; by default the recovery brings one
forward where the foothold is out of reach; `--timing-readings N` on the N-th reading of a
step that calls for it, by default the first).
"""

import argparse
from dataclasses import dataclass, replace
import time
from typing import Optional

from biped_control.gait import scenarios
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.study import cases
from biped_control.study.jobs import EVAL_COMPENSATOR_SEED
from biped_control.study.parallel import default_workers, map_ordered
import numpy as np

SLOPE_DEG = (3.0, 2.0)
#: Standing time after the walk's nominal end [s].
STAND_S = 1.0
#: The title's note for `--nominal-timing`.
NOMINAL_TIMING_LABEL = ", the nominal's touchdowns"


@dataclass(frozen=True)
class Trial:
    """One held-out trial walked to the end."""

    seed: int
    deviation_deg: float
    case: str
    mode: Optional[str]
    recovery: str
    weights: Optional[str] = None
    anti_windup: bool = True
    timing: bool = RecoveryParams.adapt_timing
    timing_readings: int = RecoveryParams.timing_readings


def run(trial: Trial):
    """Return (fell in the window, fell by the end, astray at its end, standing at the end)."""
    sc = scenarios.build('paper_half_step', seed=trial.seed,
                         deviation_max_deg=trial.deviation_deg,
                         slope_sagittal_deg=SLOPE_DEG[0], slope_frontal_deg=SLOPE_DEG[1])
    recovery = (RecoveryParams(adapt_timing=trial.timing, timing_readings=trial.timing_readings)
                if trial.recovery == 'stepping' else None)
    rules = cases.load_rules(compensation=trial.mode) if trial.mode else {}
    compensator = cases.make_compensator(trial.case, rules, EVAL_COMPENSATOR_SEED,
                                         trial.weights, compensation=trial.mode or 'posture')
    if compensator is not None and compensator.posture is not None:
        law = compensator.posture
        law.params = replace(law.params, anti_windup=trial.anti_windup)
    duration = float(sc.gait.t[-1]) + STAND_S - sc.t_start_s
    r = cases.run(trial.case, sc, SLOPE_DEG, trial.seed, compensator, recovery=recovery,
                  duration_s=duration)
    in_window = r.fell_at_s is not None and r.fell_at_s <= sc.window_s[1] + 1e-9
    last_error = np.max(np.abs(r.recorder.q_error_rad[-1]))
    standing = r.fell_at_s is None and last_error <= np.radians(cases.ASTRAY_DEG)
    astray = not in_window and r.end_joint_error_rad > np.radians(cases.ASTRAY_DEG)
    return in_window, r.fell_at_s is not None, astray, standing


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=20)
    ap.add_argument('--deviations', default='10,5')
    ap.add_argument('--cases', default='tracking,fuzzy')
    ap.add_argument('--modes', default='posture', help='compensation modes of fuzzy / garic')
    ap.add_argument('--recovery', default='none,stepping')
    ap.add_argument('--weights', default=None, help="GARIC's weights file (case garic)")
    ap.add_argument('--no-anti-windup', action='store_true',
                    help='the posture law without its hold (posture_anti_windup false)')
    ap.add_argument('--nominal-timing', action='store_true',
                    help="recovery_step_timing:=false: the nominal's touchdowns")
    ap.add_argument('--timing-readings', type=int, default=RecoveryParams.timing_readings,
                    help='an earlier touchdown on the N-th reading of a step calling for it')
    ap.add_argument('--workers', type=int, default=default_workers())
    args = ap.parse_args()
    if args.timing_readings < 1:
        ap.error(f'--timing-readings must be at least 1, not {args.timing_readings}')
    deviations = [float(d) for d in args.deviations.split(',')]
    configs = [(c, m) for c in args.cases.split(',')
               for m in ((None,) if c == 'tracking' else args.modes.split(','))]
    rows = [(d, c, m, r) for d in deviations for c, m in configs
            for r in args.recovery.split(',')]
    trials = [Trial(s, d, c, m, r, args.weights, not args.no_anti_windup,
                    not args.nominal_timing, args.timing_readings)
              for d, c, m, r in rows for s in range(args.seeds)]
    t0 = time.monotonic()
    out = list(map_ordered(run, trials, args.workers))
    print(f'paper_half_step walked to the end (+{STAND_S:g} s standing), slope '
          f'{SLOPE_DEG[0]:g}/{SLOPE_DEG[1]:g} deg, seeds 0-{args.seeds - 1}'
          f'{", no anti-windup" if args.no_anti_windup else ""}'
          f'{NOMINAL_TIMING_LABEL if args.nominal_timing else ""} '
          f'({time.monotonic() - t0:.0f} s, {args.workers} workers):\n')
    print('| deviation | case | recovery | falls in the window | falls by the end '
          f'| ended the window astray | standing within {cases.ASTRAY_DEG:g}° at the end |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for i, (d, c, m, r) in enumerate(rows):
        part = out[i * args.seeds:(i + 1) * args.seeds]
        label = c if m is None else f'{c}, {m}'
        print(f'| {d:g}° | {label} | {r} | {sum(o[0] for o in part)} / {len(part)} | '
              f'{sum(o[1] for o in part)} | {sum(o[2] for o in part)} | '
              f'{sum(o[3] for o in part)} |')


if __name__ == '__main__':
    main()
