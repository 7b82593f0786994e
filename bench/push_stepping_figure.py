"""Figure: one push, the footholds planned and taken, the capture point and the support polygon.

    .venv/bin/python bench/push_stepping_figure.py [--force-n 200] [--direction-deg 90]
        [--out docs/report/push_stepping.png]

A flat 5-step walk pushed on the trunk for 0.1 s in mid single support of step 3 (as
bench/push_recovery.py), tracking alone, without and with balance recovery by stepping. Top
view per run: the nominal footholds (dashed outlines), the soles where they stood (filled), the
measured capture point ξ = c + ċ / ω (Pinocchio CoM of the simulated state), and the support
polygon at the instant the push ends.
"""

import argparse
from pathlib import Path

from biped_control.dynamics import robot_model as dyn
from biped_control.gait import footsteps as fs
from biped_control.gait import scenarios
from biped_control.gait.capture_point import capture_point_m, omega_rad_s
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.study.trials import run_trial
from biped_sim.physics.sole_wrench import CONTACT_THRESHOLD_N
import matplotlib
import numpy as np
import pinocchio as pin
from push_recovery import push_time_ns, trunk_push

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402, I100


class Track:
    """Per control period: capture point and the loaded soles' centres (world xy)."""

    def __init__(self, com_height_m: float):
        """Build the model the capture point is computed with."""
        self.rm = dyn.RobotModel()
        self.data = self.rm.new_data()
        self.omega = omega_rad_s(com_height_m)
        self.t, self.xi, self.soles = [], [], []

    def __call__(self, sim) -> None:
        """Record the state after a control period (`run_trial`'s observer)."""
        s = sim.state()
        q = dyn.configuration(s.base_position_world_m, s.base_quat_world_xyzw, s.q_rad)
        v = dyn.generalized_velocity(s.base_quat_world_xyzw, s.base_linear_velocity_world_m_s,
                                     s.base_angular_velocity_world_rad_s, s.qd_rad_s)
        pin.centerOfMass(self.rm.model, self.data, q, v)
        pin.updateFramePlacements(self.rm.model, self.data)
        self.t.append(s.t_s)
        self.xi.append(capture_point_m(self.data.com[0][:2], self.data.vcom[0][:2], self.omega))
        loaded = {side: w.force_n[2] > CONTACT_THRESHOLD_N
                  for side, w in s.sole_wrenches.items()}
        self.soles.append({side: self.data.oMf[self.rm.sole_frame[side]].translation[:2].copy()
                           for side in ('left', 'right') if loaded[side]})


def sole_patch(ax, center, **kw):
    """Draw a sole rectangle at `center`."""
    corners = fs.sole_corners(center)
    ax.fill(corners[:, 0], corners[:, 1], **kw)


def main() -> None:
    """Run both trials and draw the figure."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--force-n', type=float, default=200.0)
    ap.add_argument('--direction-deg', type=float, default=90.0)
    ap.add_argument('--out', default='docs/report/push_stepping.png')
    args = ap.parse_args()
    sc = scenarios.build('walk', steps=5)
    p = fs.GaitParams(**sc.gait.params)
    t_push = push_time_ns(sc.gait, 3)
    push = trunk_push(args.force_n, args.direction_deg, t_push)
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.8), sharey=True)
    for ax, recovery in zip(axes, (None, RecoveryParams())):
        track = Track(p.com_height_m)
        log = run_trial(sc, pushes=[push], recovery=recovery, observer=track)
        for st in fs.plan_steps(p):
            sole_patch(ax, (st.x_to_m, fs.foot_y(p, st.side)), fill=False, ls='--', ec='0.5')
        for side in ('left', 'right'):
            sole_patch(ax, (0.0, fs.foot_y(p, side)), fill=False, ls='--', ec='0.5')
        seen = {}
        for soles in track.soles:
            for side, xy in soles.items():
                key = (side, tuple(np.round(xy, 2)))
                if key not in seen:
                    seen[key] = xy
                    sole_patch(ax, xy, color='tab:blue' if side == 'left' else 'tab:orange',
                               alpha=0.08)
        xi = np.array(track.xi)
        ax.plot(xi[:, 0], xi[:, 1], 'k-', lw=1, label='capture point ξ (measured)')
        k_end = int(np.searchsorted(track.t, (t_push + push.duration_ns) * 1e-9))
        if k_end < len(track.soles) and track.soles[k_end]:
            pts = np.vstack([fs.sole_corners(c) for c in track.soles[k_end].values()])
            hull = fs.convex_hull(pts)
            ax.fill(hull[:, 0], hull[:, 1], color='tab:green', alpha=0.35,
                    label='support polygon when the push ends')
            ax.plot(*xi[k_end], 'go')
        k_push = int(np.searchsorted(track.t, t_push * 1e-9))
        ax.annotate('push', xi[k_push], xytext=(0, -30), textcoords='offset points',
                    arrowprops={'arrowstyle': '->'})
        per_step = {}
        for j, _, dx, dy, _ in log.recovery_steps:
            per_step[j] = per_step.get(j, np.zeros(2)) + (dx, dy)
        moved = ', '.join(f'step {j + 1} by ({d[0]:+.2f}, {d[1]:+.2f}) m'
                          for j, d in sorted(per_step.items())) or 'none'
        fate = 'fell at %.2f s' % log.fell_at_s if log.fell_at_s else 'walked on'
        name = 'stepping' if recovery else 'none'
        ax.set_title(f'recovery: {name} — {fate}\nfootholds moved: {moved}', fontsize=9)
        ax.set_aspect('equal')
        ax.set_xlabel('x [m]')
        ax.grid(alpha=0.3)
    axes[0].set_ylabel('y [m]')
    axes[1].legend(loc='lower right', fontsize=8)
    fig.suptitle(f'Flat 5-step walk, {args.force_n:g} N for 0.1 s on the trunk at '
                 f'{args.direction_deg:g} deg, mid single support of step 3 (tracking alone); '
                 'dashed: nominal footholds, shaded: soles where they stood', fontsize=9)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f'wrote {args.out}')


if __name__ == '__main__':
    main()
