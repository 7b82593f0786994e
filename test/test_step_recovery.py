"""Balance recovery by stepping (`gait.step_recovery`): decision, plan, and a push it survives."""

from pathlib import Path
import sys

from biped_control.gait import footsteps as fs
from biped_control.gait import scenarios
from biped_control.gait.capture_point import StepLimits
from biped_control.gait.step_recovery import RecoveryParams, StepRecovery
from biped_control.study import cases
from biped_control.study.trials import run_trial
from biped_control.tracking.computed_torque import TrackingController
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'bench'))
from push_recovery import push_time_ns, trunk_push  # noqa: E402, I100
from step_recovery_cost import nominal_state  # noqa: E402, I100


@pytest.fixture(scope='module')
def gait():
    return scenarios.build('walk', steps=5).gait


def mid_single_support(gait, step):
    """Return (sample, stance) in the middle of the single support of step `step` (0-based)."""
    st = fs.plan_steps(fs.GaitParams(**gait.params))[step]
    t = 0.5 * (st.liftoff_s + st.touchdown_s)
    return int(round(t / (gait.t[1] - gait.t[0]))), fs.OTHER[st.side], st


def test_the_nominal_itself_never_moves_a_foot(gait):
    rec = StepRecovery(gait)
    for k in range(0, gait.t.size, 5):
        code = int(gait.stance[k])
        if code != fs.DSP:
            q, v = nominal_state(gait, k)
            assert rec.update(float(gait.t[k]), q, v, fs.STANCE_NAME[code]) is None
    assert rec.adjustments == [] and rec.reference(100) is None


def test_a_lateral_velocity_moves_the_foot_by_the_capture_point_law(gait):
    k, stance, st = mid_single_support(gait, 2)
    rec = StepRecovery(gait)
    side = -1.0 if stance == 'left' else 1.0          # towards the swing foot's side
    dv = 0.25 * side
    q, v = nominal_state(gait, k, (0.0, dv, 0.0))
    adj = rec.update(float(gait.t[k]), q, v, stance)
    assert adj is not None and adj.step == 2
    tau = st.touchdown_s - gait.t[k]
    # The CoM velocity error dv is a capture-point error dv / omega, grown by e^(omega tau).
    expected = dv / rec.omega * np.exp(rec.omega * tau)
    assert adj.xi_error_m[1] == pytest.approx(dv / rec.omega, rel=0.05)
    assert adj.du_m[1] == pytest.approx(expected, rel=0.05)
    assert abs(adj.du_m[0]) < 1e-9         # the sole absorbs the x error (there is none)
    # The plan starts where the robot is and lands the swing sole on the new foothold.
    q0, _, _, _, _ = rec.reference(k)
    assert np.max(np.abs(q0 - gait.q[k])) < 0.05
    k_td = int(round(st.touchdown_s / rec.dt_s))
    tgt = rec.plan.targets(k_td, st.touchdown_s, rec.plan.com_offset(k_td))
    assert tgt.sole_pos_m[st.side][:2] == pytest.approx(
        [st.x_to_m, fs.foot_y(rec.p, st.side) + adj.du_m[1]], abs=1e-9)
    # Once settled, the joints are the nominal's and only the ZMP stays shifted.
    k_late = adj.k_settled + 10
    q1, qd1, _, zmp, _ = rec.reference(k_late)
    assert np.array_equal(q1, gait.q[k_late]) and np.array_equal(qd1, gait.qd[k_late])
    assert zmp == pytest.approx(gait.zmp_nominal[k_late] + adj.du_m, abs=2e-3)
    assert rec.plan.settle_error_m() < 2e-3
    rec.reset()
    assert rec.reference(k) is None


def test_the_foothold_stays_within_the_legs_reach(gait):
    k, stance, st = mid_single_support(gait, 2)
    limits = StepLimits(max_width_m=0.25)
    rec = StepRecovery(gait, RecoveryParams(limits=limits))
    side = -1.0 if stance == 'left' else 1.0
    q, v = nominal_state(gait, k, (0.0, 0.8 * side, 0.0))
    adj = rec.update(float(gait.t[k]), q, v, stance)
    assert adj is not None
    width = abs(fs.foot_y(rec.p, st.side) + adj.du_m[1] - fs.foot_y(rec.p, stance))
    assert width == pytest.approx(limits.max_width_m, abs=1e-9)


def test_no_step_close_to_touchdown_nor_in_double_support(gait):
    _, stance, st = mid_single_support(gait, 2)
    rec = StepRecovery(gait)
    side = -1.0 if stance == 'left' else 1.0
    for t in (st.touchdown_s - 0.5 * rec.params.lock_time_s, st.touchdown_s + 0.05):
        k = int(round(t / rec.dt_s))
        q, v = nominal_state(gait, k, (0.0, 0.5 * side, 0.0))
        assert rec.update(float(gait.t[k]), q, v, stance) is None


def test_the_tracking_core_follows_the_plan_and_starts_over_on_a_new_episode(gait):
    k, stance, _ = mid_single_support(gait, 2)
    ctl = TrackingController(gait, recovery=RecoveryParams())
    side = -1.0 if stance == 'left' else 1.0
    q, v = nominal_state(gait, k, (0.0, 0.3 * side, 0.0))
    quat = gait.base_pose[k][3:]     # the trunk is upright like the pelvis in the nominal
    contact = {stance: True, fs.OTHER[stance]: False}
    out = ctl.torque(float(gait.t[k]), gait.q[k], v[6:], quat, contact)
    assert np.all(np.isfinite(out.tau_nm))
    # The base twist comes from the stance sole here, so the robot's lateral velocity is what
    # the joints' rates imply: none. A nominal state moves no foot.
    assert ctl.recovery.adjustments == []
    for i in range(1, 30):       # the capture-point error is low-passed over a few periods
        q, v = nominal_state(gait, k + i, (0.0, 0.3 * side, 0.0))
        if ctl.recovery.update(float(gait.t[k + i]), q, v, stance):
            break
    assert len(ctl.recovery.adjustments) == 1
    k += i
    out = ctl.torque(float(gait.t[k + 1]), gait.q[k + 1], gait.qd[k + 1], quat, contact)
    assert not np.array_equal(out.reference.q, gait.q[k + 1])
    ctl.torque(0.0, gait.q[0], gait.qd[0], gait.base_pose[0][3:])    # the clock went back
    assert ctl.recovery.adjustments == []


@pytest.mark.slow
def test_stepping_survives_a_push_that_tracking_alone_does_not():
    sc = scenarios.build('walk', steps=5)
    # Backwards in mid single support of step 3: tracking alone survives about 300 N there,
    # with stepping about 800 N (bench/RESULTS.md).
    push = trunk_push(500.0, 180.0, push_time_ns(sc.gait, 3))
    without = run_trial(sc, pushes=[push])
    with_steps = run_trial(sc, pushes=[push], recovery=RecoveryParams())
    assert without.fell_at_s is not None
    assert with_steps.fell_at_s is None
    assert with_steps.base_position_m[-1][2] > 0.8


@pytest.mark.slow
def test_unpushed_walks_take_no_step_and_stay_bit_identical():
    for slope in ((0.0, 0.0), (3.0, 2.0)):      # the main job's 10-step walks
        sc = scenarios.build('walk', steps=10)
        a = run_trial(sc, slope=slope)
        b = run_trial(sc, slope=slope, recovery=RecoveryParams())
        assert b.recovery_steps == [] and b.fell_at_s is None, slope
        # The stance sole stays at rest: the base twist is the kinematic one throughout.
        assert a.gyro_twists == b.gyro_twists == 0, slope
        assert np.array_equal(a.zmp_error_m, b.zmp_error_m, equal_nan=True), slope
        assert np.array_equal(a.joint_error_rad, b.joint_error_rad), slope


def graph_walk_with_push(recovery: str, push):
    """Walk 5 steps through the four-node graph in lockstep, pushed; return the sim node."""
    from biped_control.nodes.mux_node import TorqueMuxNode
    from biped_control.nodes.scenario_sim_node import ScenarioSimNode
    from biped_control.nodes.tracking_node import TrackingNode
    from biped_control.nodes.zmp_node import ZmpEstimatorNode
    from biped_sim.ros import topics
    from biped_sim.ros.harness import GraphHarness
    from biped_sim.ros.messages import push_msg
    from geometry_msgs.msg import WrenchStamped
    params = {'scenario': 'walk', 'steps': 5, 'recovery': recovery}
    with GraphHarness() as h:
        for node in (ZmpEstimatorNode, TrackingNode, TorqueMuxNode):
            h.add(node, params)
        sim = h.add(ScenarioSimNode, params)
        pub = h.helper('pusher').create_publisher(WrenchStamped, topics.PUSH, 10)
        assert h.spin_until(lambda: pub.get_subscription_count() > 0, 60)
        pub.publish(push_msg(push))
        assert h.spin_until(lambda: sim.push_counts['pushes_accepted'] == 1, 10)
        end_ns = int(6.0e9)
        assert h.spin_until(lambda: sim.t_ns >= end_ns or sim.reported_fall, 600)
        return sim.reported_fall, sim.physics.state().base_position_world_m


@pytest.mark.integration
def test_in_the_lockstep_graph_stepping_survives_the_push_that_topples_tracking():
    gait = scenarios.build('walk', steps=5).gait
    push = trunk_push(500.0, 180.0, push_time_ns(gait, 3))
    fell_without, _ = graph_walk_with_push('none', push)
    fell_with, base = graph_walk_with_push('stepping', push)
    assert fell_without and not fell_with
    assert base[2] > 0.8 and base[0] > 1.2        # upright, walked on


def test_the_clock_past_the_gait_end_holds_the_plan_at_its_last_sample(gait):
    # The tracking node keeps answering states after the nominal ends (held at rest).
    rec = StepRecovery(gait)
    q, v = nominal_state(gait, gait.t.size - 1)
    for t in (gait.t[-1] + 0.002, gait.t[-1] + 5.0):
        assert rec.update(float(t), q, v, 'left', single=False) is None
    assert not rec.active_at(gait.t[-1] + 5.0) and rec.plan.sample(-1.0) == 0


def test_a_step_the_legs_cannot_reach_is_refused_and_counted(gait):
    k, stance, _ = mid_single_support(gait, 2)
    rec = StepRecovery(gait, RecoveryParams(limits=StepLimits(max_width_m=1.5)))
    side = -1.0 if stance == 'left' else 1.0
    q, v = nominal_state(gait, k, (0.0, 3.0 * side, 0.0))
    assert rec.update(float(gait.t[k]), q, v, stance) is None
    assert rec.refused == 1 and rec.adjustments == []
    # Refused, it is not tried again at once (each try checks the plan's reach by IK).
    assert rec.update(float(gait.t[k + 1]), q, v, stance) is None and rec.refused == 1


@pytest.mark.slow
def test_the_posture_compensators_offsets_move_no_foothold_on_a_steep_slope(monkeypatch):
    # 5 deg uphill with the fuzzy posture compensator and stepping, nothing pushing: the
    # compensator's offsets move the CoM on purpose. Read as a capture-point error they moved
    # footholds and the walk fell (at 3.41 s); as part of the plan they move none.
    slope = (5.0, 0.0)
    sc = scenarios.build('walk', steps=10, slope_sagittal_deg=slope[0])

    def walk():
        compensator = cases.make_compensator('fuzzy', cases.load_rules(compensation='posture'),
                                             0, compensation='posture')
        return cases.run('fuzzy', sc, slope, 0, compensator, recovery=RecoveryParams())
    r = walk()
    assert r.fell_at_s is None and r.recovery_steps == ()
    monkeypatch.setattr(StepRecovery, '_offset_state',
                        lambda *args: (np.zeros(2), np.zeros(2)))     # the offsets left out
    r = walk()
    assert r.recovery_steps and r.fell_at_s is not None
