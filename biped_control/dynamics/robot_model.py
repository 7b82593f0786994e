"""Rigid-body dynamics of the humanoid (Pinocchio): mass matrix, nonlinear effects, stance.

The model is loaded from the project's URDF with a free-flyer base (the pelvis). Pinocchio's
conventions hold throughout: configuration q = [base position (world), base quaternion
(x, y, z, w), 18 joints]; velocity v = [base linear, base angular (both in the base frame),
18 joint rates].
The model object is kept apart from the data it fills: each function takes both.

With a stance sole held fixed (the paper's supporting foot as the basic link), the base
acceleration follows from the joint accelerations, and the inverse dynamics return the 18 joint
torques plus the ground reaction at that sole: the same function serves the computed-torque
controller and the nominal dynamic reactions.
"""

from dataclasses import dataclass
from typing import Dict, Optional, Sequence, Tuple

from biped_sim.model import description as desc
from biped_sim.model.transforms import cross3
import numpy as np
import pinocchio as pin

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
LOCAL = pin.ReferenceFrame.LOCAL
BASE_DOF = 6


class RobotModel:
    """The humanoid's Pinocchio model with frame ids of the soles (model only, no data)."""

    def __init__(self, gravity_world_m_s2: Sequence[float] = (0.0, 0.0, -9.81)):
        """Load the URDF with a free-flyer base and set the gravity vector [m/s^2] (world)."""
        self.model = pin.buildModelFromUrdf(str(desc.urdf_path()), pin.JointModelFreeFlyer())
        names = [n for n in self.model.names if n not in ('universe', 'root_joint')]
        if tuple(names) != desc.JOINT_NAMES:
            raise ValueError(f'URDF joints {names} differ from JOINT_NAMES')
        self.model.gravity.linear = np.asarray(gravity_world_m_s2, dtype=float)
        self.sole_frame = {s: self.model.getFrameId(f) for s, f in desc.SOLE_FRAMES.items()}
        self.base_frame = self.model.getFrameId(desc.BASE_LINK)
        self.total_mass_kg = float(pin.computeTotalMass(self.model))

    def new_data(self) -> pin.Data:
        """Return fresh Pinocchio data for this model."""
        return self.model.createData()


def configuration(base_position_m: Sequence[float], base_quat_xyzw: Sequence[float],
                  q_joints_rad: Sequence[float]) -> np.ndarray:
    """Return Pinocchio's q (25) from the base pose in world and the 18 joint angles."""
    return np.concatenate([base_position_m, base_quat_xyzw, q_joints_rad]).astype(float)


def generalized_velocity(base_quat_xyzw: Sequence[float], base_linear_world_m_s: Sequence[float],
                         base_angular_world_rad_s: Sequence[float],
                         qd_joints_rad_s: Sequence[float]) -> np.ndarray:
    """Return Pinocchio's v (24): the world-frame base twist is rotated into the base frame."""
    rot_t = pin.Quaternion(np.asarray(base_quat_xyzw, dtype=float)).toRotationMatrix().T
    return np.concatenate([rot_t @ np.asarray(base_linear_world_m_s, dtype=float),
                           rot_t @ np.asarray(base_angular_world_rad_s, dtype=float),
                           qd_joints_rad_s]).astype(float)


def mass_matrix(rm: RobotModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Return the joint-space inertia matrix H(q) (24x24, symmetric) by the CRBA."""
    h = pin.crba(rm.model, data, q)
    return np.triu(h) + np.triu(h, 1).T


def nonlinear_effects(rm: RobotModel, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Return h(q, v) (24): gravity, Coriolis and centrifugal generalized forces."""
    return pin.nonLinearEffects(rm.model, data, q, v).copy()


def gravity_torques(rm: RobotModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Return the generalized gravity forces g(q) (24)."""
    return pin.computeGeneralizedGravity(rm.model, data, q).copy()


def com_position(rm: RobotModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Return the whole-body centre of mass in world [m]."""
    return pin.centerOfMass(rm.model, data, q).copy()


def com_in_sole_m(rm: RobotModel, data: pin.Data, q: np.ndarray, stance: str) -> np.ndarray:
    """Return the whole-body centre of mass [m] in the `stance` sole frame."""
    return sole_placement(rm, data, q, stance).actInv(com_position(rm, data, q))


def sole_placements(rm: RobotModel, data: pin.Data, q: np.ndarray) -> Dict[str, pin.SE3]:
    """Return the poses of both sole frames in world (one forward-kinematics pass)."""
    pin.framesForwardKinematics(rm.model, data, q)
    return {side: data.oMf[f].copy() for side, f in rm.sole_frame.items()}


def sole_placement(rm: RobotModel, data: pin.Data, q: np.ndarray, side: str) -> pin.SE3:
    """Return the pose of the `side` sole frame in world."""
    return sole_placements(rm, data, q)[side]


@dataclass
class StanceDynamics:
    """Result of the stance-foot inverse dynamics at one instant."""

    tau_nm: np.ndarray              # (18,) joint torques
    force_sole_n: np.ndarray        # (3,) ground on foot, sole axes
    torque_sole_nm: np.ndarray      # (3,) about the sole origin, sole axes
    zmp_sole_m: np.ndarray          # (2,) x, y in the sole frame (NaN if the sole is unloaded)
    base_acceleration: np.ndarray   # (6,) Pinocchio base acceleration (base frame)


def constrained_base_acceleration(rm: RobotModel, data: pin.Data, q: np.ndarray,
                                  v: np.ndarray, qdd: np.ndarray, frame: int
                                  ) -> Tuple[np.ndarray, np.ndarray]:
    """Return (base acceleration, sole Jacobian in LOCAL) that keep `frame` unaccelerated."""
    model = rm.model
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    drift = pin.getFrameAcceleration(model, data, frame, LOCAL).vector
    jac = pin.computeFrameJacobian(model, data, q, frame, LOCAL)
    a_base = -np.linalg.solve(jac[:, :BASE_DOF], drift + jac[:, BASE_DOF:] @ qdd)
    return a_base, jac


def stance_inverse_dynamics(rm: RobotModel, data: pin.Data, q: np.ndarray, v: np.ndarray,
                            qdd_joints: np.ndarray, stance: str,
                            other_sole_wrench: Optional[np.ndarray] = None) -> StanceDynamics:
    """Return joint torques and the stance sole's ground reaction for joint accelerations `qdd`.

    The stance sole is held fixed (its spatial acceleration is zero); the base acceleration
    follows. RNEA gives the generalized forces; the six base rows can only come from the ground
    reaction f at the sole, tau_base = J_b^T f, and the joints carry the rest,
    tau = tau_j - J_j^T f.
    In double support, `other_sole_wrench` (6: force, torque in the other sole's frame) is a known
    ground reaction on the other foot; the stance sole takes the rest.
    """
    frame = rm.sole_frame[stance]
    a_base, jac = constrained_base_acceleration(rm, data, q, v, qdd_joints, frame)
    a = np.concatenate([a_base, qdd_joints])
    tau_full = pin.rnea(rm.model, data, q, v, a)
    if other_sole_wrench is not None:
        other = rm.sole_frame['right' if stance == 'left' else 'left']
        j_other = pin.computeFrameJacobian(rm.model, data, q, other, LOCAL)
        tau_full = tau_full - j_other.T @ np.asarray(other_sole_wrench, dtype=float)
    wrench = np.linalg.solve(jac[:, :BASE_DOF].T, tau_full[:BASE_DOF])
    tau = tau_full[BASE_DOF:] - jac[:, BASE_DOF:].T @ wrench
    force, torque = wrench[:3], wrench[3:]
    zmp = (np.array([-torque[1], torque[0]]) / force[2] if force[2] > 1e-6
           else np.full(2, np.nan))
    return StanceDynamics(tau, force, torque, zmp, a_base)


def floating_inverse_dynamics(rm: RobotModel, data: pin.Data, q: np.ndarray, v: np.ndarray,
                              qdd_joints: np.ndarray) -> np.ndarray:
    """Return the joint torques for `qdd_joints` with no contact at all (the base floats).

    With no external wrench the base rows of the dynamics vanish: a_b = -H_bb^-1 (H_bj qdd + h_b),
    and tau = H_jb a_b + H_jj qdd + h_j (the base reacts to the joints).
    """
    h_full = mass_matrix(rm, data, q)
    nle = nonlinear_effects(rm, data, q, v)
    b = slice(0, BASE_DOF)
    j = slice(BASE_DOF, None)
    a_base = -np.linalg.solve(h_full[b, b], h_full[b, j] @ qdd_joints + nle[b])
    return h_full[j, b] @ a_base + h_full[j, j] @ qdd_joints + nle[j]


def stance_mass_matrix(rm: RobotModel, data: pin.Data, q: np.ndarray, v: np.ndarray,
                       stance: str) -> Tuple[np.ndarray, np.ndarray]:
    """Return (H_s, h_s), 18x18 and 18, the joint-space dynamics with the stance sole as base.

    tau = H_s qdd + h_s equals `stance_inverse_dynamics(...).tau_nm`: with a = S qdd + a0 the
    constrained accelerations, H_s = S^T H S and h_s = S^T (H a0 + h); S^T J^T = 0 removes the
    ground reaction.
    """
    h_s, nle_s, _, _ = stance_affine_dynamics(rm, data, q, v, stance)
    return h_s, nle_s


def stance_affine_dynamics(rm: RobotModel, data: pin.Data, q: np.ndarray, v: np.ndarray,
                           stance: str) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (H_s, h_s, W, w0): tau = H_s qdd + h_s and the sole wrench w = W qdd + w0.

    The stance-foot model of `stance_inverse_dynamics` as affine maps of the joint accelerations
    (18): the torques, and the ground reaction (force, torque) at the stance sole, sole axes.
    """
    n = desc.NUM_JOINTS
    a0, jac = constrained_base_acceleration(rm, data, q, v, np.zeros(n), rm.sole_frame[stance])
    s = np.vstack([-np.linalg.solve(jac[:, :BASE_DOF], jac[:, BASE_DOF:]), np.eye(n)])
    h_full = mass_matrix(rm, data, q)
    h_times_s = h_full @ s
    bias = h_full @ np.concatenate([a0, np.zeros(n)]) + nonlinear_effects(rm, data, q, v)
    jac_base_t = jac[:, :BASE_DOF].T
    return (s.T @ h_times_s, s.T @ bias, np.linalg.solve(jac_base_t, h_times_s[:BASE_DOF]),
            np.linalg.solve(jac_base_t, bias[:BASE_DOF]))


def total_ground_wrench_world(rm: RobotModel, data: pin.Data, q: np.ndarray, v: np.ndarray,
                              a: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Return (force, moment about the world origin), world axes: the external wrench on the robot.

    Whatever the support, the six base rows of the RNEA are the total external wrench needed for
    the motion; it is the ground reaction, summed over the feet.
    """
    tau_full = pin.rnea(rm.model, data, q, v, a)
    rot = pin.Quaternion(q[3:7]).toRotationMatrix()
    force = rot @ tau_full[:3]
    moment = rot @ tau_full[3:6] + cross3(q[:3], force)
    return force, moment


def zmp_on_plane(force_world_n: np.ndarray, moment_origin_world_nm: np.ndarray,
                 plane_point_m: Optional[np.ndarray] = None,
                 plane_normal: Optional[np.ndarray] = None) -> np.ndarray:
    """Return the ZMP [m, world] of a ground wrench on a plane (default: z = 0).

    The ZMP is the point p of the plane about which the wrench's moment is parallel to the normal.
    """
    n = np.array([0.0, 0.0, 1.0]) if plane_normal is None else np.asarray(plane_normal, float)
    p0 = np.zeros(3) if plane_point_m is None else np.asarray(plane_point_m, float)
    f, m0 = np.asarray(force_world_n, float), np.asarray(moment_origin_world_nm, float)
    fn = f @ n
    if not fn > 1e-6:
        return np.full(3, np.nan)
    # Moment about p0, then the in-plane point where the tangential moment vanishes.
    m_p0 = m0 - cross3(p0, f)
    return p0 + cross3(n, m_p0) / fn
