"""The simulator's stepping policy and deviation schedule, without ROS or physics."""

from biped_sim.physics.initial_state import InitialState, SimScenario
from biped_sim.stepping.deviation import DeviationSchedule
from biped_sim.stepping.policy import Fallback, HOLD_REPUBLISH_S, SteppingPolicy
import numpy as np
import pytest

PERIOD_NS = 2_000_000


def policy(lockstep=True, hold_until_first=True, timeout_s=0.5, hold_s=0.01):
    counters = {'missed_deadlines': 0}
    return SteppingPolicy(lockstep, PERIOD_NS, timeout_s, hold_s, hold_until_first, counters)


def test_lockstep_steps_only_with_the_command_of_the_waiting_state():
    p = policy()
    assert p.accepted_stamps() == (0, 0)
    tau = np.ones(18)
    assert p.on_command(tau, 0) is tau
    p.stepped()
    assert p.t_ns == PERIOD_NS and p.accepted_stamps() == (PERIOD_NS, PERIOD_NS)


def test_lockstep_waits_without_a_wall_clock_bound_and_counts_missed_deadlines():
    p = policy()
    p.on_command(np.zeros(18), 0)
    p.stepped()
    p.published(10.0)
    assert p.watchdog(10.4) == 'none'
    assert p.watchdog(10.6) == 'missed' and p.waiting
    p.published(10.6)                     # the node sends the state again
    assert p.watchdog(11.2) == 'missed'
    assert p.counters['missed_deadlines'] == 2 and p.t_ns == PERIOD_NS   # time stood still
    p.on_command(np.zeros(18), PERIOD_NS)
    assert not p.waiting


def test_before_the_first_command_the_state_is_republished_without_a_missed_deadline():
    p = policy()
    p.published(0.0)
    assert p.watchdog(1.0) == 'publish' and p.counters['missed_deadlines'] == 0
    q = policy(hold_until_first=False)
    q.published(0.0)
    assert q.watchdog(1.0) == 'missed'


def test_a_reset_defers_the_state_and_moves_time_on():
    p = policy()
    p.on_command(np.zeros(18), 0)
    p.stepped()
    p.reset(5.0)
    assert p.t_ns == 2 * PERIOD_NS and p.episode_start_ns == p.t_ns and not p.any_command
    assert p.watchdog(5.0) == 'publish'
    p.published(5.0)
    assert p.watchdog(5.01) == 'none'
    assert p.t_episode_s() == 0.0


def test_realtime_applies_a_held_command_until_it_is_too_old_then_the_fallback():
    p = policy(lockstep=False, hold_s=0.004)
    p.start(0.0)
    assert p.accepted_stamps() == (-4_000_000, 0)
    tau = np.full(18, 2.0)
    assert p.on_command(tau, 0) is None
    plan = p.realtime_tick(0.002 * 4)         # four periods due at once: stamps 0..6 ms
    for _ in plan.commands:
        p.stepped()
    assert [c is tau for c in plan.commands] == [True, True, True, False]
    assert plan.stale and p.command_age_counts == {'0': 1, '1': 1, '2+': 1}


def test_realtime_waits_for_the_first_command_and_republishes_at_its_pace():
    p = policy(lockstep=False)
    p.start(0.0)
    p.published(0.0)
    plan = p.realtime_tick(0.002)
    assert plan.commands == [] and not plan.republish
    assert p.realtime_tick(HOLD_REPUBLISH_S + 0.001).republish
    p.on_command(np.zeros(18), 0)
    assert len(p.realtime_tick(HOLD_REPUBLISH_S + 0.003).commands) == 1   # clock restarted


def test_realtime_reports_periods_the_pacer_drops():
    p = policy(lockstep=False, hold_until_first=False)
    p.start(0.0)
    plan = p.realtime_tick(0.1)               # 50 periods late, 5 caught up
    assert len(plan.commands) == 5 and plan.newly_dropped == 45
    assert all(c is None for c in plan.commands) and not plan.stale   # no command ever


def test_the_hold_fallback_keeps_the_pose_it_began_with_until_a_command():
    f = Fallback('hold')
    first = f.target(np.zeros(18))
    assert np.array_equal(f.target(np.ones(18)), first)
    f.clear()
    assert np.array_equal(f.target(np.ones(18)), np.ones(18))
    assert Fallback('damp').target(np.zeros(18)) is None
    with pytest.raises(ValueError, match='fallback'):
        Fallback('freeze')


class Plant:
    """Records the deviations it is given."""

    def __init__(self):
        self.calls = []

    def perturb_joints(self, dq, keep):
        """Record and return the deviation."""
        self.calls.append((dq, keep))
        return dq


def test_the_deviation_is_due_once_at_the_first_state_at_its_time_and_again_after_restart():
    dq = np.full(18, 0.1)
    sc = SimScenario(InitialState(q_rad=np.zeros(18)), t_start_s=1.0, perturb_at_s=1.5,
                     deviation_rad=dq, perturb_stance='left')
    schedule, plant = DeviationSchedule(sc), Plant()
    times = [k * 0.002 for k in range(400)]
    applied = [t for t in times if schedule.apply_if_due(plant, t) is not None]
    assert len(applied) == 1 and abs(applied[0] - 0.5) < 1e-9
    assert plant.calls == [(dq, 'left')]
    schedule.restart()
    assert schedule.due(0.6) and not schedule.due(0.7)
    assert not DeviationSchedule(None).due(10.0)
    assert not DeviationSchedule(SimScenario(sc.initial)).due(10.0)
