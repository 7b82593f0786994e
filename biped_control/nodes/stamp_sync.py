"""Match messages of one sim instant across topics: the nodes act once a stamp is complete."""

from typing import Any, Dict, Iterable, Optional


class StampSync:
    """Collects messages by (stamp, key); returns the full set once every key has arrived."""

    def __init__(self, keys: Iterable[str], keep: int = 16):
        """Wait for `keys`; remember at most `keep` incomplete stamps."""
        self.keys = frozenset(keys)
        self.keep = keep
        self._pending: Dict[int, Dict[str, Any]] = {}

    def add(self, stamp_ns: int, key: str, msg: Any) -> Optional[Dict[str, Any]]:
        """Store one message; return {key: msg} for `stamp_ns` when complete, else None."""
        slot = self._pending.setdefault(stamp_ns, {})
        slot[key] = msg
        if self.keys <= slot.keys():
            del self._pending[stamp_ns]
            # Anything older can no longer complete in order: drop it.
            for old in [s for s in self._pending if s < stamp_ns]:
                del self._pending[old]
            return slot
        for old in sorted(self._pending)[:-self.keep]:
            del self._pending[old]
        return None

    def partial(self, stamp_ns: int) -> Dict[str, Any]:
        """Return what has arrived so far for an incomplete `stamp_ns` (empty if nothing)."""
        return self._pending.get(stamp_ns, {})

    def discard(self, stamp_ns: int) -> None:
        """Forget an incomplete `stamp_ns` (its state was answered without the rest)."""
        self._pending.pop(stamp_ns, None)
