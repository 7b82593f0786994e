"""ZMP-feasible wrenches: when a sole's CoP stays inside the sole, and the nearest one that does.

The ZMP *measured* from the sole sensors is `biped_sim.physics.sole_wrench` (`estimate_zmp`, one
implementation for the node and the in-process study). Pure numpy.
"""

from typing import Optional

import numpy as np

#: Active sets of the CoP edges (rows of `_edge_rows`): opposite edges never bind together.
_EDGE_PAIRS = ((), (0,), (1,), (2,), (3,), (0, 2), (0, 3), (1, 2), (1, 3))
#: ... each also with the normal-force floor (row 4) binding.
_ACTIVE_SETS = _EDGE_PAIRS + tuple(pair + (4,) for pair in _EDGE_PAIRS)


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
                        correction: np.ndarray, half_length_m: float, half_width_m: float,
                        min_force_n: float = 0.0) -> Optional[np.ndarray]:
    """Return the correction nearest to `correction` whose wrench keeps the CoP in the sole.

    The wrench is w(a) = wrench_ff + wrench_jacobian a (force, torque at the sole centre, sole
    axes); the result minimises |a - correction|^2 subject to the four CoP edges and the
    normal force f_z(a) >= `min_force_n` (a small QP: at most one edge of each pair can bind,
    so the eighteen active sets are tried and the one meeting the KKT conditions is the
    optimum). With the floor the QP has a solution whenever the Jacobian can move f_z and the
    CoP (full rank), also where the feedforward alone lifts the sole (f_z <= 0), and it moves
    continuously with the state; None only if no correction keeps a loaded CoP inside.
    """
    w_ff, w_jac = np.asarray(wrench_ff, float), np.asarray(wrench_jacobian, float)
    g = _edge_rows(half_length_m, half_width_m)
    # Rows 0-3 the CoP edges, row 4 the floor -f_z <= -min_force_n: all as m a + c <= 0.
    m = np.vstack([g @ w_jac, -w_jac[2]])
    c = np.concatenate([g @ w_ff, [min_force_n - w_ff[2]]])
    target = np.asarray(correction, float)
    slack = m @ target + c                   # constraint values of the uncorrected feedback
    gram = m @ m.T
    tol = 1e-9 * (1.0 + abs(float(w_ff[2])) + abs(float(min_force_n)))
    # Every active set is tried in the worst case; the most violated constraints first.
    order = sorted(_ACTIVE_SETS, key=lambda act: (len(act), -sum(slack[i] for i in act)))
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
