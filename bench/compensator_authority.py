"""How far a steady P2 moves the ZMP against the tracking loop, and for how long.

    .venv/bin/python bench/compensator_authority.py [--moment-nm 20] [--wn 20] [--zeta 1]
        [--stance right] [--duration 0.5]

With the computed-torque law (eq. 2) on an exact model, adding P2 gives the joint error
dynamics  e'' + Kv e' + Kp e = -H_s^-1 P2  (e = q0 - q): P2 first accelerates the joints, which
moves the ground moment at once, and then the PD feedback holds the joints
q - q0 = H_s^-1 P2 / Kp off the reference, where only gravity acting on the shifted centre of
mass moves the ZMP. This steps P2 = `--moment-nm` about x, then about y, spread over the
stance ankle, hip and waist as the compensator does (`compensator.distribute`), integrates those
error dynamics from the standing pose (stance-foot model, the other foot free: single support,
v = 0 linearisation of H_s), and prints the ZMP shift in the stance sole frame over time, with
the static one and how many times that P2 a steady one would need to cancel the slope's ZMP
offset (the CoM height times sin(slope), 3 deg sagittal / 2 deg frontal).
"""

import argparse

from biped_control.dynamics import robot_model as dyn
from biped_control.garic import compensator
from biped_control.study.experiment import Settings
from biped_control.tracking.gains import TrackingGains
from biped_sim.model.description import JOINT_NAMES, standing_pose
from biped_sim.physics.sole_wrench import foot_cop_m
import numpy as np
import pinocchio as pin

# The experiment's slope: sagittal (about y, moves the ZMP in x), then frontal (about x).
SLOPE_DEG = dict(zip(('y', 'x'), Settings().slope_deg))


def with_sole_at(rm: dyn.RobotModel, data, q: np.ndarray, stance: str, sole) -> np.ndarray:
    """Return q with the floating base moved so that the stance sole is at placement `sole`."""
    base = pin.XYZQUATToSE3(q[:7])
    moved = sole * dyn.sole_placement(rm, data, q, stance).actInv(base)
    return np.concatenate([pin.SE3ToXYZQUAT(moved), q[7:]])


def sole_zmp_m(rm: dyn.RobotModel, data, q: np.ndarray, v: np.ndarray, qdd: np.ndarray,
               stance: str) -> np.ndarray:
    """Return the (x, y) ZMP [m] of the stance sole's reaction, sole frame, for these motions."""
    _, _, w_map, w0 = dyn.stance_affine_dynamics(rm, data, q, v, stance)
    force, torque = np.split(w_map @ qdd + w0, 2)
    return foot_cop_m(force, torque, 0.0)


#: The step of P2's moment studied: four times the additive rule base's largest output (4 N m).
ADDITIVE_MOMENT_NM = 20.0


def main() -> None:
    """Print, per axis, the ZMP shift of a P2 step over time and the steady-state numbers."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    gains = TrackingGains()
    ap.add_argument('--moment-nm', type=float, default=ADDITIVE_MOMENT_NM,
                    help="P2's recommended moment (default: %(default)s N m)")
    ap.add_argument('--wn', type=float, default=gains.natural_frequency_rad_s,
                    help='tracking natural frequency [rad/s]')
    ap.add_argument('--zeta', type=float, default=gains.damping_ratio)
    ap.add_argument('--stance', choices=('left', 'right'), default='right')
    ap.add_argument('--duration', type=float, default=0.5)
    args = ap.parse_args()
    rm = dyn.RobotModel()
    data = rm.new_data()
    n = len(JOINT_NAMES)
    q0 = dyn.configuration([0.0, 0.0, 0.9], [0.0, 0.0, 0.0, 1.0], standing_pose())
    still = np.zeros(rm.model.nv)
    h_s, _ = dyn.stance_mass_matrix(rm, data, q0, still, args.stance)
    kp, kv = args.wn ** 2, 2.0 * args.zeta * args.wn
    sole0 = dyn.sole_placement(rm, data, q0, args.stance)
    zmp_rest = sole_zmp_m(rm, data, q0, still, np.zeros(n), args.stance)
    com_rest = dyn.com_in_sole_m(rm, data, q0, args.stance)
    dt, report_s = 0.001, (0.0, 0.02, 0.05, 0.1, 0.2, args.duration)
    print(f'P2 step of {args.moment_nm:g} N m, Kp = {kp:g}, Kv = {kv:g}, stance {args.stance}; '
          f'CoM {100 * com_rest[2]:.1f} cm above the sole')
    for k, axis in enumerate(compensator.AXES):
        moment = np.zeros(2)
        moment[k] = args.moment_nm
        tau = np.zeros(n)
        for name, t in compensator.distribute(moment, args.stance).items():
            tau[JOINT_NAMES.index(name)] = t
        accel_p2 = np.linalg.solve(h_s, tau)
        dq, dqd, rows = np.zeros(n), np.zeros(n), []
        for step in range(int(round(args.duration / dt)) + 1):
            qdd = accel_p2 - kp * dq - kv * dqd
            if any(abs(step * dt - t) < dt / 2 for t in report_s):
                q = q0.copy()
                q[7:] += dq
                q = with_sole_at(rm, data, q, args.stance, sole0)
                v = np.concatenate([np.zeros(6), dqd])
                shift = sole_zmp_m(rm, data, q, v, qdd, args.stance) - zmp_rest
                rows.append(f'{step * dt:.2f} s: {100 * shift[1 - k]:+.2f} cm')
            dqd += dt * qdd
            dq += dt * dqd
        q_static = q0.copy()
        q_static[7:] += accel_p2 / kp
        com_shift = dyn.com_in_sole_m(rm, data, q_static, args.stance) - com_rest
        static = com_shift[1 - k]
        offset = com_rest[2] * np.sin(np.radians(SLOPE_DEG[axis]))
        zmp_axis = 'y' if axis == 'x' else 'x'
        print(f'moment about {axis} (ZMP in {zmp_axis}): ' + ', '.join(rows))
        worst = int(np.argmax(np.abs(accel_p2)))
        print(f'  steady: joints off by up to {np.degrees(abs(accel_p2[worst]) / kp):.2f} deg '
              f'({JOINT_NAMES[worst]}), '
              f'CoM (static ZMP) shift {100 * static:+.3f} cm; the {SLOPE_DEG[axis]:g} deg '
              f'slope offsets the ZMP by {100 * offset:.1f} cm: {abs(offset / static):.0f} times '
              f'this P2 (linear extrapolation) to cancel it')


if __name__ == '__main__':
    main()
