"""The capture point and the step adjustment against the linear inverted pendulum's closed form."""

from biped_control.gait import capture_point as cp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

W = cp.omega_rad_s(0.88)


def test_omega_is_the_pendulums_frequency_and_refuses_a_bad_height():
    assert W == pytest.approx(np.sqrt(9.81 / 0.88))
    with pytest.raises(ValueError, match='height'):
        cp.omega_rad_s(0.0)


def test_the_closed_form_solves_the_pendulum_and_the_dcm_diverges_as_exp_omega_t():
    c0, v0, p = np.array([0.02, -0.01]), np.array([0.3, 0.1]), np.array([0.0, 0.05])

    def rhs(_t, s):
        return np.concatenate([s[2:], W ** 2 * (s[:2] - p)])
    sol = solve_ivp(rhs, (0.0, 0.6), np.concatenate([c0, v0]), rtol=1e-10, atol=1e-12)
    c, v = cp.lipm_com_at(c0, v0, p, W, 0.6)
    assert np.allclose(c, sol.y[:2, -1], atol=1e-8) and np.allclose(v, sol.y[2:, -1], atol=1e-8)
    xi0 = cp.capture_point_m(c0, v0, W)
    assert np.allclose(cp.capture_point_m(c, v, W), cp.capture_point_at(xi0, p, W, 0.6))


def test_a_zmp_at_the_capture_point_brings_the_com_to_rest_over_it():
    c0, v0 = np.zeros(2), np.array([0.4, -0.2])
    xi = cp.capture_point_m(c0, v0, W)
    c, v = cp.lipm_com_at(c0, v0, xi, W, 3.0)
    assert np.allclose(c, xi, atol=1e-3) and np.allclose(v, 0.0, atol=1e-2)
    c_short, _ = cp.lipm_com_at(c0, v0, 0.9 * xi, W, 3.0)    # short of it: the CoM runs away
    assert np.linalg.norm(c_short) > 1.0


def test_a_sole_holds_the_capture_point_only_inside_it():
    sole = np.array([0.0, 0.09])
    assert cp.sole_can_hold(sole + [0.10, 0.0], sole, (0.11, 0.06))
    assert not cp.sole_can_hold(sole + [0.10, 0.0], sole, (0.11, 0.06), margin_m=0.02)
    assert not cp.sole_can_hold(sole + [0.0, -0.07], sole, (0.11, 0.06))


def test_the_adjusted_step_keeps_the_nominal_dcm_offset_at_touchdown():
    stance, b = np.array([0.0, 0.09]), np.array([0.05, 0.06])
    xi = np.array([0.05, 0.02])
    plan = cp.adjust_step(xi, stance, +1.0, b, 0.4, W)
    assert not plan.clipped and plan.time_left_s == pytest.approx(0.4)
    # The pendulum over the stance sole for 0.4 s: the DCM lands b from the new foot.
    xi_t = cp.capture_point_at(xi, stance, W, 0.4)
    assert np.allclose(xi_t - plan.position_m, b)
    assert plan.position_m[1] < stance[1]          # the right foot lands right of the left


def test_a_runaway_capture_point_steps_earlier_and_to_the_limit():
    stance, b = np.array([0.0, 0.09]), np.array([0.05, 0.06])
    limits = cp.StepLimits()
    xi = np.array([0.25, 0.09])                    # pushed forward hard
    plan = cp.adjust_step(xi, stance, +1.0, b, 0.6, W, limits)
    assert plan.time_left_s < 0.6
    assert plan.position_m[0] - stance[0] <= limits.max_forward_m + 1e-12
    sideways = cp.adjust_step(np.array([0.0, -0.3]), stance, +1.0, b, 0.6, W, limits)
    width = stance[1] - sideways.position_m[1]
    assert limits.min_width_m - 1e-12 <= width <= limits.max_width_m + 1e-12
