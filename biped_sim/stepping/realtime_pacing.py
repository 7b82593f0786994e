"""Wall-clock pacing of realtime stepping: how many control periods are due at each timer tick.

Pure Python. A timer that fires late (the process was descheduled, a callback ran long) would
otherwise lose that sim time for good and the sim would run slower than the wall clock; the
pacer counts the periods due since it was (re)started and lets the simulator catch up, at most
`max_catch_up` periods at once. Beyond that the lag is dropped and counted: the sim cannot keep
up, and stepping many periods in a burst would only starve its controllers.
"""

from dataclasses import dataclass

MAX_CATCH_UP = 5     # control periods stepped in one tick at most


@dataclass
class RealtimePacer:
    """Counts due control periods against a wall-clock origin."""

    period_s: float
    max_catch_up: int = MAX_CATCH_UP
    origin_s: float = 0.0
    stepped: int = 0               # periods stepped (or dropped) since the origin
    dropped: int = 0               # periods given up because the sim fell too far behind

    def restart(self, now_s: float) -> None:
        """Take `now_s` [s, monotonic wall clock] as the origin: nothing is due yet."""
        self.origin_s, self.stepped = now_s, 0

    def due(self, now_s: float) -> int:
        """Return how many periods to step now (0 if the timer fired early), and book them."""
        behind = int(round((now_s - self.origin_s) / self.period_s)) - self.stepped
        if behind > self.max_catch_up:
            self.dropped += behind - self.max_catch_up
            self.stepped += behind - self.max_catch_up
            behind = self.max_catch_up
        n = max(behind, 0)
        self.stepped += n
        return n
