"""Dynamics core against independent references: symmetry, RNEA, statics, finite differences."""

from biped_control.dynamics import double_support as ds
from biped_control.dynamics import robot_model as dyn
from biped_sim.model import description as desc
import numpy as np
import pinocchio as pin
import pytest

RNG = np.random.default_rng(11)


@pytest.fixture(scope='module')
def rm():
    return dyn.RobotModel()


def random_state(rm, seed=0):
    rng = np.random.default_rng(seed)
    lo = rm.model.lowerPositionLimit[7:]
    hi = rm.model.upperPositionLimit[7:]
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    q = dyn.configuration(rng.normal(size=3), quat, rng.uniform(lo, hi))
    v = rng.normal(size=rm.model.nv)
    return q, v


def standing_q(rm):
    """Standing pose with the left sole at the world origin, flat."""
    data = rm.new_data()
    q = dyn.configuration([0, 0, 0], [0, 0, 0, 1], desc.standing_pose())
    sole = dyn.sole_placement(rm, data, q, 'left')
    q[:3] = -sole.translation
    return q


def still_sole_velocity(rm, data, q, side, scale):
    """Return a random velocity with `side`'s sole still (base twist from its constraint)."""
    qd = RNG.normal(size=18) * scale
    jac = pin.computeFrameJacobian(rm.model, data, q, rm.sole_frame[side], dyn.LOCAL)
    return np.concatenate([-np.linalg.solve(jac[:, :6], jac[:, 6:] @ qd), qd])


def test_mass_matrix_is_symmetric_positive_definite(rm):
    data = rm.new_data()
    for seed in range(5):
        q, _ = random_state(rm, seed)
        h = dyn.mass_matrix(rm, data, q)
        assert np.allclose(h, h.T)
        assert np.linalg.eigvalsh(h).min() > 0


def test_rnea_at_rest_equals_gravity_torques(rm):
    data = rm.new_data()
    q, _ = random_state(rm, 3)
    zero = np.zeros(rm.model.nv)
    assert np.allclose(pin.rnea(rm.model, data, q, zero, zero), dyn.gravity_torques(rm, data, q))
    assert np.allclose(dyn.nonlinear_effects(rm, data, q, zero), dyn.gravity_torques(rm, data, q))


def test_mass_matrix_and_nonlinear_effects_reproduce_rnea(rm):
    data = rm.new_data()
    q, v = random_state(rm, 4)
    a = RNG.normal(size=rm.model.nv)
    lhs = dyn.mass_matrix(rm, data, q) @ a + dyn.nonlinear_effects(rm, data, q, v)
    assert np.allclose(lhs, pin.rnea(rm.model, data, q, v, a))


def test_static_stance_zmp_is_the_com_ground_projection(rm):
    data = rm.new_data()
    q = standing_q(rm)
    zero_v = np.zeros(rm.model.nv)
    res = dyn.stance_inverse_dynamics(rm, data, q, zero_v, np.zeros(18), 'left')
    com = dyn.com_position(rm, data, q)
    sole = dyn.sole_placement(rm, data, q, 'left').translation
    assert res.force_sole_n[2] == pytest.approx(rm.total_mass_kg * 9.81)
    assert res.zmp_sole_m == pytest.approx(com[:2] - sole[:2], abs=1e-9)
    # The same from the total wrench, whatever the support, wherever the robot stands.
    for shift in ([0.0, 0.0], [1.4, -0.3]):
        q_s = q.copy()
        q_s[:2] += shift
        f, m = dyn.total_ground_wrench_world(rm, data, q_s, zero_v, zero_v)
        assert dyn.zmp_on_plane(f, m)[:2] == pytest.approx(com[:2] + shift, abs=1e-9)


def test_the_com_in_the_sole_frame_ignores_where_the_robot_stands(rm):
    data = rm.new_data()
    q = standing_q(rm)
    com = dyn.com_in_sole_m(rm, data, q, 'left')
    # Standing, the static ZMP (the CoM above the sole) is the stance inverse dynamics' ZMP.
    res = dyn.stance_inverse_dynamics(rm, data, q, np.zeros(rm.model.nv), np.zeros(18), 'left')
    assert com[:2] == pytest.approx(res.zmp_sole_m, abs=1e-9) and com[2] > 0.5
    moved = q.copy()
    moved[:3] += [1.4, -0.3, 0.2]
    moved[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.1, -0.2, 0.7)).coeffs()
    assert dyn.com_in_sole_m(rm, data, moved, 'left') == pytest.approx(com, abs=1e-9)


def test_stance_sole_stays_unaccelerated(rm):
    data = rm.new_data()
    q = standing_q(rm)
    v = still_sole_velocity(rm, data, q, 'left', 0.5)
    qdd = RNG.normal(size=18)
    res = dyn.stance_inverse_dynamics(rm, data, q, v, qdd, 'left')
    a = np.concatenate([res.base_acceleration, qdd])
    pin.forwardKinematics(rm.model, data, q, v, a)
    acc = pin.getFrameAcceleration(rm.model, data, rm.sole_frame['left'], dyn.LOCAL).vector
    assert np.allclose(acc, 0, atol=1e-9)
    # Forward check: applying tau and the ground reaction reproduces the accelerations.
    jac = pin.computeFrameJacobian(rm.model, data, q, rm.sole_frame['left'], dyn.LOCAL)
    f_ext = jac.T @ np.concatenate([res.force_sole_n, res.torque_sole_nm])
    tau_full = np.concatenate([np.zeros(6), res.tau_nm]) + f_ext
    a_fwd = np.linalg.solve(dyn.mass_matrix(rm, data, q),
                            tau_full - dyn.nonlinear_effects(rm, data, q, v))
    assert np.allclose(a_fwd, a, atol=1e-8)


def test_stance_mass_matrix_matches_inverse_dynamics(rm):
    data = rm.new_data()
    q = standing_q(rm)
    v = still_sole_velocity(rm, data, q, 'right', 0.3)
    h_s, nle_s = dyn.stance_mass_matrix(rm, data, q, v, 'right')
    assert np.allclose(h_s, h_s.T) and np.linalg.eigvalsh(h_s).min() > 0
    qdd = RNG.normal(size=18)
    tau = dyn.stance_inverse_dynamics(rm, data, q, v, qdd, 'right').tau_nm
    assert np.allclose(h_s @ qdd + nle_s, tau, atol=1e-8)


def test_tilted_gravity_moves_the_static_zmp(rm):
    tilted = dyn.RobotModel(gravity_world_m_s2=9.81 * np.array([np.sin(0.05), 0, -np.cos(0.05)]))
    data = tilted.new_data()
    q = standing_q(tilted)
    res = dyn.stance_inverse_dynamics(tilted, data, q, np.zeros(24), np.zeros(18), 'left')
    com = dyn.com_position(tilted, data, q)
    # Gravity pulling towards +x: the ZMP is where the gravity line through the CoM meets z = 0.
    expected_x = com[0] + com[2] * np.tan(0.05)
    assert res.zmp_sole_m[0] == pytest.approx(expected_x, abs=1e-9)


def test_generalized_velocity_rotates_the_base_twist(rm):
    quat = np.array([0.0, 0.0, np.sin(0.4), np.cos(0.4)])
    v = dyn.generalized_velocity(quat, [1.0, 0, 0], [0, 0, 0.5], np.zeros(18))
    assert v[:3] == pytest.approx([np.cos(0.8), -np.sin(0.8), 0])
    assert v[3:6] == pytest.approx([0, 0, 0.5])


def test_zmp_on_an_inclined_plane():
    n = np.array([0.0, -np.sin(0.1), np.cos(0.1)])
    p = np.array([0.3, 0.2, 0.2 * np.tan(0.1)])          # a point of the plane through 0
    f = np.array([1.0, 2.0, 600.0])
    m0 = np.cross(p, f) + 5.0 * n                        # pure normal moment at p
    assert dyn.zmp_on_plane(f, m0, np.zeros(3), n) == pytest.approx(p)


def test_double_support_split_reproduces_the_motion(rm):
    data = rm.new_data()
    q = standing_q(rm)
    # Velocity keeping the left sole still; the standing pose has both soles level, so joint
    # rates that keep the right sole still too: take them in the null space of the relative motion.
    jl = pin.computeFrameJacobian(rm.model, data, q, rm.sole_frame['left'], dyn.LOCAL)
    jr = pin.computeFrameJacobian(rm.model, data, q, rm.sole_frame['right'], dyn.LOCAL)
    j_all = np.vstack([jl, jr])
    null = np.linalg.svd(j_all)[2][12:].T            # 24 x 12 basis of velocities keeping both
    v = null @ RNG.normal(size=12) * 0.2
    # Accelerations compatible with the closed chain: J a = -drift, plus any null-space part.
    pin.forwardKinematics(rm.model, data, q, v, np.zeros(24))
    drift = np.concatenate([pin.getFrameAcceleration(rm.model, data, rm.sole_frame[s],
                                                     dyn.LOCAL).vector for s in ('left', 'right')])
    a_chain = -np.linalg.pinv(j_all) @ drift + null @ RNG.normal(size=12)
    tau, wrenches = ds.inverse_dynamics(rm, data, q, v, a_chain[6:])
    # Forward dynamics with both wrenches must give accelerations that keep the soles still.
    f_ext = sum(j.T @ np.concatenate(wrenches[s]) for s, j in (('left', jl), ('right', jr)))
    a = np.linalg.solve(dyn.mass_matrix(rm, data, q),
                        np.concatenate([np.zeros(6), tau]) + f_ext
                        - dyn.nonlinear_effects(rm, data, q, v))
    pin.forwardKinematics(rm.model, data, q, v, a)
    for side in ('left', 'right'):
        acc = pin.getFrameAcceleration(rm.model, data, rm.sole_frame[side], dyn.LOCAL).vector
        assert np.allclose(acc, 0, atol=1e-6)
    # Standing still and symmetric: each foot carries half the weight, CoP under its own sole.
    for force, torque in wrenches.values():
        assert force[2] > 0
        cop = np.array([-torque[1], torque[0]]) / force[2]
        assert np.all(np.abs(cop) < [0.11, 0.06])


def test_split_ground_wrench_shares_by_the_zmp_position():
    left, right = np.array([0.4, 0.09, 0.0]), np.array([0.0, -0.09, 0.0])
    zmp = 0.25 * left + 0.75 * right + np.array([0.01, -0.02, 0.0])
    alpha, cop_l, cop_r = ds.split_ground_wrench(zmp, left, right)
    assert alpha == pytest.approx(0.25, abs=0.03)
    # The shares' CoPs recombine into the ZMP, whatever share is imposed.
    assert alpha * cop_l + (1 - alpha) * cop_r == pytest.approx(zmp)
    alpha, cop_l, cop_r = ds.split_ground_wrench(zmp, left, right, share_point_m=left)
    assert alpha == 1.0 and cop_l == pytest.approx(zmp)


def test_floating_inverse_dynamics_needs_no_external_force(rm):
    data = rm.new_data()
    q, v = random_state(rm, 7)
    qdd = RNG.normal(size=18)
    tau = dyn.floating_inverse_dynamics(rm, data, q, v, qdd)
    a = np.linalg.solve(dyn.mass_matrix(rm, data, q),
                        np.concatenate([np.zeros(6), tau]) - dyn.nonlinear_effects(rm, data, q, v))
    assert np.allclose(a[6:], qdd, atol=1e-8)


def test_stance_affine_dynamics_match_the_inverse_dynamics(rm):
    data = rm.new_data()
    q = standing_q(rm)
    v = still_sole_velocity(rm, data, q, 'left', 0.3)
    h_s, nle_s, w_jac, w0 = dyn.stance_affine_dynamics(rm, data, q, v, 'left')
    for _ in range(3):
        qdd = RNG.normal(size=18) * 5.0
        res = dyn.stance_inverse_dynamics(rm, data, q, v, qdd, 'left')
        assert np.allclose(h_s @ qdd + nle_s, res.tau_nm, atol=1e-8)
        assert np.allclose(w_jac @ qdd + w0, np.concatenate([res.force_sole_n,
                                                             res.torque_sole_nm]), atol=1e-8)


def test_double_support_wrench_map_is_the_sum_of_the_shares(rm):
    data = rm.new_data()
    q = standing_q(rm)
    v = still_sole_velocity(rm, data, q, 'right', 0.3)
    soles = dyn.sole_placements(rm, data, q)
    point = 0.3 * soles['left'].translation + 0.7 * soles['right'].translation
    axes = soles['right'].rotation
    w_jac, w0 = ds.wrench_map(rm, data, q, v, 'right', point)
    for _ in range(3):
        qdd = RNG.normal(size=18) * 3.0
        _, wrenches = ds.inverse_dynamics(rm, data, q, v, qdd, point, base_from='right')
        total = np.zeros(6)
        for side, (f_s, m_s) in wrenches.items():
            rot, pos = soles[side].rotation, soles[side].translation
            f_w = rot @ f_s
            total += np.concatenate([axes.T @ f_w,
                                     axes.T @ (rot @ m_s + np.cross(pos - point, f_w))])
        assert np.allclose(w_jac @ qdd + w0, total, atol=1e-6)
        assert np.allclose(ds.total_wrench(wrenches, soles, 'right', point), total, atol=1e-9)
