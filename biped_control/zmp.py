"""ZMP from the sole force/torque sensors (Kajita et al., Introduction to Humanoid Robotics, 3).

Each sole's wrench (ground on foot, at the sole centre, sole axes) gives its CoP; in double
support the ZMP is the normal-force weighted mean of both CoPs, expressed in a common frame.
A foot counts only above `min_normal_force_n`. Pure numpy.
"""

from dataclasses import dataclass
from typing import Dict, Optional, Tuple

import numpy as np

Pose = Tuple[np.ndarray, np.ndarray]     # (origin (3,), rotation (3, 3)) of a sole in a frame


def foot_cop_m(force_sole_n: np.ndarray, torque_sole_nm: np.ndarray,
               min_normal_force_n: float) -> Optional[np.ndarray]:
    """Return the CoP (x, y) [m] in the sole frame, or None below the normal-force threshold.

    The sensor origin lies on the sole (d = 0): p_x = -tau_y / f_z, p_y = tau_x / f_z.
    """
    fz = float(force_sole_n[2])
    if not fz > max(min_normal_force_n, 0.0) or not np.isfinite(fz):
        return None
    return np.array([-torque_sole_nm[1] / fz, torque_sole_nm[0] / fz])


@dataclass
class ZmpEstimate:
    """The ZMP of one instant (None where no sole is loaded)."""

    in_contact: Dict[str, bool]
    normal_force_n: Dict[str, float]
    zmp_m: Optional[np.ndarray]          # (3,) in the frame of `sole_poses`
    stance: Optional[str]                # the more loaded foot
    zmp_stance_m: Optional[np.ndarray]   # (2,) in the stance sole frame


def estimate_zmp(wrenches: Dict[str, Tuple[np.ndarray, np.ndarray]],
                 sole_poses: Dict[str, Pose], min_normal_force_n: float = 10.0) -> ZmpEstimate:
    """Combine the feet's CoPs into the ZMP, in the frame the sole poses are given in."""
    points, weights = {}, {}
    fz = {s: float(w[0][2]) for s, w in wrenches.items()}
    for side, (force, torque) in wrenches.items():
        cop = foot_cop_m(force, torque, min_normal_force_n)
        if cop is not None:
            origin, rot = sole_poses[side]
            points[side] = origin + rot @ np.array([cop[0], cop[1], 0.0])
            weights[side] = fz[side]
    contact = {s: s in points for s in wrenches}
    if not points:
        return ZmpEstimate(contact, fz, None, None, None)
    total = sum(weights.values())
    zmp = sum(weights[s] * points[s] for s in points) / total
    stance = max(weights, key=weights.get)
    origin, rot = sole_poses[stance]
    return ZmpEstimate(contact, fz, zmp, stance, (rot.T @ (zmp - origin))[:2])


#: Active sets of the CoP edges (rows of `_edge_rows`): opposite edges never bind together.
_EDGE_PAIRS = ((), (0,), (1,), (2,), (3,), (0, 2), (0, 3), (1, 2), (1, 3))


def _edge_rows(half_length_m: float, half_width_m: float) -> np.ndarray:
    """Return G (4, 6): the CoP is inside the rectangle iff G w <= 0 (w = force, torque).

    Rows: -tau_y <= hl f_z, tau_y <= hl f_z, tau_x <= hw f_z, -tau_x <= hw f_z.
    """
    g = np.zeros((4, 6))
    for k, (index, sign, half) in enumerate(((4, -1.0, half_length_m), (4, 1.0, half_length_m),
                                             (3, 1.0, half_width_m), (3, -1.0, half_width_m))):
        g[k, index], g[k, 2] = sign, -half
    return g


def feasible_fraction(wrench_from: np.ndarray, wrench_to: np.ndarray, half_length_m: float,
                      half_width_m: float) -> float:
    """Return the largest a in [0, 1] whose wrench keeps the CoP inside a sole rectangle.

    The wrenches (force (3), torque (3) at the sole centre, sole axes) are w(a) = w_from +
    a (w_to - w_from); the CoP (-tau_y / f_z, tau_x / f_z) must satisfy |x| <= half_length and
    |y| <= half_width. Each edge is a linear inequality in a (f_z > 0 is required). Returns 0 if
    `wrench_from` itself is outside (or unloaded).
    """
    w0 = np.asarray(wrench_from, float)
    d = np.asarray(wrench_to, float) - w0
    if not w0[2] > 0.0:
        return 0.0
    g = _edge_rows(half_length_m, half_width_m)
    g0, g1 = g @ w0, g @ d
    if np.any(g0 > 0.0):
        return 0.0
    best = 1.0
    for e0, e1 in zip(g0, g1):
        if e1 > 1e-12:
            best = min(best, -e0 / e1)
    return float(max(0.0, best))


def cop_inside(wrench: np.ndarray, half_length_m: float, half_width_m: float) -> bool:
    """Return whether a loaded wrench's CoP lies in the sole rectangle (`feasible_fraction`)."""
    return feasible_fraction(wrench, wrench, half_length_m, half_width_m) == 1.0


def feasible_correction(wrench_ff: np.ndarray, wrench_jacobian: np.ndarray,
                        correction: np.ndarray, half_length_m: float,
                        half_width_m: float) -> Optional[np.ndarray]:
    """Return the correction nearest to `correction` whose wrench keeps the CoP in the sole.

    The wrench is w(a) = wrench_ff + wrench_jacobian a (force, torque at the sole centre, sole
    axes); the result minimises |a - correction|^2 subject to the four CoP edges (a small QP:
    at most one edge of each pair can bind, so the nine active sets are tried and the one
    meeting the KKT conditions is the optimum). None if no correction keeps a loaded CoP
    inside (e.g. the feedforward's sole is unloaded).
    """
    w_ff, w_jac = np.asarray(wrench_ff, float), np.asarray(wrench_jacobian, float)
    if not w_ff[2] > 0.0:
        return None
    g = _edge_rows(half_length_m, half_width_m)
    m, c = g @ w_jac, g @ w_ff
    target = np.asarray(correction, float)
    slack = m @ target + c                   # edge values of the uncorrected feedback
    gram = m @ m.T
    tol = 1e-9 * (1.0 + abs(float(w_ff[2])))
    # Every active set is tried in the worst case; the most violated edges first, as a rule.
    order = sorted(_EDGE_PAIRS, key=lambda act: (len(act), -sum(slack[i] for i in act)))
    for active in order:
        rows = list(active)
        lam = np.zeros(0)
        if rows:
            sub = gram[np.ix_(rows, rows)]
            if abs(np.linalg.det(sub)) <= 1e-12 * max(1.0, float(np.trace(sub))) ** len(rows):
                continue
            lam = np.linalg.solve(sub, slack[rows])
            if np.any(lam < 0.0):
                continue
        if np.all(slack - gram[:, rows] @ lam <= tol):
            a = target - m[rows].T @ lam if rows else target
            return a if w_ff[2] + w_jac[2] @ a > 0.0 else None
    return None
