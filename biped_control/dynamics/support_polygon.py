"""The support polygon and the ZMP stability margin (pure numpy).

The support polygon is the convex hull of the loaded soles' rectangles, projected on the world
horizontal plane; the stability margin of a ZMP is its distance to the polygon's boundary,
positive inside and negative outside. Unlike the error to a time-indexed nominal ZMP, the margin
is not distorted by a touchdown that comes early or late.
"""

import math
from typing import Iterable, Tuple

from biped_sim.model.transforms import clip_scalar
import numpy as np


def sole_corners_xy(position_m: np.ndarray, rotation: np.ndarray, length_m: float,
                    width_m: float) -> np.ndarray:
    """Return the four corners (4, 2) [m] of a sole rectangle, world x and y."""
    hl, hw = length_m / 2.0, width_m / 2.0
    local = np.array([[hl, hw, 0.0], [-hl, hw, 0.0], [-hl, -hw, 0.0], [hl, -hw, 0.0]])
    return (np.asarray(position_m, float) + local @ np.asarray(rotation, float).T)[:, :2]


def _turn(o: Tuple[float, float], a: Tuple[float, float], b: Tuple[float, float]) -> float:
    """Return the z of (a - o) x (b - o): > 0 if o -> a -> b turns counter-clockwise."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Return the convex hull's vertices (K, 2), counter-clockwise (Andrew's monotone chain)."""
    pts = sorted((float(x), float(y)) for x, y in np.asarray(points, float))
    if len(pts) < 3:
        return np.array(pts)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and _turn(out[-2], out[-1], p) <= 0.0:
                out.pop()
            out.append(p)
        return out[:-1]
    return np.array(half(pts) + half(reversed(pts)))


# Plain floats below, the same arithmetic as numpy's on (2,) arrays (bit for bit): the study
# takes the margin of every control period, and numpy's per-call cost was most of its time.
def _segment_distance(p: Tuple[float, float], a: Tuple[float, float],
                      b: Tuple[float, float]) -> float:
    """Return the distance [m] of point p to the segment a-b."""
    abx, aby = b[0] - a[0], b[1] - a[1]
    t = ((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / max(abx * abx + aby * aby, 1e-18)
    t = clip_scalar(t, 0.0, 1.0)
    dx, dy = p[0] - (a[0] + t * abx), p[1] - (a[1] + t * aby)
    return math.sqrt(dx * dx + dy * dy)


def margin_m(point_xy: np.ndarray, polygon: np.ndarray) -> float:
    """Return the signed distance [m] of a point to a convex polygon (CCW): + inside, - out."""
    p = tuple(float(v) for v in np.asarray(point_xy, float))
    if not all(math.isfinite(v) for v in p) or len(polygon) < 3:
        return float('nan')
    corners = [(float(x), float(y)) for x, y in np.asarray(polygon, float)]
    edges = list(zip(corners, corners[1:] + corners[:1]))
    dist = min(_segment_distance(p, a, b) for a, b in edges)
    inside = all(_turn(a, b, p) >= 0.0 for a, b in edges)
    return dist if inside else -dist


def zmp_margin_m(zmp_xy: np.ndarray, soles: Iterable[Tuple[np.ndarray, np.ndarray]],
                 size_m: Tuple[float, float]) -> float:
    """Return the ZMP's stability margin [m] for loaded soles given as (position, rotation)."""
    corners = [sole_corners_xy(p, r, *size_m) for p, r in soles]
    if not corners:
        return float('nan')
    return margin_m(zmp_xy, convex_hull(np.vstack(corners)))
