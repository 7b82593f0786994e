"""ZMP-feasible wrenches: when a sole's CoP stays inside the sole, and the nearest one that does.

The ZMP *measured* from the sole sensors is `biped_sim.physics.sole_wrench` (`estimate_zmp`, one
implementation for the node and the in-process study). numpy and scipy (NNLS).
"""

from typing import Optional, Tuple

import numpy as np
from scipy.optimize import nnls


def cop_edge_rows(half_length_m: float, half_width_m: float) -> np.ndarray:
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
    g = cop_edge_rows(half_length_m, half_width_m)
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


def least_distance(target: np.ndarray, rows: np.ndarray,
                   bounds: np.ndarray) -> Optional[np.ndarray]:
    """Return the a nearest to `target` (Euclidean) with rows a <= bounds, or None if no a is.

    A least-distance program, solved exactly through non-negative least squares (Lawson &
    Hanson, "Solving Least Squares Problems", 1974, ch. 23): with x = a - target it is
    min |x| subject to G x >= h, G = -rows, h = rows target - bounds, whose solution is read
    from the NNLS residual of [G^T; h^T] u = (0, ..., 0, 1), u >= 0. Rows are normalised
    first (the feasible set is the same), zero rows dropped, and h divided by its largest
    entry, so that the residual the answer is divided by stays of order one however far the
    target is. None also if the NNLS stops at its iteration limit or the answer misses a row by
    more than round-off.
    """
    target = np.asarray(target, float)
    rows, bounds = np.asarray(rows, float), np.asarray(bounds, float)
    norms = np.linalg.norm(rows, axis=1)
    keep = norms > 0.0
    if np.any(~keep & (bounds < 0.0)):
        return None                                  # 0 <= bound < 0: no a meets that row
    unit, lim = rows[keep] / norms[keep, None], bounds[keep] / norms[keep]
    h = unit @ target - lim
    scale = float(np.max(h, initial=0.0))
    if scale <= 0.0:
        return target.copy()
    e = np.vstack([-unit.T, h[None, :] / scale])
    f = np.zeros(len(target) + 1)
    f[-1] = 1.0
    try:
        u, _ = nnls(e, f, maxiter=50 * len(h))
    except RuntimeError:                             # scipy's iteration limit
        return None
    r = e @ u - f
    if abs(r[-1]) < 1e-9:
        return None                                  # the rows are incompatible
    a = target - scale * r[:-1] / r[-1]
    if np.any(unit @ a - lim > 1e-9 * (1.0 + np.abs(lim) + scale)):
        return None
    return a


def feasible_correction(wrench_ff: np.ndarray, wrench_jacobian: np.ndarray,
                        correction: np.ndarray, half_length_m: float, half_width_m: float,
                        min_force_n: float = 0.0,
                        torque: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray]] = None
                        ) -> Optional[np.ndarray]:
    """Return the correction nearest to `correction` whose wrench keeps the CoP in the sole.

    The wrench is w(a) = wrench_ff + wrench_jacobian a (force, torque at the sole centre, sole
    axes); the result minimises |a - correction|^2 subject to the four CoP edges, the normal
    force f_z(a) >= `min_force_n` and, with `torque` = (tau_ff, tau_jacobian, limit), the joint
    torques |tau_ff + tau_jacobian a| <= limit (`least_distance`). With a floor > 0 the problem
    has a solution whenever the Jacobian can move f_z and the CoP (full rank), also where the
    feedforward alone lifts the sole (f_z <= 0), and the solution moves continuously with the
    state. None if no correction meets every row (e.g. an unloaded sole that no correction
    loads, or torque limits that cannot hold the wrench), or if the nearest one leaves the sole
    with next to no load (a floor of 0), where the CoP edges no longer place the CoP.
    """
    w_ff, w_jac = np.asarray(wrench_ff, float), np.asarray(wrench_jacobian, float)
    g = cop_edge_rows(half_length_m, half_width_m)
    rows = [g @ w_jac, -w_jac[2][None, :]]
    bounds = [-(g @ w_ff), [w_ff[2] - min_force_n]]
    if torque is not None:
        tau_ff, tau_jac, limit = (np.asarray(x, float) for x in torque)
        rows += [tau_jac, -tau_jac]
        bounds += [limit - tau_ff, limit + tau_ff]
    a = least_distance(correction, np.vstack(rows), np.concatenate(bounds))
    if a is None or not w_ff[2] + w_jac[2] @ a > 1e-6 * (1.0 + abs(float(w_ff[2]))):
        return None
    return a
