"""Case (i) of the paper, tracking alone (P1): walks and the half-step, flat and on the slope.

    .venv/bin/python bench/tracking_baseline.py [--seeds 10] [--zmp-feasible-method scale]
        [--landing-clearance-m 0]

Runs the in-process trial loop (biped_control.study.trials, no ROS) and prints a Markdown table.
"""

import argparse

from biped_control.gait.scenarios import build
from biped_control.study.cases import ASTRAY_DEG, ended_astray
from biped_control.study.trials import run_trial
from biped_control.tracking.computed_torque import ZMP_FEASIBLE_METHODS
from biped_sim.model.description import JOINT_NAMES
import numpy as np

SLOPE = (3.0, 2.0)


def window_stats(sc, log):
    """Return (RMS ZMP x, y [m], max |ZMP error| [m]) over the scenario window."""
    win = log.in_window(sc.window_s)
    err = log.zmp_error_m[win]
    return np.sqrt(np.nanmean(err**2, axis=0)), np.nanmax(np.linalg.norm(err, axis=1))


def settle_time(sc, log) -> float:
    """Return the time after the deviation from which every joint error stays below 0.5 deg."""
    after = log.t_s >= sc.perturb_at_s - 1e-9
    err = np.degrees(np.abs(log.joint_error_rad[after])).max(axis=1)
    bad = np.flatnonzero(err >= 0.5)
    return float(log.t_s[after][bad[-1]] - sc.perturb_at_s) + 0.002 if len(bad) else 0.0


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=10)
    ap.add_argument('--zmp-feasible-method', choices=ZMP_FEASIBLE_METHODS, default='project')
    ap.add_argument('--landing-clearance-m', type=float, default=0.01,
                    help='the late-touchdown rule (0: a planned double support is shared)')
    args = ap.parse_args()
    options = {'zmp_feasible_method': args.zmp_feasible_method,
               'landing_clearance_m': args.landing_clearance_m or None}
    print('| case | ground | falls | distance [m] | RMS ZMP err x / y [cm] | max [cm] '
          '| periods with scaled PD | errors < 0.5 deg within 0.3 s '
          f'| not fallen, a joint > {ASTRAY_DEG:g} deg off at the end |')
    print('| --- | --- | --- | --- | --- | --- | --- | --- | --- |')
    for name, slope in (('walk', (0.0, 0.0)), ('walk', SLOPE), ('paper_half_step', (0.0, 0.0)),
                        ('paper_half_step', SLOPE)):
        sc = build(name, slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1])
        log = run_trial(sc, slope, **options)
        rms, worst = window_stats(sc, log)
        dist = log.base_position_m[-1, 0] - log.base_position_m[0, 0]
        ground = 'flat' if slope == (0.0, 0.0) else f'{slope[0]:g}/{slope[1]:g} deg'
        print(f'| {name} | {ground} | {int(log.fell_at_s is not None)}/1 | {dist:.2f} | '
              f'{rms[0] * 100:.2f} / {rms[1] * 100:.2f} | {worst * 100:.1f} | '
              f'{log.feedback_scaled} of {len(log.t_s)} | | |')
    for dev in (0.5, 2.0, 10.0):
        falls = astray = 0
        worst, settled = [], []
        for seed in range(args.seeds):
            sc = build('paper_half_step', seed=seed, deviation_max_deg=dev,
                       slope_sagittal_deg=SLOPE[0], slope_frontal_deg=SLOPE[1])
            log = run_trial(sc, SLOPE, **options)
            falls += log.fell_at_s is not None
            if log.fell_at_s is None and settle_time(sc, log) <= 0.3:
                settled.append(str(seed))
            end_err = np.degrees(np.abs(log.joint_error_rad[-1]))
            if ended_astray(log.fell_at_s, np.radians(end_err.max())):
                astray += 1
                worst.append(f'{JOINT_NAMES[int(np.argmax(end_err))]} {end_err.max():.0f}')
        print(f'| paper_half_step, deviations <= {dev:g} deg | 3/2 deg | {falls}/{args.seeds} '
              f"| | | | | {len(settled)}/{args.seeds} (seeds {', '.join(settled) or 'none'}) "
              f'| {astray}/{args.seeds} '
              f"{'(' + ', '.join(worst) + ' deg)' if worst else ''} |")


if __name__ == '__main__':
    main()
