"""Realtime pacing: late ticks catch up, early ones wait, a long stall is dropped and counted."""

from biped_sim.stepping.realtime_pacing import RealtimePacer


def test_on_time_ticks_step_one_period_each():
    pacer = RealtimePacer(0.002)
    pacer.restart(10.0)
    assert [pacer.due(10.0 + 0.002 * k) for k in range(1, 6)] == [1, 1, 1, 1, 1]


def test_a_late_tick_catches_up_and_an_early_one_waits():
    pacer = RealtimePacer(0.002)
    pacer.restart(0.0)
    assert pacer.due(0.0069) == 3            # three periods due (rounded), none were stepped
    assert pacer.due(0.0071) == 1
    assert pacer.due(0.0075) == 0            # fired early: nothing is due yet
    assert pacer.due(0.0100) == 1 and pacer.dropped == 0


def test_a_long_stall_is_dropped_beyond_the_catch_up_limit():
    pacer = RealtimePacer(0.002, max_catch_up=5)
    pacer.restart(0.0)
    assert pacer.due(0.050) == 5 and pacer.dropped == 20
    assert pacer.due(0.052) == 1             # back in step with the wall clock after the drop
