"""The base twist from the stance sole, checked against the gyro (`dynamics.base_velocity`)."""

from pathlib import Path
import sys

from biped_control.dynamics import base_velocity as bv
from biped_control.dynamics import robot_model as dyn
from biped_control.gait import footsteps as fs
from biped_control.gait import scenarios
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.study import cases
from biped_control.study.garic_trials import CompensatorHook
from biped_control.study.trials import run_trial
from biped_sim.model import description as desc
from biped_sim.ros.harness import GraphHarness
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pinocchio as pin
import pytest
from sensor_msgs.msg import Imu, JointState

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'bench'))
from push_recovery import push_time_ns, trunk_push  # noqa: E402, I100
from step_recovery_cost import nominal_state  # noqa: E402, I100


@pytest.fixture(scope='module')
def setting():
    gait = scenarios.build('walk', steps=5).gait
    st = fs.plan_steps(fs.GaitParams(**gait.params))[2]
    k = int(round(0.5 * (st.liftoff_s + st.touchdown_s) / (gait.t[1] - gait.t[0])))
    rm = dyn.RobotModel()
    return gait, k, fs.OTHER[st.side], rm


def gyro_of(rm, q, v):
    """Return the trunk's angular velocity in its own axes for (q, v): what the IMU reads."""
    frame = rm.model.getFrameId(desc.TRUNK_LINK)
    return pin.computeFrameJacobian(rm.model, rm.new_data(), q, frame, dyn.LOCAL)[3:] @ v


def test_a_sole_at_rest_keeps_the_kinematic_twist_bit_for_bit(setting):
    gait, k, stance, rm = setting
    q, v_true = nominal_state(gait, k)
    frames = rm.sole_frame[stance], rm.model.getFrameId(desc.TRUNK_LINK)
    alone, used_alone = bv.base_velocity(rm, rm.new_data(), q, v_true[6:], *frames)
    checked, used = bv.base_velocity(rm, rm.new_data(), q, v_true[6:], *frames,
                                     gyro_of(rm, q, v_true))
    assert not used_alone and not used
    assert np.array_equal(alone, checked)
    np.testing.assert_allclose(checked, v_true, atol=1e-6)     # the nominal's sole is at rest


def test_a_rolling_sole_gives_way_to_the_gyro(setting):
    gait, k, stance, rm = setting
    q, v_true = nominal_state(gait, k)
    # The stance ankle rolls at 20 rad/s while the body moves as the nominal's: the sole is not
    # at rest (an impact rolling the foot flat).
    ankle = 6 + desc.JOINT_NAMES.index(f'{stance[0]}_ankle_roll')
    v_true[ankle] += 20.0
    frames = rm.sole_frame[stance], rm.model.getFrameId(desc.TRUNK_LINK)
    kinematic, _ = bv.base_velocity(rm, rm.new_data(), q, v_true[6:], *frames)
    v, used = bv.base_velocity(rm, rm.new_data(), q, v_true[6:], *frames,
                               gyro_of(rm, q, v_true))
    assert used
    assert np.max(np.abs(kinematic[3:6] - v_true[3:6])) > 10.0    # the sole's twist: far off
    np.testing.assert_allclose(v[3:6], v_true[3:6], atol=1e-9)   # the rotation: the gyro's
    np.testing.assert_array_equal(v[6:], v_true[6:])
    # The translation keeps the sole's origin at rest, which rolls about the ankle: within the
    # ankle's height times its rate of the truth, against metres per second from the sole.
    assert np.linalg.norm(v[:3] - v_true[:3]) < 0.15 * 20.0
    assert np.linalg.norm(kinematic[:3] - v_true[:3]) > 5 * np.linalg.norm(v[:3] - v_true[:3])


def test_a_missing_or_non_finite_gyro_leaves_the_kinematic_twist(setting):
    gait, k, stance, rm = setting
    q, v_true = nominal_state(gait, k)
    v_true[6 + desc.JOINT_NAMES.index(f'{stance[0]}_ankle_roll')] += 20.0
    frames = rm.sole_frame[stance], rm.model.getFrameId(desc.TRUNK_LINK)
    kinematic, _ = bv.base_velocity(rm, rm.new_data(), q, v_true[6:], *frames)
    for gyro in (None, np.array([np.nan, 0.0, 0.0]), np.zeros(2)):
        v, used = bv.base_velocity(rm, rm.new_data(), q, v_true[6:], *frames, gyro)
        assert not used
        assert np.array_equal(v, kinematic)


@pytest.mark.slow
def test_a_late_touchdown_after_a_push_does_not_throw_the_robot_off(monkeypatch):
    # 200 N backwards in the last 0.1 s of step 3's swing: the landing foot's impact rolls it
    # flat (its ankle at 27 rad/s). Read as a base that turns at 26 rad/s, the law's Coriolis
    # terms asked for 10^4 N m and both feet left the ground (a fall at 3.43 s); with the gyro
    # the walk goes on (bench/RESULTS.md, "Touchdown rates").
    sc = scenarios.build('walk', steps=6)
    single_support_s = fs.GaitParams(**sc.gait.params).single_support_s
    push = trunk_push(200.0, 180.0, push_time_ns(sc.gait, 3, single_support_s - 0.1))
    log = run_trial(sc, pushes=[push])
    assert log.fell_at_s is None and log.gyro_twists > 0
    assert log.base_position_m[-1][2] > 0.8
    monkeypatch.setattr(bv, 'RATE_TOLERANCE_RAD_S', np.inf)     # the sole's kinematics alone
    assert run_trial(sc, pushes=[push]).fell_at_s is not None


def synthetic_state(gait, t_start_s, t_ns, ankle_roll_rate_rad_s, gyro_rad_s):
    """Return the node's inputs of one standing state: the left sole loaded, its ankle rolling."""
    k = int(np.argmin(np.abs(gait.t - t_start_s)))
    stamp = Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
    rates = np.zeros(len(desc.JOINT_NAMES))
    rates[desc.JOINT_NAMES.index('l_ankle_roll')] = ankle_roll_rate_rad_s
    js = JointState(name=list(desc.JOINT_NAMES), position=gait.q[k].tolist(),
                    velocity=rates.tolist())
    imu = Imu()
    imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w = (
        float(v) for v in gait.base_pose[k][3:])
    imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = (
        float(v) for v in gyro_rad_s)
    out = {'joints': js, 'imu': imu}
    for side, fz in (('left', 700.0), ('right', 0.0)):
        out[side] = WrenchStamped()
        out[side].wrench.force.z = fz
    for msg in out.values():
        msg.header.stamp = stamp
    return out


def kinematic_gyro(ctl, gait, t_start_s, ankle_roll_rate_rad_s):
    """Return the trunk rate [rad/s, trunk axes] that the left sole at rest implies."""
    k = int(np.argmin(np.abs(gait.t - t_start_s)))
    rates = np.zeros(len(desc.JOINT_NAMES))
    rates[desc.JOINT_NAMES.index('l_ankle_roll')] = ankle_roll_rate_rad_s
    q, v = ctl.base_state(gait.q[k], rates, gait.base_pose[k][3:], 'left')
    return gyro_of(ctl.rm, q, v)


def test_the_tracking_node_passes_the_imu_gyro_to_the_law():
    with GraphHarness() as h:
        node = h.add(TrackingNode)
        node._on_episode(Time())
        gait, t0 = node.scenario.gait, node.scenario.t_start_s
        consistent = kinematic_gyro(node.controller, gait, t0, 20.0)
        assert abs(consistent[0]) > 10.0      # the sole's roll, read as the trunk's
        cases = [(20.0, consistent, 0),       # the gyro agrees: the sole's twist is kept
                 (20.0, np.zeros(3), 1),      # a trunk at rest: the sole is not
                 (0.0, np.array([0.0, 5.0, 0.0]), 2)]
        for k, (rate, gyro, expected) in enumerate(cases):
            for key, msg in synthetic_state(gait, t0, k * 2_000_000, rate, gyro).items():
                node._on(key, msg)
            assert node.controller.gyro_twists == expected, (k, rate, gyro)
        assert node.last_stamp_ns == 4_000_000      # each state was tracked


def test_the_posture_compensators_copy_of_the_law_gets_the_gyro():
    sc = scenarios.build('walk', steps=10)
    comp = cases.make_compensator('fuzzy', cases.load_rules(), 0)
    CompensatorHook.for_trial(comp, sc.gait)         # gives it its copy of the law
    gait, t0 = sc.gait, sc.t_start_s
    k = int(np.argmin(np.abs(gait.t - t0)))
    rates = np.zeros(len(desc.JOINT_NAMES))
    rates[desc.JOINT_NAMES.index('l_ankle_roll')] = 20.0
    p1 = np.zeros(len(desc.JOINT_NAMES))
    args = (np.zeros(2), {'left': 700.0, 'right': 0.0}, t0, gait.q[k], rates, gait.q[k],
            gait.qd[k], gait.base_pose[k][3:], p1)
    consistent = kinematic_gyro(comp.controller, gait, t0, 20.0)
    assert comp.step_state(*args, consistent) is not None
    assert comp.controller.gyro_twists == 0
    comp.step_state(*args, np.zeros(3))
    assert comp.controller.gyro_twists == 1
