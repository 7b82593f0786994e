"""The tracking law's feedback gains (eq. 2's Kp and Kv), one decoupled second order per joint."""

from dataclasses import dataclass
from typing import Optional, Tuple


@dataclass(frozen=True)
class TrackingGains:
    """Diagonal Kp = wn^2, Kv = 2 zeta wn, the same for every joint (decoupled second order).

    `double_support_natural_frequency_rad_s` (None: the same wn) applies while both soles carry
    the body (with the scaled feedback the closed chain tolerated less loop delay).
    """

    natural_frequency_rad_s: float = 20.0
    damping_ratio: float = 1.0
    double_support_natural_frequency_rad_s: Optional[float] = None

    @property
    def kp(self) -> float:
        """Position gain [1/s^2] (single support)."""
        return self.natural_frequency_rad_s ** 2

    @property
    def kv(self) -> float:
        """Velocity gain [1/s] (single support)."""
        return 2.0 * self.damping_ratio * self.natural_frequency_rad_s

    def for_support(self, support: str) -> Tuple[float, float]:
        """Return (Kp [1/s^2], Kv [1/s]) for `support` ('left', 'right', 'double', 'none')."""
        wn = self.double_support_natural_frequency_rad_s
        if support != 'double' or wn is None:
            return self.kp, self.kv
        return wn ** 2, 2.0 * self.damping_ratio * wn
