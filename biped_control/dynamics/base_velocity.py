"""The floating base's velocity: the stance sole at rest, checked against the trunk's gyro.

The robot has no sensor of its base's velocity. The tracking law takes the base twist that keeps
the stance sole at rest: its 6-D velocity J_b v_b + J_q q̇ = 0 (LOCAL frame), so
v_b = −J_b⁻¹ J_q q̇. That holds while the sole is flat on the ground; a sole that is not at rest
(a touchdown whose impact rolls the foot flat, a slip) makes the whole twist wrong with it: at a
late touchdown after a push the landing ankle's 27 rad/s read as a base turning at 26 rad/s, and
the Coriolis terms of that twist asked for 10⁴ N m (bench/RESULTS.md, "Touchdown rates").

The IMU's gyro measures the trunk's angular velocity itself. Where the trunk's rate that the
kinematic twist implies differs from the gyro by more than `RATE_TOLERANCE_RAD_S` about an axis,
the sole is taken not to be at rest: the twist's rotation then follows the gyro (the trunk's
angular velocity equals it) and its translation keeps only the sole's origin at rest (its linear
velocity zero, its rotation free), six equations for the six unknowns of v_b. While the sole is
at rest the two agree to a few hundredths of a rad/s (the walks of the main job) and the twist
is the kinematic one, bit for bit. Pure numpy + Pinocchio.
"""

from typing import Optional, Tuple

from biped_control.dynamics import robot_model as dyn
import numpy as np
import pinocchio as pin

#: The kinematic twist is kept while the trunk's rate it implies is within this of the gyro's
#: about every axis [rad/s]: the walks disagree by at most 0.06 rad/s, a rolling sole by tens.
RATE_TOLERANCE_RAD_S = 1.0


def base_velocity(rm: dyn.RobotModel, data, q: np.ndarray, qd_joints: np.ndarray,
                  sole_frame: int, trunk_frame: int,
                  trunk_angular_velocity_trunk_rad_s: Optional[np.ndarray] = None
                  ) -> Tuple[np.ndarray, bool]:
    """Return (v (24,), whether the gyro replaced the sole's rotation) for configuration `q`.

    Args:
        rm: the robot model.
        data: its Pinocchio data (overwritten).
        q: the Pinocchio configuration (25), base orientation from the IMU.
        qd_joints: the measured joint rates [rad/s] (18).
        sole_frame: the frame id of the sole taken to be at rest.
        trunk_frame: the frame id of the IMU's link (the trunk).
        trunk_angular_velocity_trunk_rad_s: the gyro's reading, the trunk's angular velocity in
            its own axes [rad/s]; None (or not 3 finite numbers): the sole's kinematics
            alone.
    """
    model = rm.model
    qd_joints = np.asarray(qd_joints, float)
    jac = pin.computeFrameJacobian(model, data, q, sole_frame, dyn.LOCAL)
    v = np.concatenate([-np.linalg.solve(jac[:, :6], jac[:, 6:] @ qd_joints), qd_joints])
    if trunk_angular_velocity_trunk_rad_s is None:
        return v, False
    gyro = np.asarray(trunk_angular_velocity_trunk_rad_s, float)
    if gyro.shape != (3,) or not np.all(np.isfinite(gyro)):
        return v, False
    trunk = pin.computeFrameJacobian(model, data, q, trunk_frame, dyn.LOCAL)[3:]
    if np.max(np.abs(trunk @ v - gyro)) <= RATE_TOLERANCE_RAD_S:
        return v, False
    a = np.vstack([jac[:3, :6], trunk[:, :6]])
    b = np.concatenate([-jac[:3, 6:] @ qd_joints, gyro - trunk[:, 6:] @ qd_joints])
    return np.concatenate([np.linalg.solve(a, b), qd_joints]), True
