"""Where an in-process trial's time goes: CPU per control period of each step, per case.

    .venv/bin/python bench/trial_cost.py [--steps 10] [--slope 3 2]

Runs the main job's slope walk once per case (tracking alone, the fuzzy compensator in each
mode; no bag) with the loop's steps wrapped in timers, and prints milliseconds per control
period of each: the simulator's step and state read, the ZMP estimator, the tracking law (P1),
the compensator and, of it, its holding torque in posture mode (the tracking law evaluated a
second time, for the offset reference), the recorder (the margin and the series the study
measures) and the rest (the mux, pushes, logging). The wrappers add a few microseconds per
call; the wall time is the trial's with them.
"""

import argparse
from collections import Counter
import time

from biped_control.dynamics import measured_zmp
from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.study import cases as study
from biped_control.study import recording
from biped_control.tracking import computed_torque
from biped_sim.physics import plant

#: (owner, method, label) of the timed steps.
TIMED = ((plant.BipedPhysics, 'step', 'sim step'),
         (plant.BipedPhysics, 'state', 'sim state'),
         (measured_zmp.ZmpEstimator, 'estimate_state', 'ZMP estimator'),
         (computed_torque.TrackingController, 'torque', 'P1'),
         (comp.ZmpCompensator, 'step', 'compensator'),
         (recording.Recorder, '__call__', 'recorder'))
HOLD = 'of it the holding torque'
COLUMNS = ('sim step', 'sim state', 'ZMP estimator', 'P1', 'compensator', HOLD,
           'recorder alone', 'rest')


def timed(owner, name: str, label: str, totals: Counter):
    """Wrap `owner.name` so that its wall time adds up in `totals[label]`.

    The tracking law called with an offset reference is the posture compensator's holding
    torque (`posture.hold_torque_nm`): it counts as `HOLD`.

    Args:
        owner: the class whose method is wrapped.
        name: the method's name.
        label: the column its time adds to.
        totals: label -> seconds, summed over the calls.
    """
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        key = HOLD if label == 'P1' and (len(args) > 6 or 'offset' in kwargs) else label
        t0 = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            totals[key] += time.perf_counter() - t0
    setattr(owner, name, wrapper)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=int, default=10)
    ap.add_argument('--slope', type=float, nargs=2, default=(3.0, 2.0),
                    metavar=('SAGITTAL', 'FRONTAL'))
    args = ap.parse_args()
    totals: Counter = Counter()
    for owner, name, label in TIMED:
        timed(owner, name, label, totals)
    print('| case | wall [s] | periods | ' + ' | '.join(f'{c} [ms]' for c in COLUMNS) + ' |')
    print('| --- ' * (len(COLUMNS) + 3) + '|')
    for case, mode in (('tracking', ''),) + tuple(('fuzzy', m) for m in comp.COMPENSATIONS):
        sc = scenarios.build('walk', steps=args.steps, slope_sagittal_deg=args.slope[0],
                             slope_frontal_deg=args.slope[1])
        rules = study.load_rules(compensation=mode) if mode else {}
        c = study.make_compensator(case, rules, 0, compensation=mode or 'posture')
        totals.clear()
        t0 = time.perf_counter()
        res = study.run(case, sc, args.slope, 0, c)
        wall = time.perf_counter() - t0
        k = len(res.recorder.t_s)
        ms = {key: 1e3 * v / k for key, v in totals.items()}
        # The recorder calls the compensator, which calls the tracking law for the hold.
        ms['recorder alone'] = ms.get('recorder', 0.0) - ms.get('compensator', 0.0)
        ms['rest'] = 1e3 * wall / k - sum(ms.get(key, 0.0) for key in (
            'sim step', 'sim state', 'ZMP estimator', 'P1', 'recorder'))
        print(f'| {case} {mode} | {wall:.2f} | {k} | '
              + ' | '.join(f'{ms.get(col, 0.0):.3f}' for col in COLUMNS) + ' |')


if __name__ == '__main__':
    main()
