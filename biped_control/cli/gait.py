"""``biped_gait``: generate the nominal gait, print its summary, write the .npz and a figure.

Usage: ``biped_gait [--scenario walk|paper_half_step] [--steps N] [--com-height M]
[--step-length M] [--step-time S] [--double-support F] [--out FILE.npz] [--plot FILE.png]
[--check-pybullet]``.
"""

import argparse
import sys
from typing import List, Optional

from biped_control.gait import footsteps as fs
from biped_control.gait.nominal import generate, NominalGait
from biped_control.gait.scenarios import gait_params
from biped_sim.model.description import JOINT_NAMES
from biped_sim.ros.param_specs import SCENARIOS
import numpy as np


def zmp_margins_m(gait: NominalGait) -> np.ndarray:
    """Return, per sample, the full-model ZMP's margin to the support polygon [m]."""
    return np.array([fs.support_margin(gait.zmp_nominal[k], gait.stance[k],
                                       gait.sole_left[k, :2], gait.sole_right[k, :2])
                     for k in range(gait.t.size)])


def summary(gait: NominalGait, p: fs.GaitParams) -> str:
    """Return the printed summary: steps, distance, speed, ZMP margin, IK residual."""
    walking_s = p.steps * p.step_time_s
    distance = float(np.mean([gait.sole_left[-1, 0], gait.sole_right[-1, 0]]))
    margins = zmp_margins_m(gait)
    err = np.abs(gait.zmp_nominal - gait.zmp_reference).max(axis=0)
    return '\n'.join([
        f'steps                 {p.steps} x {p.step_length_m:.2f} m in {p.step_time_s:.2f} s '
        f'(double support {p.double_support_fraction:.0%})',
        f'distance              {distance:.2f} m (feet midpoint at the stop)',
        f'speed                 {p.steps * p.step_length_m / walking_s:.3f} m/s while stepping',
        f'min ZMP margin        {margins.min() * 100:.1f} cm (full model, at t = '
        f'{gait.t[int(np.argmin(margins))]:.3f} s)',
        f'|ZMP model - planned| {err[0] * 100:.2f} cm in x, {err[1] * 100:.2f} cm in y (max)',
        f'IK residual           {gait.ik_residual.max():.2e} (max task error norm)',
        f'samples               {gait.t.size} at {p.dt_s * 1e3:g} ms'])


def plot(gait: NominalGait, path: str) -> None:
    """Write a PNG: ZMP planned vs full model vs CoM (x and y), and the leg joint angles."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(3, 1, figsize=(10, 10), sharex=True)
    for ax, i, name in ((axes[0], 0, 'x'), (axes[1], 1, 'y')):
        ax.plot(gait.t, gait.zmp_reference[:, i], label='ZMP planned')
        ax.plot(gait.t, gait.zmp_nominal[:, i], '--', label='ZMP full model')
        ax.plot(gait.t, gait.com[:, i], label='CoM')
        ax.set_ylabel(f'{name} [m]')
        ax.legend(loc='best')
        ax.grid(True)
    for j in range(6):
        axes[2].plot(gait.t, np.degrees(gait.q[:, j]), label=JOINT_NAMES[j])
    axes[2].set_ylabel('left leg [deg]')
    axes[2].set_xlabel('t [s]')
    axes[2].legend(loc='best', ncol=3, fontsize='small')
    axes[2].grid(True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of ``biped_gait``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--scenario', choices=SCENARIOS, default='walk')
    ap.add_argument('--steps', type=int, default=10, help='steps of the walk scenario')
    defaults = fs.GaitParams()
    ap.add_argument('--com-height', type=float, default=defaults.com_height_m, metavar='M')
    ap.add_argument('--step-length', type=float, default=defaults.step_length_m, metavar='M')
    ap.add_argument('--step-time', type=float, default=defaults.step_time_s, metavar='S')
    ap.add_argument('--double-support', type=float, default=defaults.double_support_fraction,
                    metavar='F', help='share of each step in double support')
    ap.add_argument('--out', help='write the gait to this .npz')
    ap.add_argument('--plot', help='write a PNG of the ZMP, CoM and joint angles')
    ap.add_argument('--check-pybullet', action='store_true',
                    help="play the gait back open loop with Bullet's position servo")
    ap.add_argument('--servo-gain', type=float, metavar='G',
                    help="--check-pybullet: Bullet's positionGain, per physics step (default: "
                         'playback.PLAYBACK_SERVO_GAIN)')
    ap.add_argument('--solver-iterations', type=int, metavar='N',
                    help="--check-pybullet: Bullet's solver iterations (default: "
                         'playback.PLAYBACK_SOLVER_ITERATIONS)')
    ap.add_argument('--sole-stiffness', type=float, metavar='N_PER_M',
                    help='--check-pybullet: per sole contact point, 0 = rigid (default: '
                         'playback.PLAYBACK_SOLE)')
    ap.add_argument('--sole-damping', type=float, metavar='N_S_PER_M',
                    help='--check-pybullet: per sole contact point (default: '
                         'playback.PLAYBACK_SOLE)')
    ap.add_argument('--hold-reference', action='store_true',
                    help='--check-pybullet: hold each 2 ms sample instead of interpolating the '
                         'reference at every physics step')
    args = ap.parse_args(argv)
    if args.steps < 1:
        ap.error('--steps must be at least 1')
    if args.servo_gain is not None and not 0.0 < args.servo_gain <= 1.0:
        ap.error('--servo-gain must be in (0, 1]')
    if args.solver_iterations is not None and args.solver_iterations < 1:
        ap.error('--solver-iterations must be at least 1')
    for name in ('sole_stiffness', 'sole_damping'):
        if getattr(args, name) is not None and getattr(args, name) < 0:
            ap.error(f"--{name.replace('_', '-')} must be >= 0")
    p = gait_params(args.scenario, args.steps, fs.GaitParams(
        com_height_m=args.com_height, step_length_m=args.step_length,
        step_time_s=args.step_time, double_support_fraction=args.double_support))
    try:
        gait = generate(p)
    except ValueError as err:
        print(f'biped_gait: {err}', file=sys.stderr)
        return 1
    print(summary(gait, p))
    if args.out:
        gait.save(args.out)
        print(f'wrote {args.out}')
    if args.plot:
        plot(gait, args.plot)
        print(f'wrote {args.plot}')
    if args.check_pybullet:
        from biped_control.study.playback import play_back, PLAYBACK_SERVO_GAIN, playback_config
        gain = PLAYBACK_SERVO_GAIN if args.servo_gain is None else args.servo_gain
        overrides = {k: v for k, v in (('solver_iterations', args.solver_iterations),
                                       ('sole_stiffness_n_m', args.sole_stiffness),
                                       ('sole_damping_n_s_m', args.sole_damping))
                     if v is not None}
        config = playback_config(**overrides)
        print(f'playback: servo gain {gain:g}, {config.solver_iterations} solver '
              f'iterations, sole contact points {config.sole_stiffness_n_m:g} N/m, '
              f'{config.sole_damping_n_s_m:g} N s/m (0: rigid), reference '
              f"{'held per sample' if args.hold_reference else 'interpolated'}")
        res = play_back(gait, position_gain=gain, config=config,
                        interpolate=not args.hold_reference)
        outcome = 'did not fall' if res.fell_at_s is None else f'fell at t = {res.fell_at_s:.2f} s'
        print(f'PyBullet position-servo playback: {outcome}, {res.steps_completed} of {p.steps} '
              f'steps, {res.distance_m:.2f} m, ZMP RMS error {res.rms_zmp_error_m * 100:.1f} cm '
              f'(single support {res.rms_zmp_error_single_support_m * 100:.1f} cm, double '
              f'support {res.rms_zmp_error_double_support_m * 100:.1f} cm)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
