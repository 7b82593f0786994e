"""Checking joint torque commands before they reach the physics: the simulator's safety gate.

Pure numpy. A command is a list of joint names with efforts; it must name each of the 18 joints
exactly once, hold only finite numbers, and answer the state it is stamped with. Anything else is
rejected with a reason and counted; accepted efforts are clipped to the URDF limits.
"""

from dataclasses import dataclass, field
import math
from typing import Dict, Optional, Sequence, Tuple

from biped_sim.model.description import JOINT_NAMES
import numpy as np

REJECT_REASONS: Tuple[str, ...] = (
    'length_mismatch', 'unknown_joint', 'duplicate_joint', 'missing_joint', 'non_finite',
    'implausible', 'stale')
#: An answer to a state of an episode a reset ended: refused and counted under this key, apart
#: from `REJECT_REASONS` (it is expected, not a fault).
PREVIOUS_EPISODE = 'previous_episode'
#: An effort beyond this many times its joint's URDF limit is not a command but a fault: it is
#: rejected (up to it, efforts are clipped to the limit and counted).
IMPLAUSIBLE_FACTOR = 10.0


class CommandRejected(ValueError):
    """A command that must not be applied, for `reason` (`REJECT_REASONS`, `PREVIOUS_EPISODE`)."""

    def __init__(self, reason: str, detail: str):
        """Store the reason code and a human-readable detail."""
        super().__init__(f'{reason}: {detail}')
        self.reason = reason


def efforts_by_joint(names: Sequence[str], efforts: Sequence[float], require_all: bool,
                     joint_names: Sequence[str] = JOINT_NAMES) -> Dict[str, float]:
    """Return name -> effort [N m] after checking names, lengths and finiteness.

    The one check of a torque message's content, for the simulator's gate and the mux alike.

    Raises:
        CommandRejected: on a length mismatch, unknown or duplicate joints, (with
            `require_all`) missing joints, or a non-finite effort.
    """
    if len(names) != len(efforts):
        raise CommandRejected('length_mismatch',
                              f'{len(names)} names but {len(efforts)} efforts')
    known = set(joint_names)
    unknown = [n for n in names if n not in known]
    if unknown:
        raise CommandRejected('unknown_joint', f'unknown joints {unknown}')
    given = set(names)
    if len(given) != len(names):
        raise CommandRejected('duplicate_joint', 'a joint is named twice')
    if require_all:
        missing = [n for n in joint_names if n not in given]
        if missing:
            raise CommandRejected('missing_joint', f'missing joints, no effort for {missing}')
    values = dict(zip(names, (float(e) for e in efforts)))
    bad = [n for n, e in values.items() if not math.isfinite(e)]
    if bad:
        raise CommandRejected('non_finite', f'non-finite effort for {bad}')
    return values


def order_efforts(names: Sequence[str], efforts: Sequence[float],
                  joint_names: Sequence[str] = JOINT_NAMES) -> np.ndarray:
    """Return efforts [N m] ordered as `joint_names`, or raise CommandRejected."""
    values = efforts_by_joint(names, efforts, True, joint_names)
    return np.array([values[n] for n in joint_names])


@dataclass
class CommandGate:
    """Validates commands for the simulator and keeps the safety counters."""

    effort_limit_nm: np.ndarray
    counters: Dict[str, int] = field(default_factory=dict)

    def __post_init__(self):
        """Start every counter at zero."""
        for key in REJECT_REASONS + ('accepted', 'clipped_commands', 'fallback_steps',
                                     'missed_deadlines', PREVIOUS_EPISODE):
            self.counters.setdefault(key, 0)

    def accept(self, names: Sequence[str], efforts: Sequence[float],
               stamp_ns: int, oldest_ns: int, newest_ns: int,
               episode_start_ns: Optional[int] = None) -> np.ndarray:
        """Return the clipped efforts of a valid command stamped within [oldest_ns, newest_ns].

        Lockstep passes the waiting state's stamp as both bounds; realtime passes the window of
        stamps that are not yet stale. A well-formed command stamped before `episode_start_ns`
        answers a state of the episode a reset ended: refused as `PREVIOUS_EPISODE`, counted
        apart from the faults.

        Raises:
            CommandRejected: with the reason counted.
        """
        try:
            # The content first: a hand-made command with a NaN is reported as that.
            tau = order_efforts(names, efforts)
            wild = np.abs(tau) > IMPLAUSIBLE_FACTOR * self.effort_limit_nm
            if np.any(wild):
                raise CommandRejected(
                    'implausible', f'efforts beyond {IMPLAUSIBLE_FACTOR:g} x the limit at '
                    f'{[n for n, w in zip(JOINT_NAMES, wild) if w]}')
            if episode_start_ns is not None and stamp_ns < episode_start_ns:
                raise CommandRejected(PREVIOUS_EPISODE, f'stamped {stamp_ns} ns, before the '
                                      f'episode started at {episode_start_ns} ns')
            if not oldest_ns <= stamp_ns <= newest_ns:
                raise CommandRejected(
                    'stale', f'stamped {stamp_ns} ns, accepted [{oldest_ns}, {newest_ns}] ns')
        except CommandRejected as err:
            self.counters[err.reason] += 1
            raise
        clipped = np.clip(tau, -self.effort_limit_nm, self.effort_limit_nm)
        if np.any(clipped != tau):
            self.counters['clipped_commands'] += 1
        self.counters['accepted'] += 1
        return clipped
