"""The legs' clearance (`dynamics.leg_clearance`) and the step recovery that keeps it."""

from pathlib import Path
import sys

from biped_control.dynamics.leg_clearance import box_gap_m, LegClearance, segment_distance_m
from biped_control.dynamics.robot_model import RobotModel
from biped_control.gait import footsteps as fs
from biped_control.gait import scenarios
from biped_control.gait import shifted_plan
from biped_control.gait.capture_point import StepLimits
from biped_control.gait.step_recovery import RecoveryParams, StepRecovery
from biped_sim.model import description as desc
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'bench'))
from step_recovery_cost import nominal_state  # noqa: E402, I100


def test_segment_distance_against_closed_forms():
    p = np.array
    # Skew lines: the common perpendicular (the z axis between x at z=0 and y at z=1).
    assert segment_distance_m(p([-1., 0, 0]), p([1., 0, 0]), p([0, -1., 1]), p([0, 1., 1])) \
        == pytest.approx(1.0)
    # Parallel, overlapping: their distance; parallel, apart along the axis: end to end.
    assert segment_distance_m(p([0., 0, 0]), p([1., 0, 0]), p([0.5, 0.3, 0]), p([2., 0.3, 0])) \
        == pytest.approx(0.3)
    assert segment_distance_m(p([0., 0, 0]), p([1., 0, 0]), p([4., 0, 0]), p([5., 0, 0])) \
        == pytest.approx(3.0)
    # An end against the inside of the other; crossing segments touch.
    assert segment_distance_m(p([0., 0, 0]), p([2., 0, 0]), p([1., 0.5, 0]), p([1., 2., 0])) \
        == pytest.approx(0.5)
    assert segment_distance_m(p([-1., 0, 0]), p([1., 0, 0]), p([0, -1., 0]), p([0, 1., 0])) \
        == pytest.approx(0.0, abs=1e-12)


def test_box_gap_is_a_distance_apart_and_a_depth_when_overlapping():
    unit = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    assert box_gap_m(unit, unit + [3.0, 0.0, 0.0]) == pytest.approx(2.0)
    assert box_gap_m(unit, unit + [2.0, 2.0, 0.0]) == pytest.approx(np.sqrt(2.0))
    assert box_gap_m(unit, unit + [0.75, 0.5, 0.0]) == pytest.approx(-0.25)


def test_the_nominal_walk_keeps_its_legs_apart_and_crossed_legs_overlap():
    gait = scenarios.build('walk', steps=5).gait
    lc = LegClearance(RobotModel())
    least = min(lc.least_m(np.concatenate([gait.base_pose[k], gait.q[k]]))
                for k in range(0, gait.t.size, 10))
    # Thighs of radius 0.07 m on hips 0.18 m apart: about 4 cm between them when upright.
    assert 0.02 < least < 0.045
    q = np.concatenate([gait.base_pose[0], gait.q[0]])
    roll = 7 + np.array([desc.JOINT_NAMES.index(n) for n in ('l_hip_roll', 'r_hip_roll')])
    q[roll] += [-0.1, 0.1]                       # both legs swung inwards, feet together
    gaps = lc.gaps_m(q)
    assert gaps['shanks'] < 0.0 and gaps['feet'] < 0.0


@pytest.fixture(scope='module')
def stance_side_push_state():
    gait = scenarios.build('walk', steps=5).gait
    st = fs.plan_steps(fs.GaitParams(**gait.params))[2]
    k = int(round(0.5 * (st.liftoff_s + st.touchdown_s) / (gait.t[1] - gait.t[0])))
    stance = fs.OTHER[st.side]
    towards_stance = 1.0 if stance == 'left' else -1.0
    return gait, k, stance, nominal_state(gait, k, (0.0, 0.25 * towards_stance, 0.0))


def test_a_step_that_would_cross_the_legs_is_taken_narrower_only_as_far_as_they_clear(
        stance_side_push_state, monkeypatch):
    gait, k, stance, (q, v) = stance_side_push_state
    # Narrow steps allowed: only the legs' clearance limits how far the foot moves in.
    params = RecoveryParams(limits=StepLimits(min_width_m=0.0), adapt_timing=False)
    monkeypatch.setattr(shifted_plan, 'LEG_CLEARANCE_M', -np.inf)
    free = StepRecovery(gait, params)
    wanted = free.update(float(gait.t[k]), q, v, stance)
    monkeypatch.undo()
    rec = StepRecovery(gait, params)
    taken = rec.update(float(gait.t[k]), q, v, stance)

    def least_along(r, adj):
        return min(r.plan.clearance.least_m(q_ik) for _, q_ik, _ in r.plan.course(adj))
    assert least_along(free, wanted) < 0.0                   # the legs would pass through
    assert taken is not None
    assert least_along(rec, taken) >= shifted_plan.LEG_CLEARANCE_M
    # The foot moves towards the stance foot, less far than wanted (the plan halved once).
    assert np.sign(taken.du_m[1]) == np.sign(wanted.du_m[1])
    assert abs(taken.du_m[1]) == pytest.approx(0.5 * abs(wanted.du_m[1]))
