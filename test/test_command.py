"""The command gate: ordering by name, every rejection reason, clipping, counters."""

import math

from biped_sim.model.description import JOINT_NAMES
from biped_sim.stepping.command import CommandGate, CommandRejected, order_efforts
import numpy as np
import pytest

LIMITS = np.full(len(JOINT_NAMES), 100.0)


def test_efforts_are_reordered_by_name():
    names = list(reversed(JOINT_NAMES))
    efforts = list(range(len(names)))
    tau = order_efforts(names, efforts)
    assert tau[0] == len(names) - 1 and tau[-1] == 0


@pytest.mark.parametrize('names, efforts, reason', [
    (list(JOINT_NAMES), [0.0] * 17, 'length_mismatch'),
    (list(JOINT_NAMES[:-1]) + ['tail'], [0.0] * 18, 'unknown_joint'),
    (list(JOINT_NAMES[:-1]) + [JOINT_NAMES[3]], [0.0] * 18, 'duplicate_joint'),
    (list(JOINT_NAMES[:-2]), [0.0] * 16, 'missing_joint'),
    (list(JOINT_NAMES), [0.0] * 17 + [math.nan], 'non_finite'),
    (list(JOINT_NAMES), [-math.inf] + [0.0] * 17, 'non_finite'),
])
def test_each_malformed_command_is_rejected_and_counted(names, efforts, reason):
    gate = CommandGate(LIMITS)
    with pytest.raises(CommandRejected) as err:
        gate.accept(names, efforts, 10, 10, 10)
    assert err.value.reason == reason
    assert gate.counters[reason] == 1 and gate.counters['accepted'] == 0


def test_stamp_outside_the_window_is_stale():
    gate = CommandGate(LIMITS)
    with pytest.raises(CommandRejected, match='stale'):
        gate.accept(list(JOINT_NAMES), [0.0] * 18, 8, 10, 12)
    gate.accept(list(JOINT_NAMES), [0.0] * 18, 11, 10, 12)
    assert gate.counters['stale'] == 1 and gate.counters['accepted'] == 1


def test_an_answer_to_the_previous_episode_is_counted_apart_from_the_faults():
    from biped_sim.stepping.command import PREVIOUS_EPISODE, REJECT_REASONS
    gate = CommandGate(LIMITS)
    with pytest.raises(CommandRejected) as err:
        gate.accept(list(JOINT_NAMES), [0.0] * 18, 8, 12, 12, episode_start_ns=10)
    assert err.value.reason == PREVIOUS_EPISODE and PREVIOUS_EPISODE not in REJECT_REASONS
    with pytest.raises(CommandRejected, match='non_finite'):      # the content first
        gate.accept(list(JOINT_NAMES), [math.nan] * 18, 8, 12, 12, episode_start_ns=10)
    with pytest.raises(CommandRejected, match='stale'):           # this episode, too old
        gate.accept(list(JOINT_NAMES), [0.0] * 18, 11, 12, 12, episode_start_ns=10)
    assert gate.counters[PREVIOUS_EPISODE] == 1
    assert gate.counters['stale'] == 1 and gate.counters['non_finite'] == 1


def test_accepted_efforts_are_clipped_and_counted():
    gate = CommandGate(LIMITS)
    tau = gate.accept(list(JOINT_NAMES), [500.0] + [-500.0] + [1.0] * 16, 0, 0, 0)
    assert tau[0] == 100.0 and tau[1] == -100.0 and tau[2] == 1.0
    assert gate.counters['clipped_commands'] == 1
    gate.accept(list(JOINT_NAMES), [1.0] * 18, 0, 0, 0)
    assert gate.counters['clipped_commands'] == 1


def test_the_content_is_checked_before_the_stamp():
    gate = CommandGate(LIMITS)
    with pytest.raises(CommandRejected) as err:       # a NaN with a wrong stamp: a NaN
        gate.accept(list(JOINT_NAMES), [math.nan] + [0.0] * 17, 8, 10, 12)
    assert err.value.reason == 'non_finite' and gate.counters['stale'] == 0


def test_an_implausible_effort_is_rejected_not_clipped():
    gate = CommandGate(LIMITS)
    with pytest.raises(CommandRejected) as err:
        gate.accept(list(JOINT_NAMES), [1e9] + [0.0] * 17, 0, 0, 0)
    assert err.value.reason == 'implausible' and gate.counters['accepted'] == 0
    tau = gate.accept(list(JOINT_NAMES), [999.0] + [0.0] * 17, 0, 0, 0)   # 9.99 x: clipped
    assert tau[0] == 100.0 and gate.counters['clipped_commands'] == 1
