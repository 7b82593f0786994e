"""What a push towards the stance side needs: a narrower step, and what the legs leave for it.

    .venv/bin/python bench/crossing_step.py [--forces 169 200 250] [--widths 0.12 0.09 0.06 0]
        [--clearance-m 0.01]

The walk and the push of bench/push_recovery.py (flat 5-step walk, 0.1 s on the trunk in mid
single support of step 3, right foot in stance), at 270 deg (towards the stance side), tracking
alone with `recovery: stepping`, for each least step width `StepLimits.min_width_m` (the
lateral distance between the sole centres the recovery may set; 0.12 m, the sole's width, is
the default). A plan is taken only if its legs keep `--clearance-m` apart
(`shifted_plan.LEG_CLEARANCE_M`, 0.01 m). Per run: whether it falls, and the least clearance
between the legs in the simulation over the run [mm]: thigh to thigh (capsules of radius
0.07 m from hip to knee), shank to shank (0.05 m, knee to ankle) and thigh to the other shank.
The simulation has no self-collision, so a negative clearance is legs passing through each
other, which a robot cannot do (in a fall they tangle).
"""

import argparse

from biped_control.dynamics import robot_model as rmod
from biped_control.gait import scenarios
from biped_control.gait import shifted_plan
from biped_control.gait.capture_point import StepLimits
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.study.parallel import default_workers, map_ordered
from biped_control.study.trials import TrialLoop
import numpy as np
import pinocchio as pin
from push_recovery import push_time_ns, trunk_push

THIGH_RADIUS_M, SHANK_RADIUS_M = 0.07, 0.05      # the URDF's collision cylinders


def segment_distance(p1, q1, p2, q2) -> float:
    """Return the least distance between the segments p1–q1 and p2–q2 [m]."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f, c, b = d1 @ d1, d2 @ d2, d2 @ r, d1 @ r, d1 @ d2
    den = a * e - b * b
    s = float(np.clip((b * f - c * e) / den, 0.0, 1.0)) if den > 1e-12 else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, float(np.clip(-c / a, 0.0, 1.0))
    elif t > 1.0:
        t, s = 1.0, float(np.clip((b - c) / a, 0.0, 1.0))
    return float(np.linalg.norm(p1 + d1 * s - (p2 + d2 * t)))


class LegClearance:
    """Observer of a trial: the least clearance between the legs' capsules so far [m]."""

    def __init__(self):
        """Build the model and find the legs' joint frames."""
        self.rm = rmod.RobotModel()
        self.data = self.rm.new_data()
        self.frames = {(side, j): self.rm.model.getFrameId(f'{side[0]}_{j}')
                       for side in ('left', 'right') for j in ('hip_pitch', 'knee', 'ankle_pitch')}
        self.least = np.full(3, np.inf)   # thigh-thigh, shank-shank, thigh-shank

    def __call__(self, sim) -> None:
        """Measure the state after a period."""
        s = sim.state()
        q = rmod.configuration(s.base_position_world_m, s.base_quat_world_xyzw, s.q_rad)
        pin.framesForwardKinematics(self.rm.model, self.data, q)
        p = {k: self.data.oMf[i].translation.copy() for k, i in self.frames.items()}

        def seg(side, a, b):
            return p[(side, a)], p[(side, b)]
        thigh = {s_: seg(s_, 'hip_pitch', 'knee') for s_ in ('left', 'right')}
        shank = {s_: seg(s_, 'knee', 'ankle_pitch') for s_ in ('left', 'right')}
        now = np.array([
            segment_distance(*thigh['left'], *thigh['right']) - 2 * THIGH_RADIUS_M,
            segment_distance(*shank['left'], *shank['right']) - 2 * SHANK_RADIUS_M,
            min(segment_distance(*thigh['left'], *shank['right']),
                segment_distance(*thigh['right'], *shank['left']))
            - THIGH_RADIUS_M - SHANK_RADIUS_M])
        self.least = np.minimum(self.least, now)


def run(job):
    """Return (fell, least clearances [m]) of one push, least width and plan clearance."""
    force_n, width_m, clearance_m = job
    shifted_plan.LEG_CLEARANCE_M = clearance_m
    sc = scenarios.build('walk', steps=5)
    push = trunk_push(force_n, 270.0, push_time_ns(sc.gait, 3))
    watch = LegClearance()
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
