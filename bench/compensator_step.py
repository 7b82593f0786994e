"""CPU cost of one compensator step per mode (what garic_compensator does per state).

    .venv/bin/python bench/compensator_step.py [--steps 300]

Times `ZmpCompensator.step` in-process at a single-support state of the walk, learning on,
after a warm-up, and prints milliseconds per step for each compensation mode.
"""

import argparse
import time

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.study import cases as study
from biped_control.tracking.computed_torque import TrackingController
import numpy as np


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=int, default=300)
    args = ap.parse_args()
    sc = scenarios.build('walk', steps=2)
    t_s = 1.3                                       # single support on the right foot
    q0 = sc.gait.q[int(round(t_s / (sc.gait.t[1] - sc.gait.t[0])))]
    inputs = comp.TrackingInputs(t_s, q0 + 0.01, np.zeros(18), q0, np.zeros(18),
                                 np.array([0.0, 0.0, 0.0, 1.0]),
                                 {'left': False, 'right': True}, np.zeros(18))
    print('| compensation | ms per step |')
    print('| --- | --- |')
    for mode in comp.COMPENSATIONS:
        c = comp.from_config(study.load_rules(compensation=mode),
                             comp.CompensatorParams(compensation=mode), learning=True,
                             controller=TrackingController(sc.gait))
        for _ in range(20):
            c.step(np.array([0.01, 0.01]), 680.0, 'right', inputs)
        t0 = time.perf_counter()
        for _ in range(args.steps):
            c.step(np.array([0.01, 0.01]), 680.0, 'right', inputs)
        print(f'| {mode} | {(time.perf_counter() - t0) / args.steps * 1e3:.2f} |')


if __name__ == '__main__':
    main()
