"""The double-support reaction redistributed over both soles (`dynamics.wrench_distribution`)."""

from biped_control.dynamics import double_support as ds
from biped_control.dynamics import robot_model as dyn
from biped_control.dynamics import wrench_distribution as wd
from biped_sim.model import description as desc
import numpy as np
import pinocchio as pin
import pytest

HALF = (0.11, 0.06)                       # the sole's half-sizes [m]
FLAT = {'left': pin.SE3(np.eye(3), np.array([0.0, 0.09, 0.0])),
        'right': pin.SE3(np.eye(3), np.array([0.0, -0.09, 0.0]))}


def common_offset_split(zmp, soles, share, total_n=700.0):
    """Return the law's split of a vertical reaction at `zmp`, shared at `share` (left)."""
    point = share * soles['left'].translation + (1 - share) * soles['right'].translation
    _, cop_l, cop_r = ds.split_ground_wrench(zmp, soles['left'].translation,
                                             soles['right'].translation, point)
    out = {}
    for side, s, cop in (('left', share, cop_l), ('right', 1 - share, cop_r)):
        f = np.array([0.0, 0.0, s * total_n])
        out[side] = (f, np.cross(cop - soles[side].translation, f))
    return out


def world_total(wrenches, soles):
    return sum(wd.wrench_to_world(soles[s].rotation, soles[s].translation, np.zeros(3))
               @ np.concatenate(wrenches[s]) for s in wrenches)


def moved(wrenches, dw):
    return {s: (wrenches[s][0] + dw[s][:3], wrenches[s][1] + dw[s][3:]) for s in wrenches}


def cop(w):
    return np.array([-w[1][1], w[1][0]]) / w[0][2]


def test_the_split_moves_load_onto_the_sole_under_the_zmp_and_keeps_the_total():
    # The ZMP above the right sole's centre, shared half and half: both CoPs 9 cm to the right,
    # off both soles; moved, each is on its sole, the left keeps its floor, the total stays.
    w = common_offset_split(np.array([0.0, -0.09, 0.0]), FLAT, 0.5)
    assert all(abs(cop(w[s])[1]) > 0.08 for s in w)
    dw = wd.redistribute(w, FLAT, {'left': 80.0, 'right': 80.0}, *HALF, 0.7)
    new = moved(w, dw)
    assert np.allclose(world_total(new, FLAT), world_total(w, FLAT), atol=1e-6)
    for s in new:
        assert np.all(np.abs(cop(new[s])) <= np.array(HALF) + 1e-9)
        assert new[s][0][2] >= 80.0 - 1e-6
        assert np.allclose(dw[s][[0, 1, 5]], 0.0, atol=1e-6)   # only f_z and the CoP move
    assert new['right'][0][2] > new['left'][0][2]


@pytest.mark.parametrize('axis', [0, 1])
def test_soles_a_tenth_of_a_degree_out_of_parallel_still_share_and_two_degrees_not(axis):
    # Only normal forces and CoPs move: with the soles tilted apart, moving load would need an
    # internal shear too; up to about 0.2 deg the error it leaves in the total is tenths of a
    # newton and counts as none, beyond that the split stays as the law has it.
    w = common_offset_split(np.array([0.0, -0.09, 0.0]), FLAT, 0.5)
    found = {}
    for tilt_deg in (0.1, 2.0):
        rot = pin.exp3(np.radians(tilt_deg) * np.eye(3)[axis])
        tilted = dict(FLAT, right=pin.SE3(rot, FLAT['right'].translation))
        w_t = dict(w, right=(rot.T @ w['right'][0], rot.T @ w['right'][1]))   # same world wrench
        dw = wd.redistribute(w_t, tilted, {'left': 80.0, 'right': 80.0}, *HALF, 0.7)
        found[tilt_deg] = dw is not None
        if dw is not None:
            new = moved(w_t, dw)
            assert np.allclose(world_total(new, tilted), world_total(w_t, tilted), atol=1.0)
            assert min(new[s][0][2] for s in new) >= 80.0 - 1e-6
    assert found == {0.1: True, 2.0: False}


def test_an_admissible_split_stays_and_an_impossible_one_is_refused():
    w = common_offset_split(np.array([0.0, 0.0, 0.0]), FLAT, 0.5)
    dw = wd.redistribute(w, FLAT, {'left': 80.0, 'right': 80.0}, *HALF, 0.7)
    assert all(np.all(d == 0.0) for d in dw.values())
    # At the right sole's outer edge no split loads the left sole: refused, not forced.
    w = common_offset_split(np.array([0.0, -0.15, 0.0]), FLAT, 0.0)
    assert wd.redistribute(w, FLAT, {'left': 80.0, 'right': 80.0}, *HALF, 0.7) is None
    assert wd.redistribute(w, FLAT, {'left': 0.0, 'right': 0.0}, *HALF, 0.7) is not None
    # More floor than load, and a non-finite wrench: refused.
    w = common_offset_split(np.zeros(3), FLAT, 0.5, total_n=100.0)
    assert wd.redistribute(w, FLAT, {'left': 80.0, 'right': 80.0}, *HALF, 0.7) is None
    w['left'] = (np.array([0.0, 0.0, np.nan]), w['left'][1])
    assert wd.redistribute(w, FLAT, {'left': 0.0, 'right': 0.0}, *HALF, 0.7) is None


def test_the_redistributed_torques_hold_the_new_split_without_moving_the_robot():
    rm = dyn.RobotModel()
    data = rm.new_data()
    q = dyn.configuration([0, 0, 0], [0, 0, 0, 1], desc.standing_pose())
    v = np.zeros(rm.model.nv)
    soles = dyn.sole_placements(rm, data, q)
    # Lean the motion's ZMP towards the right sole: the common offset leaves the soles.
    shift = np.array([0.0, -0.08, 0.0])
    tau, wrenches = ds.inverse_dynamics(rm, data, q, v, np.zeros(18),
                                        0.5 * (soles['left'].translation
                                               + soles['right'].translation) + shift)
    floors = {'left': 80.0, 'right': 80.0}
    dw = wd.redistribute(wrenches, soles, floors, *HALF, 0.7)
    tau_new, did = wd.redistributed_torque(rm, data, q, tau, wrenches, soles, floors, *HALF, 0.7)
    assert did and not np.allclose(tau_new, tau)
    new = moved(wrenches, dw)
    # Forward dynamics with the new torques and the new sole wrenches: the same (zero)
    # accelerations as the old pair's, so the motion is unchanged.
    jac = {s: pin.computeFrameJacobian(rm.model, data, q, rm.sole_frame[s], dyn.LOCAL)
           for s in wd.SIDES}
    mass = dyn.mass_matrix(rm, data, q)
    bias = dyn.nonlinear_effects(rm, data, q, v)
    for torques, split in ((tau, wrenches), (tau_new, new)):
        f_ext = sum(jac[s].T @ np.concatenate(split[s]) for s in wd.SIDES)
        a = np.linalg.solve(mass, np.concatenate([np.zeros(6), torques]) + f_ext - bias)
        assert np.allclose(a, 0.0, atol=1e-6)
    assert min(new[s][0][2] for s in wd.SIDES) >= 80.0 - 1e-6


def test_the_tracking_law_refuses_a_bad_least_load():
    from biped_control.gait.scenarios import build
    from biped_control.tracking.computed_torque import TrackingController
    gait = build('walk', steps=2).gait
    for bad in (float('nan'), -1.0, float('inf')):
        with pytest.raises(ValueError, match='double_support_min_load_n'):
            TrackingController(gait, double_support_share='distributed',
                               double_support_min_load_n=bad)
