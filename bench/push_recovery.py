"""The largest 0.1 s push on the trunk the walk survives, in 8 directions, per case.

    .venv/bin/python bench/push_recovery.py [--steps 5] [--push-step 3] [--push-at-s S]
        [--directions 0,45,...] [--weights W]
        [--cases tracking,fuzzy] [--recovery none,stepping] [--max-force-n 1200]
        [--resolution-n 20] [--workers N] [--recovery-param NAME=VALUE ...]
        [--trace FORCE_N DIRECTION_DEG [--contacts]] [--true-com-velocity]

A flat `walk` of `--steps` steps; in the middle of the single support of step `--push-step`
(counted from 1) the trunk is pushed for 0.1 s (`biped_sim.physics.push`, the force in the
trunk's axes: 0 deg forward, 90 deg towards the robot's left); `--push-at-s S` pushes S seconds
after that step's liftoff instead (its single support lasts 0.6 s, the double support after it
0.15 s). `--directions` lists the directions [deg] (every 45 by default). Per direction and case, a
bisection over the magnitude finds the largest push after which the walk ends without a fall.
Cases: tracking, the fuzzy posture compensator and, with `--weights` (e.g.
report/garic_weights_posture.npz from `make experiment`), trained GARIC; each without and with
balance recovery by stepping (`gait.step_recovery`; `--recovery-param adapt_timing=false` and
the like set `RecoveryParams` fields). Prints a Markdown table and which side the stance foot
was on. `--trace F D` runs one push instead (the first of `--cases`, with stepping) and prints
when it fell and every foothold the recovery moved, with how much earlier it landed; with
`--contacts` also each step's first contact and where its sole ends against the plan, and the
trunk's pitch through its swing.
`--true-com-velocity` gives the recovery the simulator's true CoM velocity instead of its
estimate (`true_com_velocity.py`).
"""

import argparse
from dataclasses import dataclass, field, replace
import time
from typing import Dict, Optional

from biped_control.gait import footsteps as fs
from biped_control.gait import scenarios
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.study import cases
from biped_control.study.overrides import parse_override
from biped_control.study.parallel import default_workers, map_ordered
from biped_sim.model.transforms import rotation_from_quat
from biped_sim.physics.push import Push
from biped_sim.physics.sim_config import SimConfig
from biped_sim.physics.sole_wrench import CONTACT_THRESHOLD_N
import numpy as np
import true_com_velocity

DIRECTIONS_DEG = tuple(range(0, 360, 45))
PUSH_NS = 100_000_000


def push_time_ns(gait, step: int, after_liftoff_s: Optional[float] = None) -> int:
    """Return when to push [ns of sim time, on a control period] in step `step` (1-based).

    The middle of its single support, or `after_liftoff_s` [s] after its liftoff.
    """
    single = gait.stance != fs.DSP
    starts = np.flatnonzero(single & ~np.r_[False, single[:-1]])
    ends = np.flatnonzero(single & ~np.r_[single[1:], False])
    if step > len(starts):
        raise ValueError(f'the walk has {len(starts)} single supports, not {step}')
    t_s = (gait.t[(starts[step - 1] + ends[step - 1]) // 2] if after_liftoff_s is None
           else gait.t[starts[step - 1]] + after_liftoff_s)
    period_ns = SimConfig().control_period_ns
    return int(round(t_s * 1e9 / period_ns)) * period_ns


def trunk_push(force_n: float, direction_deg: float, start_ns: int) -> Push:
    """Return a horizontal push on the trunk, `direction_deg` from its x axis towards its y."""
    a = np.radians(direction_deg)
    return Push('trunk', (force_n * np.cos(a), force_n * np.sin(a), 0.0), (0.0, 0.0, 0.0),
                start_ns, PUSH_NS)


@dataclass
class Search:
    """One bisection: a case, a direction, the walk and the bounds."""

    case: str
    weights: Optional[str]
    direction_deg: float
    steps: int
    push_step: int
    max_force_n: float
    resolution_n: float
    recovery: str = 'none'
    recovery_params: Dict[str, object] = field(default_factory=dict)
    true_velocity: bool = False
    push_at_s: Optional[float] = None      # after the push step's liftoff (None: its middle)

    def trial(self, force_n: float, observer=None) -> cases.TrialResult:
        """Return the walk with a push of `force_n` (`observer(sim)` after every period)."""
        if self.true_velocity:
            true_com_velocity.install()
        sc = scenarios.build('walk', steps=self.steps)
        push = trunk_push(force_n, self.direction_deg,
                          push_time_ns(sc.gait, self.push_step, self.push_at_s))
        comp = cases.make_compensator(self.case, cases.load_rules(), 0, self.weights)
        recovery = (replace(RecoveryParams(), **self.recovery_params)
                    if self.recovery == 'stepping' else None)
        return cases.run(self.case, sc, (0.0, 0.0), 0, comp, pushes=[push], recovery=recovery,
                         observer=observer)

    def survives(self, force_n: float) -> bool:
        """Return whether the walk ends without a fall after a push of `force_n`."""
        return not self.trial(force_n).fell

    def run(self) -> float:
        """Return the largest survived force [N] (within the resolution)."""
        lo, hi = 0.0, self.max_force_n
        if self.survives(hi):
            return hi
        while hi - lo > self.resolution_n:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.survives(mid) else (lo, mid)
        return lo


def recovery_param(item: str):
    """Return (name, value) of a `--recovery-param NAME=VALUE` (`study.overrides`)."""
    return parse_override(RecoveryParams, item, '--recovery-param')


class Contacts:
    """An observer of the soles' contacts and the trunk's pitch, period by period."""

    def __init__(self):
        """Start empty."""
        self.rows = []          # (sim time [s], {side: (loaded, sole x [m])}, trunk pitch [deg])

    def __call__(self, sim) -> None:
        """Record the state after a period."""
        s = sim.state()
        rot = rotation_from_quat(s.trunk_quat_world_xyzw)
        self.rows.append((s.t_s, {side: (w.force_n[2] > CONTACT_THRESHOLD_N,
                                         float(w.sole_position_world_m[0]))
                                  for side, w in s.sole_wrenches.items()},
                          float(np.degrees(np.arctan2(rot[0, 2], rot[2, 2])))))

    def report(self, gait, moved) -> None:
        """Print, per step, its first contact and where the sole ends, against the plan.

        `moved`: `TrialResult.recovery_steps`; a step's planned foothold is the nominal's moved
        by its own and every earlier step's shifts (the later footholds move with them).
        """
        steps = fs.plan_steps(fs.GaitParams(**gait.params))
        print('| step | planned touchdown [s] | first contact [s] | at x [m] | x before the next '
              'liftoff [m] | planned x [m] | trunk pitch in the swing [deg] |')
        print('| --- | --- | --- | --- | --- | --- | --- |')
        for j, st in enumerate(steps):
            plan_x = st.x_to_m + sum(dx for k, _, dx, _, _ in moved if k <= j)
            swing = [r for r in self.rows if st.liftoff_s + 0.02 <= r[0] < st.end_s]
            touch = next((r for r in swing if r[1][st.side][0]), None)
            pitch = [r[2] for r in swing if r[0] < st.touchdown_s]
            if touch is None or not pitch:
                continue
            first_x, last_x = touch[1][st.side][1], swing[-1][1][st.side][1]
            print(f'| {j + 1} | {st.touchdown_s:.3f} | {touch[0]:.3f} | {first_x:.3f} '
                  f'| {last_x:.3f} | {plan_x:.3f} | '
                  f'{min(pitch):+.1f} to {max(pitch):+.1f} |')


def trace(args) -> None:
    """Print one push's outcome and the footholds the recovery moved."""
    force_n, direction_deg = args.trace
    case = args.cases.split(',')[0]
    search = Search(case, args.weights if case == 'garic' else None, direction_deg, args.steps,
                    args.push_step, args.max_force_n, args.resolution_n, 'stepping',
                    dict(args.recovery_param), args.true_com_velocity, args.push_at_s)
    contacts = Contacts() if args.contacts else None
    r = search.trial(force_n, contacts)
    truth = true_com_velocity.LABEL if args.true_com_velocity else ''
    when = '' if args.push_at_s is None else f' {args.push_at_s:g} s after the liftoff'
    print(f'{case}, stepping {dict(args.recovery_param)}{truth}, {force_n:g} N at '
          f'{direction_deg:g} deg{when}: '
          + (f'fell at {r.fell_at_s:.2f} s' if r.fell else 'walked on'))
    print('| step | decided at [s, nominal clock] | moved x / y [m] | touchdown earlier by [s] |')
    print('| --- | --- | --- | --- |')
    for step, t_s, dx, dy, lead in r.recovery_steps:
        print(f'| {step + 1} | {t_s:.3f} | {dx:+.3f} / {dy:+.3f} | {lead:.3f} |')
    if contacts is not None:
        print()
        contacts.report(scenarios.build('walk', steps=args.steps).gait, r.recovery_steps)


def run_search(search: Search) -> float:
    """Run one bisection (for the worker pool)."""
    return search.run()


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=int, default=5)
    ap.add_argument('--push-step', type=int, default=3)
    ap.add_argument('--push-at-s', type=float, default=None,
                    help="seconds after the push step's liftoff (default: mid single support)")
    ap.add_argument('--directions', default=','.join(str(d) for d in DIRECTIONS_DEG),
                    help='push directions [deg, 0 forward, 90 to the left]')
    ap.add_argument('--weights', help='trained GARIC weights (posture) for the garic case')
    ap.add_argument('--max-force-n', type=float, default=1200.0)
    ap.add_argument('--resolution-n', type=float, default=20.0)
    ap.add_argument('--workers', type=int, default=default_workers())
    ap.add_argument('--cases', default='tracking,fuzzy', help='tracking, fuzzy (and garic)')
    ap.add_argument('--recovery', default='none,stepping', help='none, stepping or both')
    ap.add_argument('--recovery-param', type=recovery_param, action='append', default=[],
                    metavar='NAME=VALUE', help='a RecoveryParams field (repeatable)')
    ap.add_argument('--trace', type=float, nargs=2, metavar=('FORCE_N', 'DIRECTION_DEG'),
                    help='one push: its fall time and the footholds moved')
    ap.add_argument('--contacts', action='store_true',
                    help="with --trace: each step's first contact and the trunk's pitch")
    true_com_velocity.add_flag(ap)
    args = ap.parse_args()
    # The scenario's own gait: the bound follows its step time.
    step_s = fs.GaitParams(**scenarios.build('walk', steps=args.steps).gait.params).step_time_s
    if args.push_at_s is not None and not 0.0 <= args.push_at_s < step_s:
        ap.error(f'--push-at-s must be in [0, {step_s:g}) s after the liftoff, '
                 f'not {args.push_at_s:g}')
    if args.trace:
        trace(args)
        return
    names = args.cases.split(',') + (['garic'] if args.weights else [])
    labels = [(c, r) for c in names for r in args.recovery.split(',')]
    directions = [float(d) for d in args.directions.split(',')]
    searches = [Search(case, args.weights if case == 'garic' else None, d, args.steps,
                       args.push_step, args.max_force_n, args.resolution_n, rec,
                       dict(args.recovery_param), args.true_com_velocity, args.push_at_s)
                for case, rec in labels for d in directions]
    sc = scenarios.build('walk', steps=args.steps)
    t_push = push_time_ns(sc.gait, args.push_step, args.push_at_s)
    k = int(np.argmin(np.abs(sc.gait.t - t_push * 1e-9)))
    stance = fs.STANCE_NAME.get(int(sc.gait.stance[k]), 'double')
    when = ('mid single support' if args.push_at_s is None
            else f'{args.push_at_s:g} s after the liftoff')
    t0 = time.monotonic()
    found = list(map_ordered(run_search, searches, args.workers))
    print(f'Flat {args.steps}-step walk, 0.1 s push on the trunk at t = {t_push * 1e-9:.3f} s '
          f'({when} of step {args.push_step}, {stance} stance); largest survived '
          f'force [N], bisection to {args.resolution_n:g} N up to {args.max_force_n:g} N'
          f'{f", recovery {dict(args.recovery_param)}" if args.recovery_param else ""}'
          f'{true_com_velocity.LABEL if args.true_com_velocity else ""}'
          f' ({time.monotonic() - t0:.0f} s, {args.workers} workers):\n')
    print('| case | recovery | ' + ' | '.join(f'{d:g} deg' for d in directions) + ' |')
    print('| --- | --- |' + ' --- |' * len(directions))
    for i, (case, rec) in enumerate(labels):
        row = found[i * len(directions):(i + 1) * len(directions)]
        print(f'| {case} | {rec} | ' + ' | '.join(f'{f:.0f}' for f in row) + ' |')


if __name__ == '__main__':
    main()
