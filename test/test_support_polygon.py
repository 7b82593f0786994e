"""The support polygon and the ZMP stability margin."""

from biped_control.dynamics import support_polygon as sp
from biped_sim.model.transforms import slope_rotation
import numpy as np
import pytest


def test_one_sole_margin_is_the_distance_to_the_nearest_edge():
    soles = [(np.array([1.0, 2.0, 0.0]), np.eye(3))]
    assert sp.zmp_margin_m([1.0, 2.0], soles, (0.22, 0.12)) == pytest.approx(0.06)
    assert sp.zmp_margin_m([1.1, 2.0], soles, (0.22, 0.12)) == pytest.approx(0.01)
    assert sp.zmp_margin_m([1.0, 2.1], soles, (0.22, 0.12)) == pytest.approx(-0.04)
    # Outside a corner: the distance to the corner, negative.
    assert sp.zmp_margin_m([1.14, 2.1], soles, (0.22, 0.12)) == pytest.approx(-0.05)


def test_two_soles_span_the_hull_and_a_turned_sole_turns_its_rectangle():
    soles = [(np.array([0.0, 0.1, 0.0]), np.eye(3)), (np.array([0.0, -0.1, 0.0]), np.eye(3))]
    # Between the feet: inside the hull though on neither sole.
    assert sp.zmp_margin_m([0.0, 0.0], soles, (0.2, 0.1)) == pytest.approx(0.1)
    c, s = np.cos(np.pi / 2), np.sin(np.pi / 2)
    turned = [(np.zeros(3), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))]
    assert sp.zmp_margin_m([0.0, 0.08], turned, (0.2, 0.1)) == pytest.approx(0.02)
    assert sp.zmp_margin_m([0.08, 0.0], turned, (0.2, 0.1)) == pytest.approx(-0.03)


def test_no_sole_or_no_zmp_gives_nan():
    assert np.isnan(sp.zmp_margin_m([0.0, 0.0], [], (0.2, 0.1)))
    assert np.isnan(sp.zmp_margin_m([np.nan, 0.0], [(np.zeros(3), np.eye(3))], (0.2, 0.1)))


def test_the_hull_is_counter_clockwise_and_drops_inner_points():
    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.2, 0.8]], float)
    hull = sp.convex_hull(pts)
    assert len(hull) == 4
    area = 0.5 * sum(a[0] * b[1] - a[1] * b[0] for a, b in zip(hull, np.roll(hull, -1, 0)))
    assert area == pytest.approx(1.0)


def _cross(u, v):
    return float(u[0] * v[1] - u[1] * v[0])


def _numpy_margin(p, polygon):
    """Return the margin in numpy's arithmetic on (2,) arrays (the reference)."""
    def seg(a, b):
        ab = b - a
        t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0)
        return float(np.linalg.norm(p - (a + t * ab)))
    edges = list(zip(polygon, np.roll(polygon, -1, axis=0)))
    dist = min(seg(a, b) for a, b in edges)
    return dist if all(_cross(b - a, p - a) >= 0.0 for a, b in edges) else -dist


def _numpy_hull(points):
    """Return the monotone chain in numpy's arithmetic (the reference)."""
    pts = sorted(map(tuple, np.asarray(points, float)))

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and _cross(np.subtract(out[-1], out[-2]),
                                           np.subtract(p, out[-2])) <= 0.0:
                out.pop()
            out.append(p)
        return out[:-1]
    return np.array(half(pts) + half(reversed(pts)))


def test_the_plain_float_margin_is_numpys_arithmetic_bit_for_bit():
    rng = np.random.default_rng(7)
    for _ in range(300):
        soles = [(np.append(rng.normal(0.0, 0.1, 2), 0.0), slope_rotation(*rng.normal(0, 5, 2))
                  @ np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]))
                 for a in rng.normal(0.0, 0.3, rng.integers(1, 3))]
        corners = np.vstack([sp.sole_corners_xy(p, r, 0.22, 0.12) for p, r in soles])
        hull = sp.convex_hull(corners)
        assert np.array_equal(hull, _numpy_hull(corners))
        zmp = rng.normal(0.0, 0.15, 2)
        assert sp.margin_m(zmp, hull) == _numpy_margin(zmp, hull)
