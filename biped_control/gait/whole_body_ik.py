"""Whole-body inverse kinematics of the gait: soles, CoM and an upright pelvis.

Tasks (18 rows, world axes): left sole pose (6), right sole pose (6), CoM position (3), pelvis
orientation (3). Unknowns (18): the floating base (6) and the 12 leg joints. The waist and arms are
held at fixed angles (documented choice: no arm swing), so the system is square and solved by
Newton's method for positions, and exactly for velocities and accelerations:

    J v = x_dot,    J a = x_ddot - J_dot v.
"""

from dataclasses import dataclass
from typing import Dict, Tuple

from biped_control.dynamics.robot_model import LWA, RobotModel
from biped_sim.model import description as desc
import numpy as np
import pinocchio as pin

LEG_V = np.arange(6, 6 + 12)          # velocity indices of the 12 leg joints
SOLVED_V = np.concatenate([np.arange(6), LEG_V])


@dataclass
class TaskTargets:
    """Targets at one instant; soles stay level with zero yaw, the pelvis upright."""

    sole_pos_m: Dict[str, np.ndarray]       # side -> (3,)
    sole_vel_m_s: Dict[str, np.ndarray]
    sole_acc_m_s2: Dict[str, np.ndarray]
    com_pos_m: np.ndarray
    com_vel_m_s: np.ndarray
    com_acc_m_s2: np.ndarray


class WholeBodyIK:
    """Solves the gait's IK with Pinocchio, warm-started from the previous sample."""

    def __init__(self, rm: RobotModel, fixed_joints_rad: Dict[str, float]):
        """Hold the waist and arm joints at `fixed_joints_rad` (missing names: 0)."""
        self.rm = rm
        self.data = rm.new_data()
        self.fixed = {n: fixed_joints_rad.get(n, 0.0) for n in desc.JOINT_NAMES[12:]}
        self.frames = [rm.sole_frame['left'], rm.sole_frame['right']]

    def initial_configuration(self) -> np.ndarray:
        """Return a start guess: the standing pose with the pelvis at the CoM height."""
        q_j = desc.standing_pose()
        for name, val in self.fixed.items():
            q_j[desc.JOINT_NAMES.index(name)] = val
        return np.concatenate([[0.0, 0.0, 0.92, 0.0, 0.0, 0.0, 1.0], q_j])

    def _jacobian(self, q: np.ndarray) -> np.ndarray:
        model, data = self.rm.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        rows = [pin.getFrameJacobian(model, data, f, LWA) for f in self.frames]
        rows.append(pin.jacobianCenterOfMass(model, data, q, False))
        rows.append(pin.getFrameJacobian(model, data, self.rm.base_frame, LWA)[3:])
        return np.vstack(rows)[:, SOLVED_V]

    def _error(self, q: np.ndarray, tgt: TaskTargets) -> np.ndarray:
        model, data = self.rm.model, self.data
        pin.framesForwardKinematics(model, data, q)
        com = pin.centerOfMass(model, data, q)
        err = []
        for side, f in zip(('left', 'right'), self.frames):
            m = data.oMf[f]
            err += [tgt.sole_pos_m[side] - m.translation, pin.log3(m.rotation.T)]
        err.append(tgt.com_pos_m - com)
        err.append(pin.log3(data.oMf[self.rm.base_frame].rotation.T))
        # log3(R^T) is the world rotation that takes R back to identity (small-angle exact
        # enough for Newton; it converges to the exact solution).
        return np.concatenate(err)

    def solve(self, q_guess: np.ndarray, tgt: TaskTargets, tol: float = 1e-10,
              max_iter: int = 20) -> Tuple[np.ndarray, float]:
        """Return (q, residual norm) reaching the position targets from `q_guess`."""
        q = q_guess.copy()
        for _ in range(max_iter):
            err = self._error(q, tgt)
            res = float(np.linalg.norm(err))
            if res < tol:
                break
            dv = np.zeros(self.rm.model.nv)
            dv[SOLVED_V] = np.linalg.solve(self._jacobian(q), err)
            q = pin.integrate(self.rm.model, q, dv)
        return q, res

    def velocity(self, q: np.ndarray, tgt: TaskTargets) -> np.ndarray:
        """Return v (24) realizing the task velocities (waist and arms at rest)."""
        xdot = np.concatenate([tgt.sole_vel_m_s['left'], np.zeros(3),
                               tgt.sole_vel_m_s['right'], np.zeros(3),
                               tgt.com_vel_m_s, np.zeros(3)])
        v = np.zeros(self.rm.model.nv)
        v[SOLVED_V] = np.linalg.solve(self._jacobian(q), xdot)
        return v

    def acceleration(self, q: np.ndarray, v: np.ndarray, tgt: TaskTargets) -> np.ndarray:
        """Return a (24) realizing the task accelerations, given q and v."""
        model, data = self.rm.model, self.data
        zero = np.zeros(model.nv)
        pin.forwardKinematics(model, data, q, v, zero)
        pin.updateFramePlacements(model, data)
        drift = []
        for f in self.frames:
            drift += [pin.getFrameClassicalAcceleration(model, data, f, LWA).linear,
                      pin.getFrameAcceleration(model, data, f, LWA).angular]
        pin.centerOfMass(model, data, q, v, zero)
        drift.append(data.acom[0].copy())
        drift.append(pin.getFrameAcceleration(model, data, self.rm.base_frame, LWA).angular)
        xddot = np.concatenate([tgt.sole_acc_m_s2['left'], np.zeros(3),
                                tgt.sole_acc_m_s2['right'], np.zeros(3),
                                tgt.com_acc_m_s2, np.zeros(3)])
        a = np.zeros(model.nv)
        a[SOLVED_V] = np.linalg.solve(self._jacobian(q), xddot - np.concatenate(drift))
        return a
