"""What a push towards the stance side needs: a narrower step, and what the legs leave for it.

    .venv/bin/python bench/crossing_step.py [--forces 169 200 250] [--widths 0.12 0.09 0.06 0]
        [--clearance-m 0.01]

The walk and the push of bench/push_recovery.py (flat 5-step walk, 0.1 s on the trunk in mid
single support of step 3, right foot in stance), at 270 deg (towards the stance side), tracking
alone with `recovery: stepping`, for each least step width `StepLimits.min_width_m` (the
lateral distance between the sole centres the recovery may set; 0.12 m, the sole's width, is
the default). A plan is taken only if its legs keep `--clearance-m` apart
(`shifted_plan.LEG_CLEARANCE_M`, 0.01 m). Per run: whether it falls, and the least clearance
between the legs in the simulation over the run [mm] (`dynamics.leg_clearance`): thigh to thigh
(capsules of radius 0.07 m from hip to knee), shank to shank (0.05 m, knee to ankle) and thigh
to the other shank.
The simulation has no self-collision, so a negative clearance is legs passing through each
other, which a robot cannot do (in a fall they tangle).
"""

import argparse

from biped_control.dynamics import robot_model as rmod
from biped_control.dynamics.leg_clearance import LegClearance
from biped_control.gait import scenarios
from biped_control.gait import shifted_plan
from biped_control.gait.capture_point import StepLimits
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.study.parallel import default_workers, map_ordered
from biped_control.study.trials import TrialLoop
import numpy as np
from push_recovery import push_time_ns, trunk_push


class LegWatch:
    """Observer of a trial: the least gaps between the legs' shapes so far [m]."""

    def __init__(self):
        """Watch with a model of its own."""
        self.clearance = LegClearance(rmod.RobotModel())
        self.least = None

    def __call__(self, sim) -> None:
        """Measure the state after a period."""
        s = sim.state()
        gaps = self.clearance.gaps_m(rmod.configuration(s.base_position_world_m,
                                                        s.base_quat_world_xyzw, s.q_rad))
        now = np.array([gaps['thighs'], gaps['shanks'], gaps['thigh_shank']])
        self.least = now if self.least is None else np.minimum(self.least, now)


def run(job):
    """Return (fell, least clearances [m]) of one push, least width and plan clearance."""
    force_n, width_m, clearance_m = job
    shifted_plan.LEG_CLEARANCE_M = clearance_m
    sc = scenarios.build('walk', steps=5)
    push = trunk_push(force_n, 270.0, push_time_ns(sc.gait, 3))
    watch = LegWatch()
    loop = TrialLoop(sc, pushes=[push], observer=watch,
                     recovery=RecoveryParams(limits=StepLimits(min_width_m=width_m)))
    try:
        log = loop.run()
    finally:
        loop.close()
    return log.fell_at_s, watch.least


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--forces', type=float, nargs='+', default=[169.0, 200.0, 250.0])
    ap.add_argument('--widths', type=float, nargs='+', default=[0.12, 0.09, 0.06, 0.0])
    ap.add_argument('--clearance-m', type=float, default=shifted_plan.LEG_CLEARANCE_M)
    ap.add_argument('--workers', type=int, default=default_workers())
    args = ap.parse_args()
    jobs = [(f, w, args.clearance_m) for f in args.forces for w in args.widths]
    print('| push at 270 deg [N] | least width [m] | outcome | least clearance thigh-thigh / '
          'shank-shank / thigh-shank [mm] |')
    print('| --- | --- | --- | --- |')
    for (f, w, _), (fell, least) in zip(jobs, map_ordered(run, jobs, args.workers)):
        outcome = 'walks on' if fell is None else f'falls at {fell:.2f} s'
        print(f'| {f:g} | {w:g} | {outcome} | ' + ' / '.join(f'{1e3 * c:.0f}' for c in least)
              + ' |')


if __name__ == '__main__':
    main()
