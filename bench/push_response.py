"""The response to one push, tracking alone against the posture compensator, every 0.1 s.

    .venv/bin/python bench/push_response.py [--force-n 100] [--direction-deg 90]

The walk and the push of bench/push_recovery.py (flat 5-step walk, 0.1 s on the trunk in the
middle of step 3's single support). Prints, from just before the push to 1.2 s after it, the
lateral ZMP error to the nominal, the pelvis's lateral position and, for the fuzzy posture
compensator, its pelvis shift and its filtered moment command about x.
"""

import argparse

from biped_control.gait import scenarios
from biped_control.study import cases
from biped_control.study.garic_trials import CompensatorHook
from biped_control.study.recording import Recorder
from biped_control.study.trials import run_trial
from biped_sim.physics.push import Push
import numpy as np
from push_recovery import push_time_ns, trunk_push


def respond(case: str, push: Push, sc) -> None:
    """Run one case under the push and print its response."""
    comp = cases.make_compensator(case, cases.load_rules(), 0)
    rec = Recorder(CompensatorHook.for_trial(comp, sc.gait) if comp else None)
    shifts, moments, base = [], [], []

    def observe(sim) -> None:
        base.append(sim.state().base_position_world_m.copy())
        if comp is not None:
            shifts.append(comp.posture.shift_m.copy())
            moments.append(comp.posture.moment_nm.copy())
    log = run_trial(sc, compensator=rec, pushes=[push], observer=observe)
    t = np.array(rec.t_s)
    err = np.array(rec.zmp_m).reshape(-1, 2) - np.array(rec.zmp_nominal_m).reshape(-1, 2)
    print(f'{case}: fell at {log.fell_at_s}')
    t_push = push.start_ns * 1e-9
    for tt in np.arange(t_push - 0.05, min(t[-1], t_push + 1.2), 0.1):
        k = int(np.argmin(np.abs(t - tt)))
        line = (f'  t {t[k]:.2f} s: ZMP error y {100 * err[k, 1]:+6.2f} cm, pelvis y '
                f'{100 * base[k][1]:+6.2f} cm')
        if shifts:
            line += (f', shift y {100 * shifts[k][1]:+5.2f} cm, moment x '
                     f'{moments[k][0]:+6.1f} N m')
        print(line)


def main() -> None:
    """Print both responses."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--force-n', type=float, default=100.0)
    ap.add_argument('--direction-deg', type=float, default=90.0)
    args = ap.parse_args()
    sc = scenarios.build('walk', steps=5)
    push = trunk_push(args.force_n, args.direction_deg, push_time_ns(sc.gait, 3))
    for case in ('tracking', 'fuzzy'):
        respond(case, push, sc)


if __name__ == '__main__':
    main()
