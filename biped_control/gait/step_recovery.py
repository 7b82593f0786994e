"""Balance recovery by stepping: the next foothold moved where the capture point goes.

The tracking law follows a nominal planned off-line; after a push the robot's capture point
(`capture_point.py`) runs away from the nominal's, and no ankle torque inside the sole can bring
it back once the deviation exceeds what the sole's ZMP can absorb before touchdown. Then the
swing foot must land elsewhere. At each control period of a single support, with the deviation
of the capture point from the plan's (the nominal and the adjustments so far), Δξ (stance-sole
relative, world axes), and τ the time left to touchdown:

- lean: the CoM deviation low-passed over LEAN_TIME_S (a slope's, a steady posture offset) is
  held by the sole: it is left out of Δξ and out of the sole's reach d (half the sole less
  `sole_margin_m`); the rest and its rate are low-passed over XI_FILTER_S;
- trigger: with the ZMP at the sole's reach the capture point would still be off by
  |Δξ| e^{ωτ} − d (e^{ωτ} − 1) > `step_threshold_m` at touchdown, on an axis, more than
  `lock_time_s` before it, and `min_interval_s` after the last adjustment;
- the step: the foothold moves by Δu = Δξ e^{ωτ} on those axes (where the capture point will be
  at touchdown over the stance sole's centre; Englsberger et al. 2015), bounded by the legs'
  reach (`capture_point.clip_step`); every later foothold moves by the same Δu, so the walk goes
  on along a parallel line;
- the timing (`adapt_timing`, on by default; after Khadiv et al. 2016): where the legs cannot
  reach that foothold, the touchdown comes earlier, at the latest τ' ≥ `limits.min_time_s` whose
  foothold they reach (else the τ' that comes nearest) and whose clock stays within
  `max_clock_rate` and `max_clock_rate_dot` (`plan_clock.gentlest_warp`: how fast the tracking
  loop can follow a swing sped up). Landing at τ', the measured capture point is the plan's
  after τ' of the nominal, ξ_plan(t_n + τ'), plus the deviation grown to Δξ e^{ωτ'}, where the
  plan expects ξ_plan(touchdown): the foot moves by Δξ e^{ωτ'} on the axes that need it plus
  ξ_plan(t_n + τ') − ξ_plan(touchdown) on every axis (zero for τ' = τ). The plan's clock runs
  ahead to the new touchdown while its CoM keeps the pendulum's pace (`plan_clock.py`); at most
  one timing change per step, on the `timing_readings`-th reading of that step that calls for
  one (by default the first; a clock run ahead is not taken back, while a foothold is moved
  again by the next reading: waiting for a second, measured, is neither better nor worse).
  Measured, it raises the push towards the stance side above 200 N (bench/RESULTS.md, "Push
  recovery");
- the plan (`shifted_plan.py`): the CoM deviation follows the preview servo from the measured
  one, so the reference accepts the push's motion instead of the tracking loop fighting it with
  the ankle; the joints come from whole-body IK while the shift is under way.

Times are the trial's; the plan reads the nominal at its clock's time. Pure numpy + Pinocchio.
"""

from dataclasses import dataclass
from typing import Dict, List, Optional

from biped_control.dynamics.robot_model import RobotModel
from biped_control.gait import footsteps as fs
from biped_control.gait.capture_point import clip_step, omega_rad_s, StepLimits
from biped_control.gait.nominal import NominalGait
from biped_control.gait.plan_clock import gentlest_warp, trial_derivatives
from biped_control.gait.shifted_plan import Adjustment, REACH_CHECK_S, ShiftedPlan
from biped_sim.model import description as desc
import numpy as np
import pinocchio as pin

RECOVERY_MODES = ('none', 'stepping')
#: A foothold shift smaller than this is not made [m].
MIN_SHIFT_M = 0.002
#: The lean (a slope's, a steady posture offset) is the CoM deviation low-passed over this [s].
LEAN_TIME_S = 0.5
#: The capture-point deviation and its rate are low-passed over this [s].
XI_FILTER_S = 0.02
#: The least lead of an earlier touchdown (the first time tried is this much earlier) [s].
MIN_LEAD_S = 0.01
#: Earlier touchdown times tried between the nominal's and `StepLimits.min_time_s`.
TIMING_CANDIDATES = 12
#: The finite-difference step of a reference offset's CoM rate [s].
OFFSET_RATE_STEP_S = 0.01


@dataclass(frozen=True)
class RecoveryParams:
    """When a step is adjusted and how far it may go."""

    step_threshold_m: float = 0.03     # least capture-point error the sole cannot absorb [m]
    sole_margin_m: float = 0.03        # the ZMP the ankle can still reach: half-sole less this
    lock_time_s: float = 0.12          # no adjustment this close to touchdown [s]
    min_interval_s: float = 0.05       # between two adjustments [s]
    adapt_timing: bool = True          # an earlier touchdown where the foothold is out of reach
    timing_readings: int = 1           # on the n-th reading of one step that calls for it
    max_clock_rate: float = 1.5        # the nominal's clock at most this fast (the swing's pace)
    max_clock_rate_dot: float = 4.0    # and its rate changing at most this fast [1/s]
    limits: StepLimits = StepLimits()


class LowPass:
    """First-order low-pass of an array sampled at irregular times; the first value as it is."""

    def __init__(self, time_constant_s: float):
        """Filter over `time_constant_s` [s]."""
        self.time_constant_s = time_constant_s
        self.reset()

    def reset(self) -> None:
        """Forget the state."""
        self.value = self._t_s = None

    def __call__(self, t_s: float, x: np.ndarray) -> np.ndarray:
        """Return the filtered value after the sample `x` at `t_s` [s] (a copy)."""
        x = np.asarray(x, float)
        if self.value is None or not self.time_constant_s > 0.0:
            self.value = x.copy()
        else:
            dt = min(max(t_s - self._t_s, 0.0), self.time_constant_s)
            self.value = self.value + dt / (self.time_constant_s + dt) * (x - self.value)
        self._t_s = t_s
        return self.value.copy()


class StepRecovery:
    """Decides step adjustments from the measured state; `plan` holds them."""

    def __init__(self, gait: NominalGait, params: RecoveryParams = RecoveryParams(),
                 rm: Optional[RobotModel] = None):
        """Build the plan of `gait` (raises ValueError without its generation parameters)."""
        self.plan = ShiftedPlan(gait, rm)
        self.params = params
        self.gait, self.p, self.dt_s = gait, self.plan.p, self.plan.dt_s
        self.omega = omega_rad_s(self.p.com_height_m)
        self.rm = self.plan.rm
        self.data = self.rm.new_data()
        length, width = desc.sole_size_m()
        self.reach_m = np.array([length / 2, width / 2]) - params.sole_margin_m
        self.refused = 0                   # adjustments the legs could not reach
        # The lean the sole holds; the rest of the deviation and its rate: the rates of the
        # stance-foot model alternate sign for a few periods after an impact or a sudden
        # joint deviation, and unfiltered each period moved the foot the other way.
        self._lean = LowPass(LEAN_TIME_S)
        self._deviation = LowPass(XI_FILTER_S)
        self._offset_lean = LowPass(LEAN_TIME_S)     # the reference offset's share of the lean
        self.reset()

    def reset(self) -> None:
        """Forget every adjustment and observation (a new episode walks the nominal again)."""
        self.plan.reset()
        self._retry_after_s = -np.inf
        self._timing_calls: Dict[int, int] = {}      # step: readings that called for a timing
        self._lean.reset()
        self._deviation.reset()
        self._offset_lean.reset()

    @property
    def adjustments(self) -> List[Adjustment]:
        """Return the adjustments made so far."""
        return self.plan.adjustments

    @property
    def ik_failures(self) -> int:
        """Return the periods whose planned pose the IK could not reach."""
        return self.plan.ik_failures

    def nominal_time(self, t_s: float) -> float:
        """Return the nominal's time [s] at trial time `t_s` (later once a step came early)."""
        return self.plan.clock.nominal_time(t_s)

    def reference(self, k: int):
        """Return the plan at sample `k` (`ShiftedPlan.reference`; None: the nominal's)."""
        return self.plan.reference(k)

    def reference_at(self, t_s: float):
        """Return the plan at trial time `t_s`, its rates in trial time (None: the nominal's)."""
        t_n, rate, rate_dot = self.plan.clock.rates(t_s)
        plan = self.plan.reference(self.plan.sample(t_n), rate, rate_dot)
        if plan is None:
            return None
        q, qd, qdd, zmp, share = plan
        qd, qdd = trial_derivatives(qd, qdd, rate, rate_dot)
        return q, qd, qdd, zmp, share

    def active_at(self, t_s: float) -> bool:
        """Return whether a shift is under way at trial time `t_s` [s]."""
        return self.plan.active_at(self.nominal_time(t_s))

    def _measured_state(self, q: np.ndarray, v: np.ndarray, stance: str):
        """Return the measured CoM relative to the stance sole, and its velocity (world xy)."""
        model, data = self.rm.model, self.data
        pin.centerOfMass(model, data, q, v)
        pin.updateFramePlacements(model, data)
        sole = data.oMf[self.rm.sole_frame[stance]].translation
        return data.com[0][:2] - sole[:2], data.vcom[0][:2].copy()

    def _offset_state(self, q: np.ndarray, q_ref: np.ndarray, offset, stance: str):
        """Return the CoM shift relative to the stance sole that a reference offset makes.

        (position, rate) [m, m/s, world xy]: the CoM of the joints `q_ref` + dq0 against that of
        `q_ref`, with the measured base orientation of `q`; the rate by a finite difference
        along dq0_dot.
        """
        dq, dqd = (np.asarray(a, float) for a in offset)
        model, data, sole = self.rm.model, self.data, self.rm.sole_frame[stance]

        def com_m(joints: np.ndarray) -> np.ndarray:
            x = q.copy()
            x[7:] = joints
            pin.centerOfMass(model, data, x)
            pin.updateFramePlacements(model, data)
            return data.com[0][:2] - data.oMf[sole].translation[:2]

        base, shifted = com_m(q_ref), com_m(q_ref + dq)
        ahead = com_m(q_ref + dq + OFFSET_RATE_STEP_S * dqd)
        return shifted - base, (ahead - shifted) / OFFSET_RATE_STEP_S

    def update(self, t_s: float, q: np.ndarray, v: np.ndarray, stance: str,
               single: bool = True, offset=None,
               q_ref: Optional[np.ndarray] = None) -> Optional[Adjustment]:
        """Observe the measured state and decide on a step adjustment; return it if made.

        Args:
            t_s: trial time [s] (the nominal's own until a touchdown comes early).
            q: Pinocchio configuration (25) of the measured state (base from the IMU, any base
                position: only positions relative to the stance sole are used).
            v: Pinocchio velocity (24), the tracking law's (`dynamics/base_velocity.py`).
            stance: the model's stance foot, 'left' or 'right'.
            single: whether the support is single (only then may a step move; the lean is
                observed in every call).
            offset: (dq0, dq0_dot), (18,) each: reference offsets the robot follows besides
                the plan (the posture compensator's), or None. The CoM shift they make is
                intended, not a deviation; only the lean (which the sole holds) keeps it.
            q_ref: (18,) the joint reference the offsets are added to (needed with `offset`).
        """
        t_n, rate, _ = self.plan.clock.rates(t_s)
        k = self.plan.sample(t_n)
        rel_m, vel_m = self._measured_state(q, v, stance)
        rel_p, vel_p = self.plan.plan_state(k, stance, rate)
        lean = self._lean(t_s, rel_m - rel_p)
        if offset is None or q_ref is None:
            dc, dcd = self._deviation(t_s, np.stack([rel_m - rel_p - lean, vel_m - vel_p]))
        else:
            # The lean is the CoM's steady offset from the plan, the offset's share of it
            # included: it takes up the sole's room. What the lean has not yet taken up of
            # the offset's shift, and the shift's rate, the robot was asked to make.
            shift, shift_rate = self._offset_state(q, np.asarray(q_ref, float), offset, stance)
            fresh = shift - self._offset_lean(t_s, shift)
            dc, dcd = self._deviation(t_s, np.stack([rel_m - rel_p - lean - fresh,
                                                     vel_m - vel_p - shift_rate]))
        j = self.plan.step_index(t_n)
        if not single or j is None or fs.OTHER[self.plan.steps[j].side] != stance:
            return None
        warp = self.plan.clock.active_warp(t_s)
        st = self.plan.steps[j]
        tau = warp.end_s - t_s if warp is not None else st.touchdown_s - t_n
        if tau < self.params.lock_time_s or t_s < self._retry_after_s:
            return None
        dxi = dc + dcd / self.omega
        grow = np.exp(self.omega * tau)
        reach = np.maximum(self.reach_m - np.abs(lean), 0.0)
        need = np.abs(dxi) * grow - reach * (grow - 1.0)
        if not np.max(need) > self.params.step_threshold_m:
            return None
        stance_xy = self.plan.soles[stance][0][k, :2] + self.plan.sole_offset(stance, t_n)[0]
        planned = (np.array([st.x_to_m, fs.foot_y(self.p, st.side)])
                   + self.plan.sole_offset(st.side, st.touchdown_s)[0])
        side = 1.0 if stance == 'left' else -1.0

        def plan_xi(t_n_s: float) -> np.ndarray:
            rel, vel = self.plan.plan_state(self.plan.sample(t_n_s), stance)
            return rel + vel / self.omega

        def foothold(tau_new: float) -> np.ndarray:
            # Only the axes the sole cannot absorb move the foot by the deviation; landing
            # earlier, the plan's capture point gets less far on every axis.
            du = np.where(need > 0.0, dxi * np.exp(self.omega * tau_new), 0.0)
            if tau_new < tau:
                du = du + plan_xi(t_n + tau_new) - plan_xi(st.touchdown_s)
            return planned + du

        def out_of_reach(tau_new: float) -> float:
            # On the axes that need the step: the others are only the nominal's own timing.
            u = foothold(tau_new)
            miss = clip_step(u, stance_xy, side, self.params.limits) - u
            return float(np.linalg.norm(miss[need > 0.0]))

        tau_new, new_warp = tau, None
        if self.params.adapt_timing and warp is None:
            tau_new, new_warp = self._touchdown_time(t_s, tau, out_of_reach)
            if new_warp is not None:
                calls = self._timing_calls[j] = self._timing_calls.get(j, 0) + 1
                if calls < self.params.timing_readings:
                    tau_new, new_warp = tau, None      # the foothold alone, this time
        target = clip_step(foothold(tau_new), stance_xy, side, self.params.limits)
        du = target - planned
        if not np.max(np.abs(du)) > MIN_SHIFT_M:
            return None        # the foot is at the legs' limit already
        # The CoM plan accepts the deviation less the lean (which the sole holds) on both axes.
        for scale in (1.0, 0.5):
            adj = self.plan.new_adjustment(j, k, scale * du, dc, dcd / rate, new_warp)
            adj.xi_error_m = dxi
            if self.plan.take(adj):
                self._retry_after_s = t_s + self.params.min_interval_s
                return adj
        self.refused += 1
        self._retry_after_s = t_s + REACH_CHECK_S
        return None

    def _touchdown_time(self, t_s: float, tau: float, out_of_reach):
        """Return (time left to touchdown [s], its warp): `tau` and None unless out of reach.

        The latest of TIMING_CANDIDATES times from MIN_LEAD_S earlier down to `limits.min_time_s`
        whose foothold the legs reach (`out_of_reach(τ')` zero) and whose warp keeps within the
        clock's limits; if none does, the one that comes nearest.
        """
        best, best_miss = (tau, None), out_of_reach(tau)
        earliest = max(self.params.limits.min_time_s, self.params.lock_time_s)
        if best_miss <= 1e-9 or tau <= earliest:
            return best
        if tau - MIN_LEAD_S <= earliest:
            return best
        for tau_new in np.linspace(tau - MIN_LEAD_S, earliest, TIMING_CANDIDATES):
            warp = gentlest_warp(t_s, tau, float(tau_new), self.params.max_clock_rate,
                                 self.params.max_clock_rate_dot)
            if warp is None:
                break          # every earlier touchdown would need a faster clock still
            miss = out_of_reach(float(tau_new))
            if miss <= 1e-9:
                return float(tau_new), warp
            if miss < best_miss - 1e-9:
                best, best_miss = (float(tau_new), warp), miss
        return best
