"""Which posture offsets the tracking node's step recovery gets (`nodes/offset_feed.py`)."""

from biped_control.nodes.offset_feed import offset_of, OffsetFeed
from biped_sim.model.description import JOINT_NAMES
import numpy as np

N = len(JOINT_NAMES)


def offsets(value: float):
    """Return a P2's fields carrying offsets of `value` rad (rates twice it)."""
    return list(JOINT_NAMES), [value] * N, [2 * value] * N


def test_a_p2_carries_offsets_only_as_18_finite_values_of_the_joints_in_order():
    dq, dqd = offset_of(*offsets(0.1))
    assert np.all(dq == 0.1) and np.all(dqd == 0.2)
    names, pos, vel = offsets(0.1)
    assert offset_of([], [], []) is None                       # an empty P2
    assert offset_of(names[:6], [], []) is None                # an additive one
    assert offset_of(names[::-1], pos, vel) is None            # another order
    assert offset_of(names, pos[:-1], vel) is None
    assert offset_of(names, pos, [np.nan] + vel[1:]) is None


def test_lockstep_waits_for_the_p2_of_the_state_before_while_it_has_a_publisher():
    feed = OffsetFeed(lockstep=True)
    assert feed.for_state(0, publishers=1) == (True, None)     # the episode's first state
    feed.mark_tracked(0, None)
    assert feed.for_state(2, publishers=1) == (False, None)    # P2 of state 0 not yet here
    assert feed.for_state(2, publishers=0) == (True, None)     # ... and nobody will send it
    feed.add(0, offset_of(*offsets(0.1)))
    ready, offset = feed.for_state(2, publishers=1)
    assert ready and np.all(offset[0] == 0.1)
    feed.mark_tracked(2, offset)
    feed.add(2, None)                                          # an empty P2 for state 2
    assert feed.for_state(2, publishers=1)[1] is offset        # state 2 again: the same
    assert feed.for_state(4, publishers=1) == (True, None)
    feed.reset()                                               # a new episode
    assert feed.for_state(6, publishers=1) == (True, None)


def test_lockstep_does_not_wait_for_a_compensator_that_never_saw_the_state_before():
    feed = OffsetFeed(lockstep=True)
    for stamp in (0, 2, 4):                                    # no compensator yet
        assert feed.for_state(stamp, publishers=0) == (True, None)
        feed.mark_tracked(stamp, None)
    feed.add(6, offset_of(*offsets(0.1)))                      # it joins at state 6
    assert feed.for_state(6, publishers=1) == (True, None)     # no P2 for 4, none for 2 either
    feed.mark_tracked(6, None)
    ready, offset = feed.for_state(8, publishers=1)
    assert ready and np.all(offset[0] == 0.1)
    feed.mark_tracked(8, offset)
    assert feed.for_state(10, publishers=1) == (False, None)   # it answered 6: wait for 8's


def test_realtime_takes_the_newest_p2_older_than_the_state_without_waiting():
    feed = OffsetFeed(lockstep=False)
    feed.mark_tracked(0, None)
    assert feed.for_state(4, publishers=1) == (True, None)     # none yet: none
    feed.add(2, offset_of(*offsets(0.2)))
    feed.add(6, offset_of(*offsets(0.3)))                      # newer than the state
    ready, offset = feed.for_state(4, publishers=1)
    assert ready and np.all(offset[0] == 0.2)
