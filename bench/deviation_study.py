"""Why half-steps with initial deviations fell under eq. 2 alone; what ZMP-feasibility changes.

    .venv/bin/python bench/deviation_study.py [--seeds 3]

1. The stance-foot reaction in the first control period after a deviation of the stance ankle
   roll (0 and 0.5 deg) applied at the third liftoff, with eq. 2 as it is and with the
   ZMP-feasible feedback (`TrackingController(zmp_margin_m=...)`).
2. Falls and convergence (last time the max joint error is >= 0.5 deg, from the liftoff) for
   1 deg deviations of the stance-leg joints only, at two tracking stiffnesses, both laws.
"""

import argparse
import dataclasses
from typing import Optional

from biped_control.gait.scenarios import build
from biped_control.study.trials import run_trial
from biped_control.tracking.computed_torque import TrackingController
from biped_control.tracking.gains import TrackingGains
from biped_sim.model.description import JOINT_NAMES
from biped_sim.physics.plant import BipedPhysics, InitialState
from biped_sim.physics.sim_config import SimConfig
import numpy as np


def stance_reaction_after(dq_deg: float, controller: bool = True,
                          zmp_margin_m: Optional[float] = 0.01) -> float:
    """Return the stance (right) sole's normal force [N] in the period after the deviation.

    With `controller` False the torques of the period before are held instead (no reaction).
    """
    sc = build('paper_half_step')
    ctl = TrackingController(sc.gait, zmp_margin_m=zmp_margin_m)
    sim = BipedPhysics(SimConfig())
    try:
        sim.reset(InitialState(q_rad=sc.initial.q_rad, anchor='mid'), t_s=0.0)
        t_perturb = sc.perturb_at_s + 0.15          # swing foot clear of the ground
        tau = np.zeros(len(JOINT_NAMES))
        while sim.t_s < t_perturb - 1e-9:
            s = sim.state()
            contact = {k: w.force_n[2] > 30 for k, w in s.sole_wrenches.items()}
            out = ctl.torque(sim.t_s, s.q_rad, s.qd_rad_s, s.trunk_quat_world_xyzw, contact,
                             None, s.trunk_angular_velocity_trunk_rad_s)
            tau = np.clip(out.tau_nm, -sim.effort_limit_nm, sim.effort_limit_nm)
            sim.step(tau)
        dq = np.zeros(len(JOINT_NAMES))
        dq[JOINT_NAMES.index('r_ankle_roll')] = np.radians(dq_deg)
        sim.perturb_joints(dq, 'right')
        if controller:
            s = sim.state()
            contact = {k: w.force_n[2] > 30 for k, w in s.sole_wrenches.items()}
            out = ctl.torque(sim.t_s, s.q_rad, s.qd_rad_s, s.trunk_quat_world_xyzw, contact,
                             None, s.trunk_angular_velocity_trunk_rad_s)
            tau = np.clip(out.tau_nm, -sim.effort_limit_nm, sim.effort_limit_nm)
        sim.step(tau)
        return float(sim.state().sole_wrenches['right'].force_n[2])
    finally:
        sim.close()


def main() -> None:
    """Print both studies."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=3)
    args = ap.parse_args()
    laws = (('eq. 2 as it is', None), ('ZMP-feasible feedback', 0.01))
    for deg, ctl, (law, margin) in ((0.0, True, laws[0]), (0.5, True, laws[0]),
                                    (0.5, True, laws[1]), (0.5, False, laws[0])):
        how = f'{law} reacts' if ctl else 'previous torques held'
        print(f'stance ankle roll deviated by {deg:g} deg, {how}: stance sole reaction in the '
              f'next period {stance_reaction_after(deg, ctl, margin):.0f} N (body weight 687 N)')
    stance_leg = [JOINT_NAMES.index(f'r_{j}') for j in (
        'hip_yaw', 'hip_roll', 'hip_pitch', 'knee', 'ankle_pitch', 'ankle_roll')]
    mask = np.zeros(len(JOINT_NAMES))
    mask[stance_leg] = 1.0
    for (law, margin), wn in [(law, wn) for law in laws for wn in (20.0, 5.0)]:
        falls, last = 0, []
        for seed in range(args.seeds):
            sc = build('paper_half_step', seed=seed, deviation_max_deg=1.0)
            sc = dataclasses.replace(sc, deviation_rad=sc.deviation_rad * mask)
            log = run_trial(sc, gains=TrackingGains(wn, 1.0), zmp_margin_m=margin)
            falls += log.fell_at_s is not None
            win = log.in_window(sc.window_s)
            err = np.degrees(np.abs(log.joint_error_rad[win]).max(axis=1))
            t = log.t_s[win] - sc.window_s[0]
            if log.fell_at_s is None:
                last.append(t[np.flatnonzero(err >= 0.5)[-1]] if np.any(err >= 0.5) else 0.0)
        settle = ', '.join(f'{x:.2f}' for x in last) or '-'
        print(f'{law}, stance-leg deviations <= 1 deg, wn = {wn:g} rad/s: '
              f'{falls}/{args.seeds} falls; '
              f'errors below 0.5 deg from (s after liftoff): {settle}')


if __name__ == '__main__':
    main()
