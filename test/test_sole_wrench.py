"""Sole wrench aggregation and CoP: known contact forces give the analytic wrench."""

from biped_sim.model.transforms import quat_from_rotation, rotation_from_quat, slope_rotation
from biped_sim.physics.sole_wrench import contact_wrench_in_sole, foot_cop_m
import numpy as np
import pytest


def test_four_equal_corner_forces_put_the_cop_at_the_centre():
    pts = np.array([[0.11, 0.06, 0], [0.11, -0.06, 0], [-0.11, 0.06, 0], [-0.11, -0.06, 0]])
    f = np.tile([0.0, 0.0, 100.0], (4, 1))
    force, torque = contact_wrench_in_sole(pts, f, np.zeros(3), np.eye(3))
    assert force == pytest.approx([0, 0, 400])
    assert torque == pytest.approx([0, 0, 0], abs=1e-12)
    assert foot_cop_m(force, torque) == pytest.approx([0, 0], abs=1e-12)


def test_single_point_force_gives_its_position_as_cop():
    p = np.array([[0.05, -0.02, 0.0]])
    force, torque = contact_wrench_in_sole(p + [1.0, 2.0, 0.0], [[3.0, -1.0, 200.0]],
                                           np.array([1.0, 2.0, 0.0]), np.eye(3))
    assert foot_cop_m(force, torque) == pytest.approx([0.05, -0.02])
    # tau = p x f
    assert torque == pytest.approx(np.cross(p[0], [3.0, -1.0, 200.0]))


def test_wrench_is_expressed_in_sole_axes():
    rot = slope_rotation(3.0, 2.0)
    normal = rot[:, 2]
    force, _ = contact_wrench_in_sole(np.zeros((1, 3)), [100.0 * normal], np.zeros(3), rot)
    assert force == pytest.approx([0, 0, 100.0])


def test_no_contact_and_no_load_give_no_cop():
    force, torque = contact_wrench_in_sole(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(3),
                                           np.eye(3))
    assert np.all(force == 0) and np.all(torque == 0)
    assert foot_cop_m(force, torque) is None
    assert foot_cop_m(np.array([0, 0, -5.0]), np.zeros(3)) is None


def test_quaternion_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q = q if q[3] >= 0 else -q
        assert quat_from_rotation(rotation_from_quat(q)) == pytest.approx(q, abs=1e-12)


def test_slope_rises_along_plus_x_and_plus_y():
    rot = slope_rotation(3.0, 2.0)
    assert rot[2, 0] == pytest.approx(np.sin(np.radians(3.0)))
    assert rot[:, 1][2] > 0
    assert np.degrees(np.arccos(rot[2, 2])) == pytest.approx(np.hypot(3.0, 2.0), rel=0.01)


class _FakeClient:
    """Bullet's two calls `sole_wrench_from_contacts` makes, with given answers."""

    def __init__(self, contacts, pos, quat):
        self.contacts, self.link = contacts, (None, None, None, None, pos, quat)

    def getContactPoints(self, *args):  # noqa: N802 (Bullet's name)
        return self.contacts

    def getLinkState(self, *args, **kwargs):  # noqa: N802
        return self.link


def _numpy_wrench(contacts, pos, quat):
    """Return the sole wrench in numpy's arithmetic on (N, 3) arrays (the reference)."""
    pts = np.array([cp[6] for cp in contacts])
    dirs = np.array([(cp[7], cp[11], cp[13]) for cp in contacts])      # (N, 3, 3)
    mags = np.array([(cp[9], cp[10], cp[12]) for cp in contacts])     # (N, 3)
    forces = np.einsum('nk,nkj->nj', mags, dirs)
    force, torque = contact_wrench_in_sole(pts, forces, np.array(pos), rotation_from_quat(quat))
    return np.concatenate([force, torque])


def test_the_plain_float_contact_sums_are_numpys_arithmetic_bit_for_bit():
    from biped_sim.physics import contact_model
    rng = np.random.default_rng(3)
    for _ in range(300):
        def unit():
            v = rng.normal(size=3)
            return tuple(v / np.linalg.norm(v))
        # Bullet's fields: ..., 6 position on B, 7 normal on B, 8 distance, 9 normal force,
        # 10 / 11 first friction force / direction, 12 / 13 the second's.
        contacts = [(0, 0, 1, 2, -1, None, tuple(rng.normal(0, 0.1, 3)), unit(), 0.0,
                     float(rng.uniform(0, 400)), float(rng.normal(0, 30)), unit(),
                     float(rng.normal(0, 30)), unit())
                    for _ in range(rng.integers(1, 8))]     # Bullet keeps at most 4
        if rng.random() < 0.2:                    # a contact that carries nothing
            contacts[0] = contacts[0][:9] + (0.0, 0.0, contacts[0][11], -0.0, contacts[0][13])
        quat = unit() + (1.0,)
        quat = tuple(np.array(quat) / np.linalg.norm(quat))
        pos = tuple(rng.normal(0, 0.1, 3))
        plain = contact_model.sole_wrench_from_contacts(_FakeClient(contacts, pos, quat),
                                                        0, 1, 2, 3)
        reference = _numpy_wrench(contacts, pos, quat)
        assert plain.tobytes() == reference.tobytes()          # signed zeros too
    assert np.array_equal(contact_model.sole_wrench_from_contacts(
        _FakeClient([], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), 0, 1, 2, 3), np.zeros(6))
