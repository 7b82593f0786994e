"""The plan's clock: the nominal's time as a function of the trial's, run ahead to step early.

A step recovery that brings a touchdown forward by `lead_s` (the timing adaptation of Khadiv et
al. 2016) does not rewrite the nominal gait: it runs the nominal's clock faster from the
decision to the new touchdown. With δ_i a warp's offset, rising from 0 to lead_i over its
[start, end] of trial time at a pace that is constant but for short blends (`Warp`),

    t_n(t) = t + Σ_i δ_i(t),

so that the nominal's touchdown (t_n = touchdown_s) comes at the trial time end_i =
touchdown_s − lead_i and everything after it `lead_i` earlier. The plan (soles, CoM, ZMP,
support schedule, joints) is read at t_n; the rates of anything read that way scale with the
clock's: for x(t_n(t)), ẋ = x' ṫ_n and ẍ = x'' ṫ_n² + x' ẗ_n (`trial_derivatives`).
Warps never overlap: at most one per step, decided in its single support. Pure numpy.
"""

from dataclasses import dataclass
from typing import List, Optional, Tuple

from biped_control.gait.preview_control import PreviewGains, track_zmp
import numpy as np


#: How long a warp takes to reach its pace and to leave it [s].
BLEND_S = 0.04


def _smoothstep(u: np.ndarray):
    """Return the quintic 0 → 1 over u in [0, 1], its derivative and its integral from 0."""
    u = np.clip(u, 0.0, 1.0)
    return (u**3 * (10 - 15 * u + 6 * u**2), 30 * u**2 * (1 - u)**2,
            u**4 * (2.5 - 3 * u + u**2))


@dataclass(frozen=True)
class Warp:
    """One touchdown brought forward: the nominal's clock gains `lead_s` over [start, end].

    The clock's rate rises from 1 to a constant 1 + c over `blend_s`, holds, and comes back
    over the last `blend_s`, c = lead / (end − start − blend): the swing is sped up evenly.
    """

    start_s: float                     # trial time of the decision [s]
    end_s: float                       # trial time of the new touchdown [s]
    lead_s: float                      # how much earlier the touchdown comes [s]
    blend_s: float = BLEND_S

    @property
    def peak_rate(self) -> float:
        """Return the clock's rate while the warp holds its pace."""
        return 1.0 + self.lead_s / (self.end_s - self.start_s - self.blend_s)

    def offset(self, t_s):
        """Return (δ, δ̇, δ̈) of the clock, t_n − t and its rates, at trial times `t_s`."""
        t = np.asarray(t_s, float)
        span, b = self.end_s - self.start_s, self.blend_s
        c = self.lead_s / (span - b)
        x = np.clip(t - self.start_s, 0.0, span)
        rise, fall = x < b, x > span - b
        s_in, ds_in, i_in = _smoothstep(x / b)
        s_out, ds_out, i_out = _smoothstep((span - x) / b)
        d = np.where(rise, b * i_in, np.where(fall, span - b - b * i_out, x - b / 2))
        w = np.where(rise, s_in, np.where(fall, s_out, 1.0))
        wd = np.where(rise, ds_in / b, np.where(fall, -ds_out / b, 0.0))
        return c * d, c * w, c * wd


def gentlest_warp(start_s: float, time_left_s: float, new_time_left_s: float, max_rate: float,
                  max_rate_dot: float) -> Optional[Warp]:
    """Return the warp that lands `time_left_s − new_time_left_s` earlier most gently, or None.

    Its blend is the longest that keeps the pace within `max_rate` (at most half the new
    span, at least BLEND_S); None if the pace or the rate's rate (1.875 c / blend, the
    quintic's steepest) would still exceed `max_rate` or `max_rate_dot` [1/s].
    """
    span, lead = new_time_left_s, time_left_s - new_time_left_s
    if not (lead >= 0.0 and span >= 2.0 * BLEND_S and max_rate > 1.0):
        return None
    blend = min(span / 2.0, span - lead / (max_rate - 1.0))
    if blend < BLEND_S or 1.875 * lead / ((span - blend) * blend) > max_rate_dot:
        return None
    return Warp(start_s, start_s + span, lead, blend)


class PlanClock:
    """The nominal's time of each trial time, with the warps made so far."""

    def __init__(self):
        """Start with the nominal's own clock (t_n = t)."""
        self.warps: List[Warp] = []

    def reset(self) -> None:
        """Forget every warp."""
        self.warps = []

    def add(self, warp: Warp) -> None:
        """Add a warp after every earlier one.

        Raises:
            ValueError: on a non-finite or negative lead, an empty span, or an overlap.
        """
        values = (warp.start_s, warp.end_s, warp.lead_s, warp.blend_s)
        if not (np.all(np.isfinite(values)) and warp.lead_s >= 0.0 and warp.blend_s > 0.0
                and warp.end_s - warp.start_s >= 2.0 * warp.blend_s - 1e-9):
            raise ValueError(f'a warp needs end - start >= 2 blend > 0 and a lead >= 0, '
                             f'got {warp!r}')
        if self.warps and warp.start_s < self.warps[-1].end_s:
            raise ValueError(f'{warp!r} overlaps the warp before it, {self.warps[-1]!r}')
        self.warps.append(warp)

    def active_warp(self, t_s: float):
        """Return the warp under way at trial time `t_s` [s], or None."""
        for w in self.warps:
            if w.start_s <= t_s < w.end_s:
                return w
        return None

    def nominal_time(self, t_s: float) -> float:
        """Return t_n, the nominal's time at trial time `t_s` [s]."""
        return self.rates(t_s)[0]

    def rates(self, t_s: float) -> Tuple[float, float, float]:
        """Return (t_n, ṫ_n, ẗ_n) at trial time `t_s` [s, -, 1/s]."""
        t_n, rate, rate_dot = float(t_s), 1.0, 0.0
        for w in self.warps:
            d, dd, ddd = w.offset(t_s)
            t_n += float(d)
            rate += float(dd)
            rate_dot += float(ddd)
        return t_n, rate, rate_dot


def trial_derivatives(x_dot: np.ndarray, x_ddot: np.ndarray, rate: float, rate_dot: float):
    """Return (ẋ, ẍ) in trial time of x(t_n(t)), from x' and x'' in the nominal's time."""
    x_dot = np.asarray(x_dot, float)
    return x_dot * rate, np.asarray(x_ddot, float) * rate**2 + x_dot * rate_dot


def warp_com_deviation(com: Tuple[np.ndarray, np.ndarray, np.ndarray], t_nominal_s: np.ndarray,
                       k0: int, k_end: int, warp: Warp, lead_before_s: float,
                       gains: PreviewGains) -> np.ndarray:
    """Return the CoM deviation that keeps the CoM at the pendulum's pace through a warp.

    A warp runs the feet, the ZMP reference and the support schedule ahead; the CoM cannot be
    made to (it is the pendulum's own motion that makes the step come early). So over the warp
    the nominal's CoM is held on its path at the trial's pace, c(t_n) + D = c(t + L0) (L0: the
    lead of the warps before), and from the new touchdown the preview servo brings D to zero,
    onto the plan ahead. (The adjustments' own CoM deviations are read at t_n like the rest of
    the plan: they run at the clock's pace.) The derivatives are exact, by the chain rule.

    Args:
        com: the nominal's CoM (c, c', c''), each (K, 2) per nominal sample [m, m/s, m/s²].
        t_nominal_s: the nominal's sample times (K,) [s].
        k0: the nominal sample of the decision; the result starts there.
        k_end: the nominal sample where the result ends (exclusive).
        warp: the warp (trial times).
        lead_before_s: L0 [s].
        gains: the nominal's preview servo.

    Returns:
        (k_end - k0, 2, 3) per nominal sample and axis (D, D', D'') in the nominal's time.
    """
    t, dt = t_nominal_s, float(t_nominal_s[1] - t_nominal_s[0])
    k1 = int(round((warp.end_s + lead_before_s + warp.lead_s - t[0]) / dt))
    k1 = min(max(k1, k0 + 2), k_end - 1)
    # The trial time of each nominal sample: the clock is monotone, t + L0 before the warp and
    # t + L0 + lead after it, so the map reaches past both ends (k0 and k1 are the samples
    # nearest the decision and the touchdown, up to dt/2 off them).
    pad = 4.0 * dt
    trial = np.linspace(warp.start_s - pad, warp.end_s + pad, 8001)
    delta, delta_dot, delta_ddot = warp.offset(trial)
    kk = np.arange(k0, k1 + 1)
    t_r = np.interp(t[kk], trial + lead_before_s + delta, trial)
    rate = 1.0 + np.interp(t_r, trial, delta_dot)
    rate_dot = np.interp(t_r, trial, delta_ddot)
    unwarped = t_r + lead_before_s
    out = np.empty((k_end - k0, 2, 3))
    for axis in range(2):
        # D(t_n) = c(u) − c(t_n), u = t + L0: du/dt_n = 1/ṫ_n, d²u/dt_n² = −ẗ_n/ṫ_n³.
        c_u = [np.interp(unwarped, t, com[i][:, axis]) for i in range(3)]
        head = np.stack([c_u[0] - com[0][kk, axis],
                         c_u[1] / rate - com[1][kk, axis],
                         c_u[2] / rate**2 - c_u[1] * rate_dot / rate**3 - com[2][kk, axis]],
                        axis=1)
        tail = track_zmp(gains, np.zeros(k_end - k1), head[-1])
        out[:, axis] = np.concatenate([head[:-1], tail])
    return out
