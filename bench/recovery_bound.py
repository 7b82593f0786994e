"""How far a deviation moves the centre of mass, against how far the sole lets it move back.

    .venv/bin/python bench/recovery_bound.py [--seeds 20] [--horizon 0.3]

Issue 4 asks that, after `paper_half_step`'s deviations (|dq| <= 10 deg on every joint), the
joint errors fall below 0.5 deg within 0.3 s. With every joint back on its reference the centre
of mass (CoM) is back on the nominal's, so the CoM must move back by the shift the deviation
gave it. In the linear inverted pendulum (LIPM, Kajita et al. 2003), the CoM error e obeys
e'' = omega^2 (e - dp), omega = sqrt(g / h), with dp the ZMP's departure from the nominal ZMP;
the sole bounds dp. This computes, per seed, the CoM shift of the deviation in the stance sole
frame (Pinocchio, the sole kept in place as the simulator does; the swing leg's ground-clearance
lift is left out) and the largest shift the LIPM can undo within the horizon, ending at rest,
with dp anywhere in the sole (|dp_x| <= half the sole length, |dp_y| <= half its width: the most
generous case, the nominal ZMP at the sole's centre). Angular momentum about the CoM (swinging
the trunk and arms, a flywheel) is left out: it can shift the ZMP by a few centimetres for a
short time, so the bound is indicative, not a proof.
"""

import argparse

from biped_control.dynamics import robot_model as dyn
from biped_control.gait import scenarios
from biped_control.tracking.reference import reference_at
from biped_sim.model.description import sole_size_m
import numpy as np
from scipy.optimize import linprog

GRAVITY_M_S2 = 9.81


def com_in_sole_m(rm: dyn.RobotModel, data, q_joints: np.ndarray, stance: str) -> np.ndarray:
    """Return the whole-body CoM in the `stance` sole frame [m] for joint angles `q_joints`."""
    q = dyn.configuration(np.zeros(3), [0.0, 0.0, 0.0, 1.0], q_joints)
    return dyn.com_in_sole_m(rm, data, q, stance)


def lipm_recoverable_m(omega_rad_s: float, horizon_s: float, zmp_range_m: float,
                       samples: int = 300) -> float:
    """Return the largest CoM error [m] the LIPM can bring to rest at zero within `horizon_s`.

    The error starts at rest; the ZMP offset dp(t), piecewise constant over `samples` intervals,
    stays within +-`zmp_range_m`. Linear program: maximise e0 subject to e(T) = e'(T) = 0.
    """
    dt = horizon_s / samples
    t = (np.arange(samples) + 0.5) * dt
    w, big_t = omega_rad_s, horizon_s
    # e(T) = e0 cosh(wT) - w int sinh(w (T - t)) dp dt ; e'(T)/w = e0 sinh(wT) - w int cosh(..) dp
    a_eq = np.array([
        np.concatenate([[np.cosh(w * big_t)], -w * dt * np.sinh(w * (big_t - t))]),
        np.concatenate([[np.sinh(w * big_t)], -w * dt * np.cosh(w * (big_t - t))]),
    ])
    bounds = [(0.0, None)] + [(-zmp_range_m, zmp_range_m)] * samples
    res = linprog(np.concatenate([[-1.0], np.zeros(samples)]), A_eq=a_eq, b_eq=np.zeros(2),
                  bounds=bounds, method='highs')
    if not res.success:
        raise RuntimeError(f'LIPM bound: linear program failed: {res.message}')
    return float(res.x[0])


def main() -> None:
    """Print the bound and, per deviation size, how many seeds exceed it."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=20)
    ap.add_argument('--horizon', type=float, default=0.3, help='recovery time [s]')
    args = ap.parse_args()
    rm = dyn.RobotModel()
    data = rm.new_data()
    length_m, width_m = sole_size_m()
    sc0 = scenarios.build('paper_half_step')
    stance = sc0.stance_at_perturbation()
    q_nominal = reference_at(sc0.gait, sc0.perturb_at_s).q
    height_m = com_in_sole_m(rm, data, q_nominal, stance)[2]
    omega = np.sqrt(GRAVITY_M_S2 / height_m)
    bound = np.array([lipm_recoverable_m(omega, args.horizon, length_m / 2),
                      lipm_recoverable_m(omega, args.horizon, width_m / 2)])
    print(f'stance {stance}, CoM {100 * height_m:.1f} cm above the sole, omega {omega:.2f} rad/s; '
          f'sole {100 * length_m:.0f} x {100 * width_m:.0f} cm; largest CoM error the LIPM '
          f'undoes within {args.horizon:g} s: x {100 * bound[0]:.2f} cm, '
          f'y {100 * bound[1]:.2f} cm')
    for deviation_deg in (0.5, 2.0, 10.0):
        shifts = []
        for seed in range(args.seeds):
            sc = scenarios.build('paper_half_step', seed=seed, deviation_max_deg=deviation_deg)
            shifts.append(com_in_sole_m(rm, data, q_nominal + sc.deviation_rad, stance)
                          - com_in_sole_m(rm, data, q_nominal, stance))
        shift_cm = 100 * np.abs(np.array(shifts)[:, :2])
        beyond = np.any(shift_cm > 100 * bound, axis=1)
        print(f'deviations <= {deviation_deg:g} deg, seeds 0-{args.seeds - 1}: CoM shift x '
              f'median {np.median(shift_cm[:, 0]):.2f} cm (max {shift_cm[:, 0].max():.2f}), y '
              f'median {np.median(shift_cm[:, 1]):.2f} cm (max {shift_cm[:, 1].max():.2f}); '
              f'beyond the bound in {beyond.sum()} of {args.seeds} seeds '
              f'({", ".join(str(s) for s in np.flatnonzero(beyond)) or "none"})')


if __name__ == '__main__':
    main()
