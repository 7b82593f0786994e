"""Double support: the closed chain of both soles on the ground, and how its reaction is shared.

The total ground wrench a motion needs comes from the RNEA (`dynamics.total_ground_wrench_world`);
it is shared between the feet by a point on the segment between the soles (the nominal ZMP's
place between them), both feet's CoPs offset alike so that they recombine into the ZMP
(`split_ground_wrench`). `wrench_map` gives that total wrench as an affine map of the joint
accelerations, in a sole's axes about the share point: its CoP constraints are then those of a
single sole (`zmp.feasible_correction`), which keeps both shares' CoPs on their soles.
"""

from typing import Optional, Tuple

from biped_control.dynamics import robot_model as dyn
from biped_sim.model import description as desc
from biped_sim.model.transforms import clip_scalar, cross3
import numpy as np
import pinocchio as pin


def split_ground_wrench(zmp_world_m: np.ndarray, sole_left_m: np.ndarray,
                        sole_right_m: np.ndarray, share_point_m: Optional[np.ndarray] = None
                        ) -> Tuple[float, np.ndarray, np.ndarray]:
    """Share a double-support ground reaction between the feet.

    The left foot's share alpha is the parameter of `share_point_m` (default: the ZMP itself)
    projected on the segment right sole -> left sole. Each foot takes its share of the force at
    its sole centre shifted by a common offset d, chosen so that the shares recombine exactly
    into the ZMP: alpha p_L + (1 - alpha) p_R = zmp. With the default share point, d is the ZMP's
    offset from the segment and each CoP stays under its own foot.

    Returns:
        (alpha, cop_left_world_m, cop_right_world_m)
    """
    share = zmp_world_m if share_point_m is None else np.asarray(share_point_m, dtype=float)
    seg = sole_left_m[:2] - sole_right_m[:2]
    alpha = clip_scalar((share[:2] - sole_right_m[:2]) @ seg / (seg @ seg), 0.0, 1.0)
    d = np.append(zmp_world_m[:2] - (alpha * sole_left_m[:2] + (1 - alpha) * sole_right_m[:2]),
                  0.0)
    return alpha, sole_left_m + d, sole_right_m + d


def feasible_share(zmp_world_m: np.ndarray, sole_left_m: np.ndarray, sole_right_m: np.ndarray,
                   rotation_sole: np.ndarray, alpha_wanted: float, half_length_m: float,
                   half_width_m: float) -> float:
    """Return the left foot's share nearest `alpha_wanted` that keeps both CoPs on their soles.

    With share alpha both CoPs sit at their sole centres plus the common offset
    d(alpha) = zmp - (alpha p_L + (1 - alpha) p_R) (`split_ground_wrench`); d, in the soles'
    axes (`rotation_sole`, sole to world), must stay within the half-sizes. d is affine in alpha,
    so the shares that keep it there form an interval; `alpha_wanted` is clipped into it. If no
    share does, the one nearest the feasible box along d (the ZMP's own place between the feet).
    """
    rot_t = np.asarray(rotation_sole, float).T
    base = rot_t @ (np.asarray(zmp_world_m, float) - sole_right_m)
    slope = rot_t @ (sole_left_m - sole_right_m)        # d(alpha) = base - alpha slope
    lo, hi = 0.0, 1.0
    for k, half in ((0, half_length_m), (1, half_width_m)):
        if abs(slope[k]) < 1e-12:
            if abs(base[k]) > half:
                lo, hi = 1.0, 0.0                        # no share helps along this axis
            continue
        a, b = sorted(((base[k] - half) / slope[k], (base[k] + half) / slope[k]))
        lo, hi = max(lo, a), min(hi, b)
    if lo <= hi:
        return clip_scalar(alpha_wanted, lo, hi)
    seg = slope[:2]
    return clip_scalar(base[:2] @ seg / max(seg @ seg, 1e-12), 0.0, 1.0)


def inverse_dynamics(rm: dyn.RobotModel, data: pin.Data, q: np.ndarray, v: np.ndarray,
                     qdd_joints: np.ndarray, share_point_world_m: Optional[np.ndarray] = None,
                     base_from: Optional[str] = None) -> Tuple[np.ndarray, dict]:
    """Return (joint torques, per-foot sole wrenches) with both soles held fixed.

    The base acceleration keeps both soles unaccelerated (least squares over the 12 constraint
    rows, exact for a consistent motion; with `base_from` = 'left' or 'right' only that sole's
    rows, which keeps a feedback law's accelerations from fighting the closed chain). The total
    ground wrench the motion needs (RNEA) is
    shared by `split_ground_wrench`, the shares set by `share_point_world_m` (e.g. the nominal
    ZMP; default: the wrench's own ZMP).

    Returns:
        (tau_nm (18,), {side: (force_sole_n, torque_sole_nm)} in each sole's frame)
    """
    model = rm.model
    n = desc.NUM_JOINTS
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    jac = {s: pin.computeFrameJacobian(model, data, q, f, dyn.LOCAL)
           for s, f in rm.sole_frame.items()}
    drift = np.concatenate([
        pin.getFrameAcceleration(model, data, rm.sole_frame[s], dyn.LOCAL).vector
        for s in ('left', 'right')])
    rows = {'left': slice(0, 6), 'right': slice(6, 12), None: slice(0, 12)}[base_from]
    j_all = np.vstack([jac['left'], jac['right']])[rows]
    rhs = -(drift[rows] + j_all[:, dyn.BASE_DOF:] @ qdd_joints)
    a_base = np.linalg.lstsq(j_all[:, :dyn.BASE_DOF], rhs, rcond=None)[0]
    a = np.concatenate([a_base, qdd_joints])
    force, moment = dyn.total_ground_wrench_world(rm, data, q, v, a)
    tau_full = pin.rnea(model, data, q, v, a)
    pin.framesForwardKinematics(model, data, q)
    soles = {s: data.oMf[rm.sole_frame[s]] for s in ('left', 'right')}
    ground = soles[base_from or 'left']
    normal = ground.rotation[:, 2]
    zmp = dyn.zmp_on_plane(force, moment, ground.translation, normal)
    if not np.all(np.isfinite(zmp)):
        # The motion asks the ground to pull (no ZMP exists): share at the share point.
        zmp = ground.translation if share_point_world_m is None else np.asarray(
            share_point_world_m, dtype=float)
    free_z = float((moment - cross3(zmp, force)) @ normal)
    alpha, cop_l, cop_r = split_ground_wrench(zmp, soles['left'].translation,
                                              soles['right'].translation, share_point_world_m)
    tau = tau_full[dyn.BASE_DOF:].copy()
    wrenches = {}
    for side, share, cop in (('left', alpha, cop_l), ('right', 1.0 - alpha, cop_r)):
        sole = soles[side]
        f_w = share * force
        m_w = cross3(cop - sole.translation, f_w) + share * free_z * normal
        f_s, m_s = sole.rotation.T @ f_w, sole.rotation.T @ m_w
        tau -= jac[side][:, dyn.BASE_DOF:].T @ np.concatenate([f_s, m_s])
        wrenches[side] = (f_s, m_s)
    assert tau.shape == (n,)
    return tau, wrenches


def wrench_map(rm: dyn.RobotModel, data: pin.Data, q: np.ndarray, v: np.ndarray,
               base_from: str, point_world_m: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return (W, w0): the total ground wrench w = W qdd + w0 of `inverse_dynamics`.

    w = (force, moment about `point_world_m`) in the `base_from` sole's axes, for the base
    acceleration that keeps that sole unaccelerated (as `inverse_dynamics` with that
    `base_from`). The total does not depend on how it is shared, so it is the stance model's
    sole wrench (`dynamics.stance_affine_dynamics`) carried from the sole centre to the point.
    """
    _, _, w_jac, w0 = dyn.stance_affine_dynamics(rm, data, q, v, base_from)
    sole = dyn.sole_placement(rm, data, q, base_from)
    arm = sole.rotation.T @ (sole.translation - np.asarray(point_world_m, float))
    carry = np.eye(6)
    carry[3:, :3] = pin.skew(arm)             # moment about the point = m + arm x f
    return carry @ w_jac, carry @ w0


def total_wrench(wrenches: dict, soles: dict, base_from: str,
                 point_world_m: np.ndarray) -> np.ndarray:
    """Return the sum of per-foot sole wrenches as `wrench_map` expresses it (6,).

    `wrenches`: {side: (force, torque)} in each sole's frame (as `inverse_dynamics` returns
    them); `soles`: {side: pin.SE3} their poses in world. The result is the force and the moment
    about `point_world_m`, in the `base_from` sole's axes.
    """
    axes = soles[base_from].rotation
    total = np.zeros(6)
    for side, (f_s, m_s) in wrenches.items():
        rot, pos = soles[side].rotation, soles[side].translation
        f_w = rot @ f_s
        m_w = rot @ m_s + cross3(pos - np.asarray(point_world_m, float), f_w)
        total += np.concatenate([axes.T @ f_w, axes.T @ m_w])
    return total
