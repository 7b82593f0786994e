"""Can GARIC learn the slope walk? Trained on the very walk it is then measured on.

    .venv/bin/python bench/walk_learning.py [--trials 5] [--slope 3 2] [--steps 10]

The issue's other measure of learning (besides the held-out half-steps) is the slope walks,
which the main job does not train on. Here GARIC's posture compensator (the file's rule base
and rates) learns on the 10-step walk on the slope itself, trial after trial, and after each
trial its weights are run with learning off on the same walk. Training and evaluation are the
same task, so this bounds from above what training on other walks could give the slope walk.
Prints a Markdown table of the RMS ZMP error [cm] and the learner's failures per trial.
"""

import argparse
import copy

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.study import cases as study
from biped_control.study.garic_trials import column


def learning_off(c: comp.ZmpCompensator) -> comp.ZmpCompensator:
    """Return a copy of `c` that acts with its weights as they are and learns nothing."""
    frozen = copy.deepcopy(c)
    frozen.garic.learning = frozen.garic.explore = False
    return frozen


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--trials', type=int, default=5)
    ap.add_argument('--slope', type=float, nargs=2, default=[3.0, 2.0],
                    metavar=('SAGITTAL_DEG', 'FRONTAL_DEG'))
    ap.add_argument('--steps', type=int, default=10)
    args = ap.parse_args()
    slope = tuple(args.slope)
    sc = scenarios.build('walk', steps=args.steps, slope_sagittal_deg=slope[0],
                         slope_frontal_deg=slope[1])
    learner = comp.from_config(study.load_rules(None, 'posture'),
                               comp.CompensatorParams(compensation='posture'), seed=0)

    def measured(c) -> str:
        r = study.run('garic', sc, slope, 0, learning_off(c))
        fell = f' (fell at {r.fell_at_s:.2f} s)' if r.fell else ''
        return f'{100 * r.rms_zmp_m[0]:.3f} / {100 * r.rms_zmp_m[1]:.3f}{fell}'

    print(f'{args.steps}-step walk on {slope[0]:g}/{slope[1]:g} deg, GARIC trained on it '
          '(posture, the rule base and rates of its file):\n')
    print('| after trial | learning on: RMS x / y [cm], failures | learning off: RMS x / y [cm] |')
    print('| --- | --- | --- |')
    print(f'| 0 (untrained) | — | {measured(learner)} |')
    for k in range(args.trials):
        r = study.train_trial(learner, sc, slope, k)
        failures = int(column(r.learning, 'failure').sum())
        print(f'| {k + 1} | {100 * r.rms_zmp_m[0]:.3f} / {100 * r.rms_zmp_m[1]:.3f}, '
              f'{failures} of {len(r.learning)} | {measured(learner)} |')


if __name__ == '__main__':
    main()
