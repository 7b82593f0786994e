"""The support polygon and the ZMP stability margin (pure numpy).

The support polygon is the convex hull of the loaded soles' rectangles, projected on the world
horizontal plane; the stability margin of a ZMP is its distance to the polygon's boundary,
positive inside and negative outside. Unlike the error to a time-indexed nominal ZMP, the margin
is not distorted by a touchdown that comes early or late.
"""

from typing import Iterable, Tuple

import numpy as np


def sole_corners_xy(position_m: np.ndarray, rotation: np.ndarray, length_m: float,
                    width_m: float) -> np.ndarray:
    """Return the four corners (4, 2) [m] of a sole rectangle, world x and y."""
    hl, hw = length_m / 2.0, width_m / 2.0
    local = np.array([[hl, hw, 0.0], [-hl, hw, 0.0], [-hl, -hw, 0.0], [hl, -hw, 0.0]])
    return (np.asarray(position_m, float) + local @ np.asarray(rotation, float).T)[:, :2]


def _cross(u: np.ndarray, v: np.ndarray) -> float:
    """Return the z component of the cross product of two plane vectors."""
    return float(u[0] * v[1] - u[1] * v[0])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Return the convex hull's vertices (K, 2), counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, float)))
    if len(pts) < 3:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and _cross(np.subtract(out[-1], out[-2]),
                                           np.subtract(p, out[-2])) <= 0.0:
                out.pop()
            out.append(p)
        return out[:-1]
    return np.array(half(pts) + half(reversed(pts)))


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def margin_m(point_xy: np.ndarray, polygon: np.ndarray) -> float:
    """Return the signed distance [m] of a point to a convex polygon (CCW): + inside, - out."""
    p = np.asarray(point_xy, float)
    if not np.all(np.isfinite(p)) or len(polygon) < 3:
        return float('nan')
    edges = list(zip(polygon, np.roll(polygon, -1, axis=0)))
    dist = min(_segment_distance(p, a, b) for a, b in edges)
    inside = all(_cross(b - a, p - a) >= 0.0 for a, b in edges)
    return dist if inside else -dist


def zmp_margin_m(zmp_xy: np.ndarray, soles: Iterable[Tuple[np.ndarray, np.ndarray]],
                 size_m: Tuple[float, float]) -> float:
    """Return the ZMP's stability margin [m] for loaded soles given as (position, rotation)."""
    corners = [sole_corners_xy(p, r, *size_m) for p, r in soles]
    if not corners:
        return float('nan')
    return margin_m(zmp_xy, convex_hull(np.vstack(corners)))
