"""The torque sum P = P1 + P2 by joint name, with the mux's checks and counters (pure numpy).

P1 (tracking) names all 18 joints; P2 (GARIC) names a subset. Both answer the same state, so they
are matched by stamp. Non-finite or malformed inputs are refused, and so is a P2 beyond its
per-joint bound (`p2_limits_nm`, by default the URDF effort limits: a larger P2 is absurd); the
sum is clipped to the URDF effort limits; every decision is counted.

`StampPolicy` decides, from the simulator's own stamps (/clock), which stamps are believable:
P1 and P2 are accepted only within `horizon_ns` of the newest state (a P2 stamped in the future
must not make GARIC look alive forever); a clock that goes back (a restarted simulator) or a new
episode forgets the stored P2s. When P1 waits for its P2 depends on the stepping: in lockstep
every P1 waits for the P2 of its stamp for as long as a /garic/torque publisher exists (GARIC
answers every state, with an empty P2 where it has none), so the command never depends on
the wall clock; in realtime P1 waits only while GARIC is alive (a P2 within `stale_ns`), and after
one P1 waited in vain the mux does not wait again until a P2 arrives (a dead GARIC costs one
wait, not one per period).
"""

from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence

from biped_sim.model.description import effort_limits_nm, JOINT_NAMES
from biped_sim.stepping.command import CommandRejected, efforts_by_joint
import numpy as np

COUNTERS = ('sent', 'sent_p1_only', 'rejected_p1', 'rejected_p2', 'clipped', 'p2_late',
            'p1_future', 'p1_stale', 'p2_future', 'p2_stale', 'clock_back', 'episodes',
            'p2_absent')


class MuxInputError(ValueError):
    """An input torque message that cannot be used (the message says why)."""


def efforts_by_name(names: Sequence[str], efforts: Sequence[float],
                    require_all: bool) -> Dict[str, float]:
    """Return name -> effort after the simulator's own content checks (`efforts_by_joint`).

    Raises:
        MuxInputError: on unknown, duplicate or (when `require_all`) missing joints, a length
            mismatch or a non-finite effort.
    """
    try:
        return efforts_by_joint(names, efforts, require_all)
    except CommandRejected as err:
        raise MuxInputError(str(err).split(': ', 1)[1]) from None


@dataclass
class TorqueMux:
    """Sums P1 and P2 of the same stamp; keeps the latest P2 stamps to know if GARIC is alive."""

    limits_nm: np.ndarray = field(default_factory=lambda: np.array(effort_limits_nm()))
    counters: Dict[str, int] = field(default_factory=lambda: dict.fromkeys(COUNTERS, 0))
    p2_limits_nm: np.ndarray = field(default_factory=lambda: np.array(effort_limits_nm()))
    _p2: Dict[int, Dict[str, float]] = field(default_factory=dict)

    def add_p2(self, stamp_ns: int, names: Sequence[str], efforts: Sequence[float]) -> None:
        """Store a P2 for `stamp_ns` (keeps the last few stamps only).

        Raises:
            MuxInputError: if P2 is malformed or beyond its bound on a joint.
        """
        try:
            p2 = efforts_by_name(names, efforts, require_all=False)
            over = {n: e for n, e in p2.items()
                    if abs(e) > self.p2_limits_nm[JOINT_NAMES.index(n)]}
            if over:
                raise MuxInputError(f'P2 beyond its bound at {sorted(over)} '
                                    f'({max(abs(e) for e in over.values()):.3g} N m)')
        except MuxInputError:
            self.counters['rejected_p2'] += 1
            raise
        self._p2[stamp_ns] = p2
        for old in sorted(self._p2)[:-8]:
            del self._p2[old]

    def forget_p2(self) -> None:
        """Drop every stored P2 (a new episode, or a clock that went back)."""
        self._p2.clear()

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


@dataclass
class StampPolicy:
    """Which stamps to believe and when to wait for P2; the clock is passed in (no ROS)."""

    horizon_ns: int                    # accept stamps within this of the newest state
    stale_ns: int                      # GARIC is absent when its last P2 is older than this
    lockstep: bool = False             # wait for every P2 while GARIC publishes (no timeout)
    newest_state_ns: Optional[int] = None
    suspect: bool = False              # realtime: a wait timed out; no wait until a P2 arrives

    def on_state(self, stamp_ns: int, mux: TorqueMux) -> bool:
        """Note a state the simulator published; return True if the clock went back (reset)."""
        back = self.newest_state_ns is not None and stamp_ns < self.newest_state_ns
        if back:
            mux.counters['clock_back'] += 1
            self.reset(mux)
        self.newest_state_ns = stamp_ns
        return back

    def reset(self, mux: TorqueMux) -> None:
        """Forget the stored P2s and the suspicion (a new episode or a restarted simulator)."""
        mux.forget_p2()
        self.suspect = False

    def judge(self, stamp_ns: int) -> Optional[str]:
        """Return None for a believable stamp, else 'future' or 'stale'."""
        if self.newest_state_ns is None:
            return None                  # no state seen yet: nothing to judge against
        if stamp_ns > self.newest_state_ns + self.horizon_ns:
            return 'future'
        if stamp_ns < self.newest_state_ns - self.horizon_ns:
            return 'stale'
        return None

    def should_wait(self, p1_stamp_ns: int, mux: TorqueMux, p2_publishers: int) -> bool:
        """Return whether P1 of this stamp should wait for its P2 (none has arrived yet).

        Args:
            p1_stamp_ns: the stamp of P1 (its state's).
            mux: the stored P2s.
            p2_publishers: how many publishers /garic/torque has (the graph's count).
        """
        if mux.has_p2(p1_stamp_ns):
            return False
        if self.lockstep:
            return p2_publishers > 0
        last = mux.latest_p2_stamp()
        return (not self.suspect and last is not None
                and 0 <= p1_stamp_ns - last <= self.stale_ns)
