"""Where the held-out deviation puts the capture point, against how each trial ends.

    .venv/bin/python bench/heldout_capture_point.py [--seeds 20] [--deviations 10,5]
        [--case tracking|fuzzy] [--recovery none|stepping] [--workers N]

`paper_half_step` on the 3°/2° slope (the experiment's held-out seeds), walked to the walk's end
and 1 s of standing as `heldout_full_walk.py` does. One control period after the deviation the
simulator's true state (no node sees it) gives the capture point ξ = c + ċ / ω (whole-body CoM
and its velocity from the base's pose and twist and the joints, Pinocchio; ω = √(g / z) of the
nominal's CoM height) relative to the stance sole's centre: across, positive outwards (away from
the swing side), and along x. Beyond the sole's outer edge (half its width out) no ZMP in the
sole can bring ξ back, and the swing foot would have to land across the stance foot to catch it
(`capture_point.clip_step` never lets it). Prints each trial and how the trials that start
beyond the edge end against the others.
"""

import argparse
from dataclasses import dataclass
import time

from biped_control.dynamics import robot_model as dyn
from biped_control.gait import scenarios
from biped_control.gait.capture_point import omega_rad_s
from biped_control.gait.footsteps import GaitParams
from biped_control.gait.step_recovery import RECOVERY_MODES, RecoveryParams
from biped_control.study import cases
from biped_control.study.jobs import EVAL_COMPENSATOR_SEED
from biped_control.study.parallel import default_workers, map_ordered
from biped_sim.model.description import sole_size_m
import numpy as np
import pinocchio as pin

SLOPE_DEG = (3.0, 2.0)
#: Standing time after the walk's nominal end [s] (as `heldout_full_walk.py`).
STAND_S = 1.0


@dataclass(frozen=True)
class Trial:
    """One held-out trial."""

    seed: int
    deviation_deg: float
    case: str
    recovery: str


def capture_point_in_sole_m(rm, data, state, stance: str, omega: float) -> np.ndarray:
    """Return the true capture point relative to the `stance` sole's centre [m, world xy]."""
    q = dyn.configuration(state.base_position_world_m, state.base_quat_world_xyzw, state.q_rad)
    v = dyn.generalized_velocity(state.base_quat_world_xyzw,
                                 state.base_linear_velocity_world_m_s,
                                 state.base_angular_velocity_world_rad_s, state.qd_rad_s)
    pin.centerOfMass(rm.model, data, q, v)
    pin.updateFramePlacements(rm.model, data)
    sole = data.oMf[rm.sole_frame[stance]].translation
    return data.com[0][:2] + data.vcom[0][:2] / omega - sole[:2]


def run(trial: Trial):
    """Return (ξ outward, ξ along x [m], fell in the window, fall time or None)."""
    sc = scenarios.build('paper_half_step', seed=trial.seed,
                         deviation_max_deg=trial.deviation_deg,
                         slope_sagittal_deg=SLOPE_DEG[0], slope_frontal_deg=SLOPE_DEG[1])
    stance = sc.stance_at_perturbation()
    omega = omega_rad_s(GaitParams(**sc.gait.params).com_height_m)
    rm = dyn.RobotModel()
    data = rm.new_data()
    seen = []

    def observe(sim):
        # The first state after the deviation (applied at the start of its period).
        if not seen and sc.t_start_s + sim.t_s > sc.perturb_at_s + 1e-9:
            seen.append(capture_point_in_sole_m(rm, data, sim.state(), stance, omega))
    compensator = (None if trial.case == 'tracking' else cases.make_compensator(
        trial.case, cases.load_rules(compensation='posture'), EVAL_COMPENSATOR_SEED,
        compensation='posture'))
    r = cases.run(trial.case, sc, SLOPE_DEG, trial.seed, compensator,
                  recovery=RecoveryParams() if trial.recovery == 'stepping' else None,
                  duration_s=float(sc.gait.t[-1]) + STAND_S - sc.t_start_s, observer=observe)
    xi = seen[0] if seen else np.full(2, np.nan)
    outward = -xi[1] if stance == 'right' else xi[1]
    in_window = r.fell_at_s is not None and r.fell_at_s <= sc.window_s[1] + 1e-9
    return float(outward), float(xi[0]), in_window, r.fell_at_s


def main() -> None:
    """Print the trials and the summary."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=20)
    ap.add_argument('--deviations', default='10,5')
    ap.add_argument('--case', default='tracking', choices=('tracking', 'fuzzy'))
    ap.add_argument('--recovery', default='stepping', choices=RECOVERY_MODES)
    ap.add_argument('--workers', type=int, default=default_workers())
    args = ap.parse_args()
    deviations = [float(d) for d in args.deviations.split(',')]
    trials = [Trial(s, d, args.case, args.recovery) for d in deviations
              for s in range(args.seeds)]
    t0 = time.monotonic()
    out = list(map_ordered(run, trials, args.workers))
    edge = sole_size_m()[1] / 2
    print(f'paper_half_step walked to the end, slope {SLOPE_DEG[0]:g}/{SLOPE_DEG[1]:g} deg, '
          f'{args.case}, recovery {args.recovery} ({time.monotonic() - t0:.0f} s, '
          f'{args.workers} workers); the true capture point one period after the deviation, '
          f'relative to the stance sole centre (its outer edge {100 * edge:g} cm out):\n')
    print('| deviation | seed | capture point outward / along x [cm] | falls |')
    print('| --- | --- | --- | --- |')
    for trial, (outward, along, in_window, fell) in zip(trials, out):
        when = ('no' if fell is None
                else f'at {fell:.2f} s' + (' (in the window)' if in_window else ''))
        print(f'| {trial.deviation_deg:g} deg | {trial.seed} | {100 * outward:+.1f} / '
              f'{100 * along:+.1f} | {when} |')
    print()
    for d in deviations:
        part = [o for t, o in zip(trials, out) if t.deviation_deg == d]
        beyond = [o for o in part if o[0] > edge]
        inside = [o for o in part if not o[0] > edge]
        print(f'{d:g} deg: beyond the outer edge {sum(o[3] is not None for o in beyond)} / '
              f'{len(beyond)} fall by the end; inside it '
              f'{sum(o[3] is not None for o in inside)} / {len(inside)}')


if __name__ == '__main__':
    main()
