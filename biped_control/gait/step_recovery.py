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
  at touchdown over the stance sole's centre; Englsberger et al. 2015, Khadiv et al. 2016 with
  the timing kept), bounded by the legs' reach (`capture_point.clip_step`); every later foothold
  moves by the same Δu, so the walk goes on along a parallel line;
- the plan (`shifted_plan.py`): the CoM deviation follows the preview servo from the measured
  one, so the reference accepts the push's motion instead of the tracking loop fighting it with
  the ankle; the joints come from whole-body IK while the shift is under way.

Timing is the nominal's (the stance schedule stays that of the gait). Pure numpy + Pinocchio.
"""

from dataclasses import dataclass
from typing import List, Optional

from biped_control.dynamics.robot_model import RobotModel
from biped_control.gait import footsteps as fs
from biped_control.gait.capture_point import clip_step, omega_rad_s, StepLimits
from biped_control.gait.nominal import NominalGait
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


@dataclass(frozen=True)
class RecoveryParams:
    """When a step is adjusted and how far it may go."""

    step_threshold_m: float = 0.03     # least capture-point error the sole cannot absorb [m]
    sole_margin_m: float = 0.03        # the ZMP the ankle can still reach: half-sole less this
    lock_time_s: float = 0.12          # no adjustment this close to touchdown [s]
    min_interval_s: float = 0.05       # between two adjustments [s]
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
        self.reset()

    def reset(self) -> None:
        """Forget every adjustment and observation (a new episode walks the nominal again)."""
        self.plan.reset()
        self._retry_after_s = -np.inf
        self._lean.reset()
        self._deviation.reset()

    @property
    def adjustments(self) -> List[Adjustment]:
        """Return the adjustments made so far."""
        return self.plan.adjustments

    @property
    def ik_failures(self) -> int:
        """Return the periods whose planned pose the IK could not reach."""
        return self.plan.ik_failures

    def reference(self, k: int):
        """Return the plan at sample `k` (`ShiftedPlan.reference`; None: the nominal's)."""
        return self.plan.reference(k)

    def active_at(self, t_s: float) -> bool:
        """Return whether a shift is under way at `t_s` [s, the nominal's clock]."""
        return self.plan.active_at(t_s)

    def _measured_state(self, q: np.ndarray, v: np.ndarray, stance: str):
        """Return the measured CoM relative to the stance sole, and its velocity (world xy)."""
        model, data = self.rm.model, self.data
        pin.centerOfMass(model, data, q, v)
        pin.updateFramePlacements(model, data)
        sole = data.oMf[self.rm.sole_frame[stance]].translation
        return data.com[0][:2] - sole[:2], data.vcom[0][:2].copy()

    def update(self, t_s: float, q: np.ndarray, v: np.ndarray, stance: str,
               single: bool = True) -> Optional[Adjustment]:
        """Observe the measured state and decide on a step adjustment; return it if made.

        Args:
            t_s: time on the nominal's clock [s].
            q: Pinocchio configuration (25) of the measured state (base from the IMU, any base
                position: only positions relative to the stance sole are used).
            v: Pinocchio velocity (24), the stance sole at rest.
            stance: the model's stance foot, 'left' or 'right'.
            single: whether the support is single (only then may a step move; the lean is
                observed in every call).
        """
        k = self.plan.sample(t_s)
        rel_m, vel_m = self._measured_state(q, v, stance)
        rel_p, vel_p = self.plan.plan_state(k, stance)
        lean = self._lean(t_s, rel_m - rel_p)
        dc, dcd = self._deviation(t_s, np.stack([rel_m - rel_p - lean, vel_m - vel_p]))
        j = self.plan.step_index(t_s)
        if not single or j is None or fs.OTHER[self.plan.steps[j].side] != stance:
            return None
        tau = self.plan.steps[j].touchdown_s - t_s
        if tau < self.params.lock_time_s or t_s < self._retry_after_s:
            return None
        dxi = dc + dcd / self.omega
        grow = np.exp(self.omega * tau)
        reach = np.maximum(self.reach_m - np.abs(lean), 0.0)
        need = np.abs(dxi) * grow - reach * (grow - 1.0)
        if not np.max(need) > self.params.step_threshold_m:
            return None
        st = self.plan.steps[j]
        stance_xy = self.plan.soles[stance][0][k, :2] + self.plan.sole_offset(stance, t_s)[0]
        planned = (np.array([st.x_to_m, fs.foot_y(self.p, st.side)])
                   + self.plan.sole_offset(st.side, st.touchdown_s)[0])
        side = 1.0 if stance == 'left' else -1.0
        # Only the axes the sole cannot absorb move the foot.
        target = clip_step(planned + np.where(need > 0.0, dxi * grow, 0.0), stance_xy, side,
                           self.params.limits)
        du = target - planned
        if not np.max(np.abs(du)) > MIN_SHIFT_M:
            return None        # the foot is at the legs' limit already
        # The CoM plan accepts the deviation less the lean (which the sole holds) on both axes.
        for scale in (1.0, 0.5):
            adj = self.plan.new_adjustment(j, k, scale * du, dc, dcd)
            adj.xi_error_m = dxi
            if self.plan.take(adj):
                self._retry_after_s = t_s + self.params.min_interval_s
                return adj
        self.refused += 1
        self._retry_after_s = t_s + REACH_CHECK_S
        return None
