"""The capture point of the linear inverted pendulum, and the footstep that keeps it.

The capture point is the pendulum's divergent component of motion (DCM); `adjust_step` places
the next foot by it with its timing free, `clip_step` bounds a foothold to what the legs reach
(`step_recovery.py` uses it with the nominal timing).
Pure numpy, horizontal plane, world axes [m]. With the CoM at constant height z over a ZMP p,
c̈ = ω² (c − p), ω = √(g / z). Its divergent component ξ = c + ċ / ω obeys ξ̇ = ω (ξ − p): with p
fixed, ξ(t) = p + (ξ₀ − p) e^{ωt} (Englsberger et al. 2015; Pratt et al. 2006's capture point
is ξ). The robot can stop on one sole only while ξ stays within what that sole's ZMP can reach;
otherwise the next foot must land where ξ is heading (Khadiv et al. 2016 adjust its position
and timing so that the DCM offset at touchdown stays the nominal one).
"""

from dataclasses import dataclass
from typing import Tuple

from biped_control.gait.preview_control import GRAVITY_M_S2
import numpy as np


def omega_rad_s(com_height_m: float, gravity_m_s2: float = GRAVITY_M_S2) -> float:
    """Return the pendulum's natural frequency ω = √(g / z) [1/s]."""
    if not com_height_m > 0.0:
        raise ValueError(f'the CoM height must be > 0, got {com_height_m!r} m')
    return float(np.sqrt(gravity_m_s2 / com_height_m))


def capture_point_m(com_m: np.ndarray, com_velocity_m_s: np.ndarray, omega: float
                    ) -> np.ndarray:
    """Return ξ = c + ċ / ω [m]: where the ZMP must be for the CoM to come to rest over it."""
    return np.asarray(com_m, float) + np.asarray(com_velocity_m_s, float) / omega


def lipm_com_at(com_m: np.ndarray, com_velocity_m_s: np.ndarray, zmp_m: np.ndarray,
                omega: float, t_s: float) -> Tuple[np.ndarray, np.ndarray]:
    """Return (c(t), ċ(t)) of the pendulum over a fixed ZMP, from c(0), ċ(0) (closed form)."""
    c0, v0, p = (np.asarray(a, float) for a in (com_m, com_velocity_m_s, zmp_m))
    ch, sh = np.cosh(omega * t_s), np.sinh(omega * t_s)
    return p + (c0 - p) * ch + v0 / omega * sh, (c0 - p) * omega * sh + v0 * ch


def capture_point_at(xi_m: np.ndarray, zmp_m: np.ndarray, omega: float, t_s: float
                     ) -> np.ndarray:
    """Return ξ(t) = p + (ξ₀ − p) e^{ωt} [m] over a fixed ZMP p."""
    p = np.asarray(zmp_m, float)
    return p + (np.asarray(xi_m, float) - p) * np.exp(omega * t_s)


def sole_can_hold(xi_m: np.ndarray, sole_center_m: np.ndarray, half_size_m: Tuple[float, float],
                  margin_m: float = 0.0) -> bool:
    """Return whether the sole's ZMP can still bring ξ to rest (ξ inside the shrunk sole).

    `half_size_m` (along x, along y) is the sole's half size in world axes (a sole aligned with
    them); `margin_m` shrinks it, for the ZMP the controller can really command.
    """
    d = np.abs(np.asarray(xi_m, float) - np.asarray(sole_center_m, float))
    return bool(d[0] <= half_size_m[0] - margin_m and d[1] <= half_size_m[1] - margin_m)


@dataclass(frozen=True)
class StepLimits:
    """Where and when the next foot may land, relative to the stance sole [m, s]."""

    max_forward_m: float = 0.55
    max_backward_m: float = 0.30
    min_width_m: float = 0.12          # outward from the stance sole, along the stance's side
    max_width_m: float = 0.40
    min_time_s: float = 0.15           # least time left to touchdown when it is brought forward
    max_time_s: float = 1.0


@dataclass(frozen=True)
class StepPlan:
    """An adjusted next footstep: where it lands [m, world xy] and how long until it does [s]."""

    position_m: np.ndarray
    time_left_s: float
    clipped: bool                      # the kinematic limits bound the step


def clip_step(foothold_m: np.ndarray, stance_m: np.ndarray, stance_side: float,
              limits: StepLimits = StepLimits()) -> np.ndarray:
    """Return the foothold [m, world xy] nearest `foothold_m` within reach of the stance sole.

    Along x between `max_backward_m` behind and `max_forward_m` ahead; across, on the swing
    side of the stance sole (`stance_side` +1: the left foot stands, the step goes to -y),
    between `min_width_m` and `max_width_m` from it.
    """
    p = np.asarray(stance_m, float)
    rel = np.asarray(foothold_m, float) - p
    x = np.clip(rel[0], -limits.max_backward_m, limits.max_forward_m)
    side = -stance_side
    y = side * np.clip(side * rel[1], limits.min_width_m, limits.max_width_m)
    return p + np.array([x, y])


def adjust_step(xi_m: np.ndarray, stance_m: np.ndarray, stance_side: float,
                nominal_offset_m: np.ndarray, time_left_s: float, omega: float,
                limits: StepLimits = StepLimits()) -> StepPlan:
    """Return the next footstep that keeps the nominal DCM offset at touchdown.

    With the ZMP held at the stance sole's centre, ξ lands at ξ_T = p + (ξ − p) e^{ωT}. The step
    u = ξ_T − b keeps the nominal offset b (ξ − foot at touchdown, which the nominal gait's
    next steps are built around). Where u is out of reach the step is clipped to the limits,
    and the touchdown time is chosen in [min_time_s, max_time_s] to bring the unclipped u
    closest to the reachable set (earlier when ξ runs away, since it grows as e^{ωT}).

    Args:
        xi_m: the capture point now [m, world xy].
        stance_m: the stance sole's centre [m, world xy] (the ZMP is held there).
        stance_side: +1 if the stance foot is the left one (the swing foot steps to -y), -1 if
            it is the right one.
        nominal_offset_m: b, the nominal DCM offset at touchdown [m, xy].
        time_left_s: the nominal time left to touchdown [s].
        omega: the pendulum's natural frequency [1/s].
        limits: the reachable steps.
    """
    p = np.asarray(stance_m, float)
    b = np.asarray(nominal_offset_m, float)

    def step_for(t_s: float) -> np.ndarray:
        return capture_point_at(xi_m, p, omega, t_s) - b

    def clip(u: np.ndarray) -> np.ndarray:
        return clip_step(u, p, stance_side, limits)

    t_nom = float(np.clip(time_left_s, limits.min_time_s, limits.max_time_s))
    u = step_for(t_nom)
    if np.allclose(clip(u), u):
        return StepPlan(u, t_nom, False)
    times = np.linspace(limits.min_time_s, max(t_nom, limits.min_time_s), 16)
    best = min(times, key=lambda t: float(np.linalg.norm(clip(step_for(t)) - step_for(t))))
    u = step_for(float(best))
    return StepPlan(clip(u), float(best), not np.allclose(clip(u), u))
