"""The torque sum P = P1 + P2 by joint name, with the mux's checks and counters (pure numpy).

P1 (tracking) names all 18 joints; P2 (GARIC) names a subset. Both answer the same state, so they
are matched by stamp. Non-finite or malformed inputs are refused; the sum is clipped to the URDF
effort limits; every decision is counted.
"""

from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence

from biped_sim.description import effort_limits_nm, JOINT_NAMES
import numpy as np

COUNTERS = ('sent', 'sent_p1_only', 'rejected_p1', 'rejected_p2', 'clipped', 'p2_late')


class MuxInputError(ValueError):
    """An input torque message that cannot be used (the message says why)."""


def efforts_by_name(names: Sequence[str], efforts: Sequence[float],
                    require_all: bool) -> Dict[str, float]:
    """Return name -> effort after checking names, lengths and finiteness.

    Raises:
        MuxInputError: on unknown, duplicate or (when `require_all`) missing joints, a length
            mismatch or a non-finite effort.
    """
    if len(names) != len(efforts):
        raise MuxInputError(f'{len(names)} names but {len(efforts)} efforts')
    unknown = [n for n in names if n not in JOINT_NAMES]
    if unknown:
        raise MuxInputError(f'unknown joints {unknown}')
    if len(set(names)) != len(names):
        raise MuxInputError('a joint is named twice')
    if require_all and set(names) != set(JOINT_NAMES):
        raise MuxInputError(f'missing joints {sorted(set(JOINT_NAMES) - set(names))}')
    values = dict(zip(names, (float(e) for e in efforts)))
    bad = [n for n, e in values.items() if not np.isfinite(e)]
    if bad:
        raise MuxInputError(f'non-finite effort for {bad}')
    return values


@dataclass
class TorqueMux:
    """Sums P1 and P2 of the same stamp; keeps the latest P2 stamps to know if GARIC is alive."""

    limits_nm: np.ndarray = field(default_factory=lambda: np.array(effort_limits_nm()))
    counters: Dict[str, int] = field(default_factory=lambda: dict.fromkeys(COUNTERS, 0))
    _p2: Dict[int, Dict[str, float]] = field(default_factory=dict)

    def add_p2(self, stamp_ns: int, names: Sequence[str], efforts: Sequence[float]) -> None:
        """Store a P2 for `stamp_ns` (keeps the last few stamps only)."""
        try:
            self._p2[stamp_ns] = efforts_by_name(names, efforts, require_all=False)
        except MuxInputError:
            self.counters['rejected_p2'] += 1
            raise
        for old in sorted(self._p2)[:-8]:
            del self._p2[old]

    def has_p2(self, stamp_ns: int) -> bool:
        """Return whether a P2 of this stamp has arrived."""
        return stamp_ns in self._p2

    def latest_p2_stamp(self) -> Optional[int]:
        """Return the newest P2 stamp received, or None."""
        return max(self._p2) if self._p2 else None

    def combine(self, stamp_ns: int, names: Sequence[str], efforts: Sequence[float]
                ) -> np.ndarray:
        """Return P1 (+ P2 of the same stamp, if any), clipped, in `JOINT_NAMES` order.

        Raises:
            MuxInputError: if P1 is malformed (nothing is sent for that step then).
        """
        try:
            p1 = efforts_by_name(names, efforts, require_all=True)
        except MuxInputError:
            self.counters['rejected_p1'] += 1
            raise
        total = np.array([p1[n] for n in JOINT_NAMES])
        p2 = self._p2.get(stamp_ns)
        if p2 is None:
            self.counters['sent_p1_only'] += 1
        else:
            for n, e in p2.items():
                total[JOINT_NAMES.index(n)] += e
        clipped = np.clip(total, -self.limits_nm, self.limits_nm)
        if np.any(clipped != total):
            self.counters['clipped'] += 1
        self.counters['sent'] += 1
        return clipped
