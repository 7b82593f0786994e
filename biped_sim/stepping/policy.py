"""The simulator's stepping policy: when a control period is stepped, with what, and what is said.

Pure Python and numpy; the simulator node feeds it commands and timer ticks (wall time in
seconds, monotonic) and carries out what it answers on the physics and the topics.

- Lockstep: a period is stepped only by the valid command stamped with the waiting state's
  time. Without one, sim time stands still; after `timeout_s` of wall time the deadline counts
  as missed and the state goes out again (for a controller that missed it or restarted).
- Realtime: the pacer decides how many periods are due at each tick; each is stepped with the
  newest accepted command if it is at most `hold_s` old, and with the fallback otherwise.
- Either way, with `hold_until_first_command` nothing is stepped before the first command.
"""

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

from biped_sim.stepping.realtime_pacing import RealtimePacer
import numpy as np

#: How often a realtime sim that waits for its first command republishes its state [s, wall].
HOLD_REPUBLISH_S = 0.05
FALLBACKS: Tuple[str, ...] = ('damp', 'hold')


@dataclass
class Fallback:
    """What the joints get for a period without a valid command.

    'damp' brakes every joint; 'hold' holds the posture at which the fallback began (kept until
    a command is applied again, so a long fallback does not creep).
    """

    mode: str
    pose_rad: Optional[np.ndarray] = None

    def __post_init__(self):
        """Reject an unknown mode."""
        if self.mode not in FALLBACKS:
            raise ValueError(f'fallback must be one of {FALLBACKS}, got {self.mode!r}')

    def target(self, q_now_rad: np.ndarray) -> Optional[np.ndarray]:
        """Return the pose to hold [rad] (18), or None to brake."""
        if self.mode == 'damp':
            return None
        if self.pose_rad is None:
            self.pose_rad = np.array(q_now_rad, dtype=float)
        return self.pose_rad

    def clear(self) -> None:
        """Forget the held pose: a command was applied."""
        self.pose_rad = None

    def words(self) -> str:
        """Return what the fallback does, for log lines."""
        return 'braking the joints' if self.mode == 'damp' else 'holding the posture'


@dataclass
class TickPlan:
    """What a realtime tick does: one entry per due period, None where the fallback steps."""

    commands: List[Optional[np.ndarray]] = field(default_factory=list)
    stale: bool = False               # a command was accepted once but is now too old
    newly_dropped: int = 0            # periods the pacer gave up at this tick
    republish: bool = False           # nothing stepped, the waiting state goes out again


class SteppingPolicy:
    """Lockstep or realtime stepping, as decisions on integer sim time [ns]."""

    def __init__(self, lockstep: bool, period_ns: int, timeout_s: float, hold_s: float,
                 hold_until_first_command: bool, counters: Dict[str, int]):
        """Start an episode at sim time 0.

        Args:
            lockstep: True for lockstep, False for realtime stepping.
            period_ns: the control period [ns].
            timeout_s: lockstep: wall time after which a missing command counts as missed [s].
            hold_s: realtime: the oldest command still applied [s of sim time].
            hold_until_first_command: step nothing before the first command.
            counters: the safety counters (`missed_deadlines` is incremented here).
        """
        self.lockstep = lockstep
        self.period_ns = int(period_ns)
        self.timeout_s = float(timeout_s)
        self.hold_ns = int(round(hold_s * 1e9))
        self.hold_until_first = hold_until_first_command
        self.counters = counters
        self.pacer = RealtimePacer(period_ns * 1e-9)
        self.t_ns = 0
        self.episode_start_ns = 0
        self.any_command = False
        self.waiting = False              # lockstep: the command is overdue
        self.deferred = False             # the state is to go out at the next tick
        self.published_s = 0.0            # wall time of the last state publication [s]
        self.held: Optional[Tuple[np.ndarray, int]] = None     # realtime: (tau, stamp_ns)
        # Realtime: the age of each applied command in periods (0: it answers the state being
        # stepped, 1: the one before, as when the controllers need more than a period).
        self.command_age_counts = {'0': 0, '1': 0, '2+': 0}

    def t_episode_s(self) -> float:
        """Return the sim time since the episode started [s]."""
        return (self.t_ns - self.episode_start_ns) * 1e-9

    def accepted_stamps(self) -> Tuple[int, int]:
        """Return the [oldest, newest] stamps [ns] a command may carry now."""
        oldest = self.t_ns if self.lockstep else self.t_ns - self.hold_ns
        return oldest, self.t_ns

    def on_command(self, tau: np.ndarray, stamp_ns: int) -> Optional[np.ndarray]:
        """Take an accepted command; return the torque to step with now (lockstep), else None."""
        self.any_command = True
        self.waiting = False
        if self.lockstep:
            return tau
        self.held = (tau, stamp_ns)
        return None

    def stepped(self) -> None:
        """Advance sim time by one control period."""
        self.t_ns += self.period_ns

    def published(self, now_s: float) -> None:
        """Note that the state went out at wall time `now_s`."""
        self.published_s = now_s
        self.deferred = False

    def watchdog(self, now_s: float) -> str:
        """Lockstep tick: return 'none', 'publish' (send the state again) or 'missed'.

        'missed' (counted, `waiting` set) means the command is `timeout_s` overdue: the node
        says so and sends the state again; sim time still stands.
        """
        if self.deferred:
            return 'publish'
        if now_s - self.published_s < self.timeout_s:
            return 'none'
        if not self.any_command and self.hold_until_first:
            return 'publish'
        self.counters['missed_deadlines'] += 1
        self.waiting = True
        return 'missed'

    def realtime_tick(self, now_s: float) -> TickPlan:
        """Realtime tick: return the periods to step now and with what."""
        plan = TickPlan()
        if not self.any_command and self.hold_until_first:
            self.pacer.restart(now_s)
            plan.republish = self.deferred or now_s - self.published_s >= HOLD_REPUBLISH_S
            return plan
        dropped = self.pacer.dropped
        due = self.pacer.due(now_s)
        plan.newly_dropped = self.pacer.dropped - dropped
        for k in range(due):
            t_ns = self.t_ns + k * self.period_ns
            if self.held is not None and t_ns - self.held[1] <= self.hold_ns:
                age = (t_ns - self.held[1]) // self.period_ns
                self.command_age_counts['2+' if age >= 2 else str(age)] += 1
                plan.commands.append(self.held[0])
            else:
                plan.stale = plan.stale or self.any_command
                plan.commands.append(None)
        return plan

    def start(self, now_s: float) -> None:
        """Start the pacing of the first episode at wall time `now_s`."""
        self.pacer.restart(now_s)

    def reset(self, now_s: float) -> None:
        """Start a new episode one period on (sim time never goes back); its state is deferred.

        The reset state goes out at the next tick so that the controllers see the new episode's
        start before they answer it (topics are not ordered across each other).
        """
        self.t_ns += self.period_ns
        self.episode_start_ns = self.t_ns
        self.held, self.any_command, self.waiting = None, False, False
        self.pacer.restart(now_s)
        self.deferred = True
