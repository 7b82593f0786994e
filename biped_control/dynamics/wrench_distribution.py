"""Double support: the ground reaction redistributed over both soles, each with a least load.

The tracking law shares a double-support reaction by one scalar (the left foot's share, both
CoPs offset alike, `double_support`). Where the ZMP stands near one sole (steep frontal ground,
a push towards a foot) that share leaves the other sole next to nothing, the sole's measured
load falls under the contact threshold, and any rule switched by that contact flag changes the
torques from one period to the next. Here the split is moved instead, by the least change of the
two sole wrenches that keeps the total wrench (so the motion the law asks for) and brings each
sole to a least normal force with its CoP on the sole: an internal force between the feet,
which the closed chain carries without moving. Where no such split exists (the ZMP at the edge
of the feet's hull, less total load than the floors, soles more than about 0.2 deg out of
parallel), the split is kept as it is.

Pure numpy + Pinocchio; the least-distance program is `zmp_feasible.least_distance`.
"""

from typing import Dict, Optional, Tuple

from biped_control.dynamics.zmp_feasible import cop_edge_rows, least_distance
import numpy as np
import pinocchio as pin

#: Length [m] that weighs a moment against a force in the least change (about a half-sole).
MOMENT_ARM_M = 0.1
SIDES = ('left', 'right')
#: The components of a sole wrench (force, moment) that the redistribution moves.
PRESSURE = [2, 3, 4]


def wrench_to_world(rotation: np.ndarray, position_m: np.ndarray,
                    point_m: np.ndarray) -> np.ndarray:
    """Return T (6, 6): a sole-frame wrench (force, moment at the sole centre) to the world.

    The result is the world force and the moment about `point_m` (world).
    """
    t = np.zeros((6, 6))
    t[:3, :3] = rotation
    t[3:, 3:] = rotation
    t[3:, :3] = pin.skew(np.asarray(position_m, float) - point_m) @ rotation
    return t


def sole_rows(half_length_m: float, half_width_m: float, floor_n: float,
              friction: float) -> Tuple[np.ndarray, np.ndarray]:
    """Return (G, b): a sole wrench w (sole frame) is admissible iff G w <= b.

    The CoP inside the rectangle of the half-sizes, the normal force at least `floor_n`, the
    tangential force inside the friction pyramid |f_x|, |f_y| <= friction f_z.
    """
    g = [cop_edge_rows(half_length_m, half_width_m)]
    b = [np.zeros(4)]
    floor = np.zeros((1, 6))
    floor[0, 2] = -1.0
    g.append(floor)
    b.append([-floor_n])
    cone = np.zeros((4, 6))
    for k, (axis, sign) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
        cone[k, axis], cone[k, 2] = sign, -friction
    g.append(cone)
    b.append(np.zeros(4))
    return np.vstack(g), np.concatenate(b)


def redistribute(wrenches: Dict[str, Tuple[np.ndarray, np.ndarray]], soles: Dict[str, pin.SE3],
                 floors_n: Dict[str, float], half_length_m: float, half_width_m: float,
                 friction: float) -> Optional[Dict[str, np.ndarray]]:
    """Return each sole's wrench change (sole frame, (6,)) that makes the split admissible.

    Args:
        wrenches: {side: (force (3), moment (3))} at each sole centre, sole frame: the split as
            the law has it.
        soles: {side: pin.SE3} the soles' placements in world.
        floors_n: {side: least normal force [N]}.
        half_length_m: the CoP's half-range along each sole [m].
        half_width_m: across it [m].
        friction: the friction pyramid's coefficient.

    Returns:
        {side: change (6,)}, zeros where the split already is admissible; the changes add up
        to no total wrench. None where no admissible split exists (the split stays).
    """
    mid = 0.5 * (soles['left'].translation + soles['right'].translation)
    # Only the normal forces and the CoPs move (f_z, m_x, m_y of each sole).
    t = np.hstack([wrench_to_world(soles[s].rotation, soles[s].translation, mid)[:, PRESSURE]
                   for s in SIDES])
    w0 = np.concatenate([np.concatenate(wrenches[s]) for s in SIDES])
    if not (np.all(np.isfinite(w0)) and np.all(np.isfinite(t))):
        return None
    scale = np.tile(np.r_[1.0, 1.0 / MOMENT_ARM_M, 1.0 / MOMENT_ARM_M], 2)   # metric: S w
    # The changes that move no total wrench, orthonormal in the metric: S dw = basis z.
    _, sv, vt = np.linalg.svd(t / scale[None, :])
    # Soles a fraction of a degree out of parallel couple a sole's normal force to the other's
    # tangential axes: what moves the total by less than 1e-3 of the largest counts as
    # internal (tenths of a newton of error here). Beyond about 0.2 deg moving load needs an
    # internal shear, which this split does not use (allowed, frontal slopes fell at 3-9 s):
    # no split is found and the law's stays.
    rank = int(np.sum(sv > 1e-3 * sv[0]))
    basis = vt[rank:].T
    if basis.shape[1] == 0:
        return None
    rows, bounds = [], []
    for k, side in enumerate(SIDES):
        g, b = sole_rows(half_length_m, half_width_m, floors_n[side], friction)
        rows.append(g[:, PRESSURE] @ (basis[3 * k:3 * k + 3] / scale[3 * k:3 * k + 3, None]))
        bounds.append(b - g @ w0[6 * k:6 * k + 6])
    z = least_distance(np.zeros(basis.shape[1]), np.vstack(rows), np.concatenate(bounds))
    if z is None:
        return None
    dp = (basis @ z) / scale
    dw = np.zeros(12)
    dw[np.r_[PRESSURE, 6 + np.array(PRESSURE)]] = dp
    return {s: dw[6 * k:6 * k + 6] for k, s in enumerate(SIDES)}


def redistributed_torque(rm, data, q: np.ndarray, tau_nm: np.ndarray,
                         wrenches: Dict[str, Tuple[np.ndarray, np.ndarray]],
                         soles: Dict[str, pin.SE3], floors_n: Dict[str, float],
                         half_length_m: float, half_width_m: float,
                         friction: float) -> Tuple[np.ndarray, bool]:
    """Return (joint torques, moved): `tau_nm` with its split of the reaction redistributed.

    `tau_nm` are double-support torques that hold the soles with `wrenches` (`redistribute`);
    the change of split enters through the soles' Jacobians (LOCAL, the sole-frame wrenches'
    dual), on the joints only: the base's rows see no change, the changes summing to zero.
    """
    dw = redistribute(wrenches, soles, floors_n, half_length_m, half_width_m, friction)
    if dw is None or not any(np.any(d != 0.0) for d in dw.values()):
        return tau_nm, False
    tau = np.array(tau_nm, float)
    for side in SIDES:
        jac = pin.computeFrameJacobian(rm.model, data, q, rm.sole_frame[side], pin.LOCAL)
        tau -= jac[:, 6:].T @ dw[side]
    return tau, True
