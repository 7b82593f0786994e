"""The posture compensator's offsets, for the tracking node's step recovery.

In posture mode garic_compensator's P2 on /garic/torque carries the reference offsets it holds,
dq0 and dq0_dot, as its position and velocity fields. With ``recovery: stepping`` the tracking
law's step recovery takes the CoM shift they make as part of its plan
(`StepRecovery.update`): for a state, the offsets of the P2 that answered the state tracked
before it, as the in-process study hands them on (`trials.TrialLoop`). In lockstep a state
waits for that P2 while /garic/torque has a publisher that answered the state before that one
too (or that one was the episode's first), so that the same seed gives the same torques and a
compensator that joins mid-episode, which never saw the earlier states, is not waited for; in
realtime the newest P2 older than the state is used. An empty P2, an additive one
and one whose offsets are not 18 finite values of the joints in order carry none.
"""

from collections import OrderedDict
from typing import Optional, Sequence, Tuple

from biped_sim.model.description import JOINT_NAMES
import numpy as np

#: P2s kept by stamp (a realtime graph may answer states out of order).
KEPT = 50

Offset = Tuple[np.ndarray, np.ndarray]


def offset_of(names: Sequence[str], position: Sequence[float],
              velocity: Sequence[float]) -> Optional[Offset]:
    """Return (dq0, dq0_dot) carried by a P2's fields, or None if it carries none usable."""
    n = len(JOINT_NAMES)
    if list(names) != list(JOINT_NAMES) or len(position) != n or len(velocity) != n:
        return None
    dq, dqd = np.asarray(position, float), np.asarray(velocity, float)
    if not (np.all(np.isfinite(dq)) and np.all(np.isfinite(dqd))):
        return None
    return dq, dqd


class OffsetFeed:
    """Which offsets a state's step recovery gets, and whether the state must wait for them."""

    def __init__(self, lockstep: bool):
        """Match P2s to states as lockstep (wait) or realtime (the newest older P2) does."""
        self.lockstep = lockstep
        self.reset()

    def reset(self) -> None:
        """Forget every P2 and state (a new episode)."""
        self.offsets: 'OrderedDict[int, Optional[Offset]]' = OrderedDict()
        self.tracked: Optional[Tuple[int, Optional[Offset]]] = None   # the last state's
        self.before: Optional[int] = None      # the stamp of the state tracked before it

    def add(self, stamp_ns: int, offset: Optional[Offset]) -> None:
        """Store the offsets (or None) of the P2 that answered the state at `stamp_ns`."""
        self.offsets[stamp_ns] = offset
        self.offsets.move_to_end(stamp_ns)
        while len(self.offsets) > KEPT:
            self.offsets.popitem(last=False)

    def for_state(self, stamp_ns: int, publishers: int) -> Tuple[bool, Optional[Offset]]:
        """Return (ready, offsets) for the state at `stamp_ns`.

        Args:
            stamp_ns: the state's stamp [ns].
            publishers: /garic/torque's publishers now (lockstep waits only while there are).
        """
        if self.tracked is None:
            return True, None              # an episode's first state: no P2 before it
        previous, offset = self.tracked
        if previous == stamp_ns:
            return True, offset            # the same state again: the same offsets
        if previous in self.offsets:
            return True, self.offsets[previous]
        if self.lockstep:
            answering = self.before is None or self.before in self.offsets
            return not (publishers > 0 and answering), None
        older = [s for s in self.offsets if s < stamp_ns]
        return True, self.offsets[max(older)] if older else None

    def mark_tracked(self, stamp_ns: int, offset: Optional[Offset]) -> None:
        """Record that the state at `stamp_ns` was tracked with `offset`."""
        if self.tracked is not None and self.tracked[0] != stamp_ns:
            self.before = self.tracked[0]
        self.tracked = (stamp_ns, offset)
