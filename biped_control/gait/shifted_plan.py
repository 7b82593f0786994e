"""The plan of a step recovery: the nominal gait plus the deviations of moved footholds.

Each `Adjustment` moves one foothold by Δu (world xy) from a decision instant; its effect on the
plan is linear, so adjustments add up:

- soles: the moved foot ramps (quintic) from the decision to its touchdown, the other foot over
  its next swing; every later foothold is shifted by Δu;
- ZMP reference: onto the moved foot over the double support after the touchdown;
- CoM: the cart-table preview servo's response (the nominal's own, `preview_control.track_zmp`)
  from the measured deviation (Δc, Δċ) to the shifted ZMP reference; a foothold moved forward
  by d lowers the CoM by DIP_PER_M d (at most MAX_DIP_M) from the decision to its touchdown and
  raises it again over the next swing, so that the legs reach the longer step;
- joints: whole-body IK (`whole_body_ik.py`, the nominal's own) of the shifted soles and CoM,
  one solve per control period while a shift is under way; a plan is taken only if the IK
  reaches it and its legs keep clear of each other (`leg_clearance.py`) every 50 ms. Once
  both feet and the CoM have moved by the same Δu the joints are the nominal's again (a
  translation on level ground does not change them); the ZMP nominal stays shifted;
- timing: an adjustment may bring its touchdown forward (a `Warp` of the plan's `clock`,
  `plan_clock.py`): everything above is then read at the nominal's time t_n, ahead of the
  trial's, and its CoM deviation holds the CoM at the pendulum's pace through the warp.

Everything here is indexed by the nominal's samples; `step_recovery.py` decides the adjustments
and reads the plan at trial times. Pure numpy + Pinocchio.
"""

from dataclasses import dataclass, field
from typing import List, Optional

from biped_control.dynamics.leg_clearance import LegClearance
from biped_control.dynamics.robot_model import RobotModel
from biped_control.gait import footsteps as fs
from biped_control.gait.nominal import FIXED_JOINTS_RAD, left_load_fraction, NominalGait
from biped_control.gait.plan_clock import PlanClock, Warp, warp_com_deviation
from biped_control.gait.preview_control import GRAVITY_M_S2, preview_gains, track_zmp
from biped_control.gait.whole_body_ik import TaskTargets, WholeBodyIK
from biped_sim.model import description as desc
import numpy as np

#: How long after the step that follows the adjusted one the CoM deviation is planned [s]: the
#: preview servo settles well within it (its tail is checked by `settle_error_m`).
SETTLE_S = 1.5
#: The largest IK task residual of a plan that is followed.
IK_TOLERANCE = 1e-6
#: How often along a new plan its reach is checked before it is taken [s].
REACH_CHECK_S = 0.05
#: The least gap between the legs' collision shapes along a plan that is taken [m]: the
#: simulation does not collide the robot with itself, a robot would. (The feet's boxes are the
#: sole's width: feet side by side need more than `StepLimits.min_width_m` + this.)
LEG_CLEARANCE_M = 0.01
#: A foothold moved forward by d lowers the CoM by DIP_PER_M d (at most MAX_DIP_M) until the
#: next step: the legs reach further.
DIP_PER_M = 0.4
MAX_DIP_M = 0.08


@dataclass
class Adjustment:
    """One adjusted step and the plan's deviation it implies (arrays from sample `k0`)."""

    step: int                          # index in the gait's steps
    k0: int                            # sample of the decision
    du_m: np.ndarray                   # (2,) foothold shift, world xy
    com: np.ndarray                    # (H, 2, 3) CoM deviation (c, c', c'') per axis
    k_settled: int                     # from here on the joints are the nominal's
    com_final_m: np.ndarray            # (2,) the CoM deviation after the array: the shift
    xi_error_m: np.ndarray = field(default_factory=lambda: np.zeros(2))   # Δξ at the decision
    warp: Optional[Warp] = None        # the touchdown brought forward (`plan_clock.py`)


def quintic_ramp(t: float, t0: float, t1: float):
    """Return (s, ṡ, s̈) of the quintic 0 → 1 over [t0, t1] (flat at both ends)."""
    if t <= t0:
        return 0.0, 0.0, 0.0
    if t >= t1:
        return 1.0, 0.0, 0.0
    d = t1 - t0
    s = (t - t0) / d
    return (s**3 * (10 - 15 * s + 6 * s**2), 30 * s**2 * (1 - s)**2 / d,
            60 * s * (1 - s) * (1 - 2 * s) / d**2)


class ShiftedPlan:
    """The nominal gait and the adjustments made to it (model and IK data of its own)."""

    def __init__(self, gait: NominalGait, rm: Optional[RobotModel] = None):
        """Rebuild the gait's footstep plan, sole and CoM trajectories from its parameters.

        Raises:
            ValueError: if the gait carries no generation parameters.
        """
        if not gait.params:
            raise ValueError('step recovery needs the gait parameters stored with the nominal')
        self.gait = gait
        self.p = fs.GaitParams(**gait.params)
        self.steps = fs.plan_steps(self.p)
        self.dt_s = float(gait.t[1] - gait.t[0])
        self.soles = fs.sole_trajectories(gait.t, self.steps, self.p)
        com = gait.com[:, :2]
        com_v = np.gradient(com, self.dt_s, axis=0, edge_order=2)
        self.com = (com, com_v, np.gradient(com_v, self.dt_s, axis=0, edge_order=2))
        self.gains = preview_gains(self.dt_s, self.p.com_height_m, self.p.preview_horizon_s)
        self.rm = rm if rm is not None else RobotModel()
        self.ik = WholeBodyIK(self.rm, FIXED_JOINTS_RAD)
        self.clearance = LegClearance(self.rm)
        self.adjustments: List[Adjustment] = []
        self.clock = PlanClock()           # the nominal's time of each trial time
        self.ik_failures = 0               # periods the plan's pose was out of reach
        self._q_ik = None

    def reset(self) -> None:
        """Forget every adjustment (the nominal as it is)."""
        self.adjustments = []
        self.clock.reset()
        self._q_ik = None

    def sample(self, t_s: float) -> int:
        """Return the gait's sample index of time `t_s` [s] (held at its ends, as the nominal)."""
        k = int(round((t_s - self.gait.t[0]) / self.dt_s))
        return min(max(k, 0), self.gait.t.size - 1)

    def step_index(self, t_s: float) -> Optional[int]:
        """Return the index of the step whose single support holds `t_s`, else None."""
        for j, st in enumerate(self.steps):
            if st.liftoff_s <= t_s < st.touchdown_s:
                return j
        return None

    def com_offset(self, k: int) -> np.ndarray:
        """Return the plan's CoM deviation (2, 3) at sample `k`: per axis (c, c', c'')."""
        out = np.zeros((2, 3))
        for a in self.adjustments:
            if k >= a.k0:
                i = k - a.k0
                if i < a.com.shape[0]:
                    out += a.com[i]
                else:
                    out[:, 0] += a.com_final_m
        return out

    def sole_offset(self, side: str, t_s: float) -> np.ndarray:
        """Return a sole's shift (3, 2): (position, velocity, acceleration) in world xy."""
        out = np.zeros((3, 2))
        for a in self.adjustments:
            st = self.steps[a.step]
            if side == st.side:
                t0, t1 = self.gait.t[a.k0], st.touchdown_s
            elif a.step + 1 < len(self.steps):
                nxt = self.steps[a.step + 1]
                t0, t1 = nxt.liftoff_s, nxt.touchdown_s
            else:
                continue        # the last step: the other foot never moves again
            out += np.outer(quintic_ramp(t_s, t0, t1), a.du_m)
        return out

    def zmp_reference_offset(self, t_s: float) -> np.ndarray:
        """Return the shift (2,) of the planned ZMP: onto the moved foot after its touchdown."""
        out = np.zeros(2)
        for a in self.adjustments:
            st = self.steps[a.step]
            weight = 1.0 if a.step + 1 < len(self.steps) else 0.5   # the last: between feet
            out += weight * quintic_ramp(t_s, st.touchdown_s, st.end_s)[0] * a.du_m
        return out

    def settle_error_m(self) -> float:
        """Return how far the planned CoM deviations end from their shift [m] (should be ~0)."""
        return max((float(np.max(np.abs(a.com[-1, :, 0] - a.com_final_m)))
                    for a in self.adjustments), default=0.0)

    def plan_state(self, k: int, stance: str, rate: float = 1.0):
        """Return the plan's CoM relative to the stance sole, and its velocity (world xy).

        `rate` is the clock's (ṫ_n, `plan_clock.py`): the velocity is in trial time.
        """
        off = self.com_offset(k)
        sole = self.soles[stance][0][k, :2] + self.sole_offset(stance, self.gait.t[k])[0]
        return self.com[0][k] + off[:, 0] - sole, rate * (self.com[1][k] + off[:, 1])

    def take(self, adj: Adjustment) -> bool:
        """Add `adj` if along its `course` the IK reaches the plan and the legs keep clear.

        Clear: LEG_CLEARANCE_M apart (a narrow step could cross them). Its warp, if any, joins
        the clock (the course is checked on the nominal's time).

        Returns:
            Whether it was added.
        """
        if adj.warp is not None:
            self.clock.add(adj.warp)          # raises on a bad warp, before anything changed
        self.adjustments.append(adj)
        for _, q, res in self.course(adj):
            if not (res < IK_TOLERANCE and self.clearance.least_m(q) >= LEG_CLEARANCE_M):
                self.adjustments.pop()
                if adj.warp is not None:
                    self.clock.warps.pop()
                return False
        return True

    def course(self, adj: Adjustment):
        """Yield (sample, IK configuration (25), residual) of the plan every REACH_CHECK_S.

        From `adj`'s decision until it settles (and its last sample); the plan as it stands
        (`adj` among its adjustments).
        """
        g = self.gait
        stride = max(1, int(round(REACH_CHECK_S / self.dt_s)))
        last = min(g.t.size, adj.k_settled)
        q = None
        for k in list(range(adj.k0, last, stride)) + [last - 1]:
            com_off = self.com_offset(k)
            q, res = self.ik.solve(self._warm_start(k, com_off) if q is None else q,
                                   self.targets(k, float(g.t[k]), com_off))
            yield k, q, res

    def _warm_start(self, k: int, com_off: np.ndarray) -> np.ndarray:
        """Return the nominal's configuration at sample `k`, its base moved with the CoM."""
        base = self.gait.base_pose[k].copy()
        base[:2] += com_off[:, 0]
        return np.concatenate([base, self.gait.q[k]])

    def new_adjustment(self, j: int, k0: int, du: np.ndarray, dc: np.ndarray,
                       dcd: np.ndarray, warp: Optional[Warp] = None) -> Adjustment:
        """Return the adjustment of step `j` by `du`, its CoM deviation planned from (dc, dcd).

        With a `warp` (its touchdown brought forward) the CoM keeps the pendulum's pace through
        it (`plan_clock.warp_com_deviation`).
        """
        t = self.gait.t
        last = self.steps[min(j + 1, len(self.steps) - 1)]
        k_end = min(t.size, int(round((last.end_s + SETTLE_S - t[0]) / self.dt_s)) + 1)
        st = self.steps[j]
        weight = 1.0 if j + 1 < len(self.steps) else 0.5
        ramp = np.array([quintic_ramp(tk, st.touchdown_s, st.end_s)[0] for tk in t[k0:k_end]])
        com = np.stack([track_zmp(self.gains, weight * du[i] * ramp,
                                  np.array([dc[i], dcd[i], 0.0])) for i in range(2)], axis=1)
        if warp is not None:
            com = com + warp_com_deviation(self.com, t, k0, k_end, warp,
                                           sum(w.lead_s for w in self.clock.warps), self.gains)
        # After the last step the feet stay apart by du: the joints never return to the nominal.
        settled = k_end if j + 1 < len(self.steps) else t.size + 1
        return Adjustment(j, k0, du, com, settled, weight * du, warp=warp)

    # The reference.

    def active_at(self, t_s: float) -> bool:
        """Return whether a shift is under way at time `t_s` on the nominal's clock."""
        return self.active(self.sample(t_s))

    def active(self, k: int) -> bool:
        """Return whether sample `k` needs the IK (a shift is under way)."""
        return any(k < a.k_settled for a in self.adjustments)

    def reference(self, k: int, rate: float = 1.0, rate_dot: float = 0.0):
        """Return the plan at sample `k`: (q, qd, qdd) of the 18 joints, ZMP [m], left share.

        None while no adjustment was made (the nominal holds as it is). The joints' rates are
        in the nominal's time; the ZMP is that of the CoM's acceleration in trial time, with the
        clock's `rate` and `rate_dot` (`plan_clock.py`).
        """
        if not self.adjustments:
            return None
        g = self.gait
        t_s = float(g.t[k])
        com_off = self.com_offset(k)
        extra_acc = com_off[:, 2]
        if rate != 1.0 or rate_dot != 0.0:
            extra_acc = ((self.com[2][k] + com_off[:, 2]) * rate**2
                         + (self.com[1][k] + com_off[:, 1]) * rate_dot - self.com[2][k])
        zmp = g.zmp_nominal[k] + com_off[:, 0] - self.p.com_height_m / GRAVITY_M_S2 * extra_acc
        shifted = {s: self.soles[s][0][k, :2] + self.sole_offset(s, t_s)[0]
                   for s in ('left', 'right')}
        zmp_ref = g.zmp_reference[k] + self.zmp_reference_offset(t_s)
        share = float(left_load_fraction(zmp_ref[None], shifted['left'][None],
                                         shifted['right'][None])[0])
        if not self.active(k):
            self._q_ik = None
            return g.q[k], g.qd[k], g.qdd[k], zmp, share
        tgt = self.targets(k, t_s, com_off)
        if self._q_ik is None:
            self._q_ik = self._warm_start(k, com_off)
        q, res = self.ik.solve(self._q_ik, tgt)
        if not res < IK_TOLERANCE:
            # Checked along the plan when it was made, so only between the checked samples:
            # hold the last reachable pose.
            self.ik_failures += 1
            return (self._q_ik[7:], np.zeros(desc.NUM_JOINTS), np.zeros(desc.NUM_JOINTS), zmp,
                    share)
        self._q_ik = q
        v = self.ik.velocity(q, tgt)
        a = self.ik.acceleration(q, v, tgt)
        return q[7:], v[6:], a[6:], zmp, share

    def targets(self, k: int, t_s: float, com_off: np.ndarray) -> TaskTargets:
        """Return the IK targets of the plan at sample `k`."""
        pos, vel, acc = {}, {}, {}
        for s in ('left', 'right'):
            off = self.sole_offset(s, t_s)
            p0, v0, a0 = (self.soles[s][i][k].copy() for i in range(3))
            p0[:2] += off[0]
            v0[:2] += off[1]
            a0[:2] += off[2]
            pos[s], vel[s], acc[s] = p0, v0, a0
        dz = self.com_dip(t_s)
        return TaskTargets(pos, vel, acc,
                           np.r_[self.com[0][k] + com_off[:, 0], self.p.com_height_m + dz[0]],
                           np.r_[self.com[1][k] + com_off[:, 1], dz[1]],
                           np.r_[self.com[2][k] + com_off[:, 2], dz[2]])

    def com_dip(self, t_s: float) -> np.ndarray:
        """Return the CoM height's change (z, z', z'') [m]: lower during a lengthened step."""
        out = np.zeros(3)
        for a in self.adjustments:
            h = DIP_PER_M * max(float(a.du_m[0]), 0.0)
            if h <= 0.0:
                continue
            st = self.steps[a.step]
            out -= h * np.array(quintic_ramp(t_s, self.gait.t[a.k0], st.touchdown_s))
            if a.step + 1 < len(self.steps):
                nxt = self.steps[a.step + 1]
                out += h * np.array(quintic_ramp(t_s, nxt.liftoff_s, nxt.touchdown_s))
        if out[0] < -MAX_DIP_M:
            return np.array([-MAX_DIP_M, 0.0, 0.0])      # held at the lowest
        return out
