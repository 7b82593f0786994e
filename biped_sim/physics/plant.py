"""PyBullet simulation of the humanoid: torque-controlled joints on an inclined ground plane.

The pure simulation core: no ROS. It owns (or is handed) its own `BulletClient`, never the global
client, so several simulations can live in one process. World frame: REP 103 (x forward, y left,
z up); the ground plane passes through the world origin.
"""

import copy
from typing import Dict, Optional, Tuple

from biped_sim.model import description as desc
from biped_sim.model.transforms import (pose_matrix, quat_from_rotation, rotation_from_quat,
                                        slope_rotation)
from biped_sim.physics.bullet_client import quiet_client
from biped_sim.physics.contact_model import configure_contacts, sole_wrench_from_contacts
from biped_sim.physics.initial_state import (base_pose_world, InitialState,
                                             standing_initial_state)
from biped_sim.physics.perturbation import perturb_joints
from biped_sim.physics.push import apply_pushes, Wrench
from biped_sim.physics.robot_state import RobotState, SoleWrench
from biped_sim.physics.sim_config import SimConfig
import numpy as np
import pybullet
from pybullet_utils.bullet_client import BulletClient

GRAVITY_M_S2 = 9.81
#: Bullet position-motor gains of the hold fallback (`BipedPhysics.hold`): the share of the
#: position and of the velocity error the constraint removes per step.
HOLD_POSITION_GAIN = 0.2
HOLD_VELOCITY_GAIN = 1.0


class BipedPhysics:
    """The simulated robot and ground. `step(tau)` advances one control period."""

    def __init__(self, config: SimConfig, client: Optional[BulletClient] = None):
        """Create the world in `client` (a new headless client by default)."""
        self.config = config
        self.client = client if client is not None else quiet_client(pybullet.DIRECT)
        c = self.client
        c.resetSimulation()
        c.setGravity(0.0, 0.0, -GRAVITY_M_S2)
        c.setTimeStep(config.physics_dt_s)
        c.setPhysicsEngineParameter(numSolverIterations=config.solver_iterations)
        self.ground_rotation = slope_rotation(config.slope_sagittal_deg, config.slope_frontal_deg)
        plane_shape = c.createCollisionShape(pybullet.GEOM_PLANE)
        self.ground_id = c.createMultiBody(0, plane_shape, -1, [0, 0, 0],
                                           quat_from_rotation(self.ground_rotation))
        self.robot_id = c.loadURDF(str(desc.urdf_path()), [0, 0, 1],
                                   flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        self.link_index: Dict[str, int] = {desc.BASE_LINK: -1}
        joint_by_name = {}
        for i in range(c.getNumJoints(self.robot_id)):
            info = c.getJointInfo(self.robot_id, i)
            joint_by_name[info[1].decode()] = i
            self.link_index[info[12].decode()] = i
        self.joint_ids = [joint_by_name[n] for n in desc.JOINT_NAMES]
        self.effort_limit_nm = np.array(
            [c.getJointInfo(self.robot_id, j)[10] for j in self.joint_ids])
        self.position_limit_rad = np.array(
            [c.getJointInfo(self.robot_id, j)[8:10] for j in self.joint_ids])
        self.foot_links = {s: self.link_index[n] for s, n in desc.FOOT_LINKS.items()}
        self.sole_links = {s: self.link_index[n] for s, n in desc.SOLE_FRAMES.items()}
        configure_contacts(c, self.robot_id, self.ground_id, list(self.foot_links.values()),
                           config)
        self.t_s = 0.0
        self.applied_tau_nm = np.zeros(desc.NUM_JOINTS)
        self.fallen = False
        self._prev_trunk_vel = np.zeros(3)
        self._trunk_acc = np.zeros(3)
        self._wrench_sum: Dict[str, np.ndarray] = {}
        self.external: Dict[str, Wrench] = {}       # link -> pushing wrench, its frame
        self.reset(standing_initial_state(config.slope_sagittal_deg))

    @property
    def total_mass_kg(self) -> float:
        """Total robot mass [kg] as PyBullet sees it."""
        c, r = self.client, self.robot_id
        return sum(c.getDynamicsInfo(r, i)[0] for i in range(-1, c.getNumJoints(r)))

    def reset(self, initial: InitialState, t_s: Optional[float] = None) -> None:
        """Place the robot in `initial`; sim time becomes `t_s` (unchanged if None)."""
        c, r = self.client, self.robot_id
        self.external = {}
        q = np.asarray(initial.q_rad, dtype=float)
        qd = np.asarray(initial.qd_rad_s, dtype=float)
        if q.shape != (desc.NUM_JOINTS,) or qd.shape != (desc.NUM_JOINTS,):
            raise ValueError(
                f'initial state needs {desc.NUM_JOINTS} joint positions and velocities')
        if initial.anchor not in ('left', 'right', 'mid'):
            raise ValueError(f"anchor must be 'left', 'right' or 'mid', not {initial.anchor!r}")
        c.resetBasePositionAndOrientation(r, [0, 0, 0], [0, 0, 0, 1])
        for j, qj in zip(self.joint_ids, q):
            c.resetJointState(r, j, qj, 0.0)
        sole_in_base = {s: pose_matrix(*c.getLinkState(r, i, computeForwardKinematics=1)[4:6])
                        for s, i in self.sole_links.items()}
        base_in_world = base_pose_world(initial, sole_in_base, self.ground_rotation)
        c.resetBasePositionAndOrientation(r, base_in_world[:3, 3],
                                          quat_from_rotation(base_in_world[:3, :3]))
        twist = np.asarray(initial.base_twist_world, dtype=float)
        c.resetBaseVelocity(r, twist[:3], twist[3:])
        for j, qj, vj in zip(self.joint_ids, q, qd):
            c.resetJointState(r, j, qj, vj)
        # Bullet's default velocity motors would fight the torques: release them.
        c.setJointMotorControlArray(r, self.joint_ids, pybullet.VELOCITY_CONTROL,
                                    forces=[0.0] * desc.NUM_JOINTS)
        if not np.any(qd) and not np.any(twist):
            self._settle()
        if t_s is not None:
            self.t_s = float(t_s)
        self.applied_tau_nm = np.zeros(desc.NUM_JOINTS)
        self.fallen = False
        self._prev_trunk_vel = self._trunk_velocity_world()
        self._trunk_acc = np.zeros(3)
        self._wrench_sum = {s: self._sole_wrench_now(s) for s in self.sole_links}
        self._n_wrench = 1

    def save(self) -> Tuple[int, dict]:
        """Return the world's state now: Bullet's (kept in the client) and this object's own.

        `restore` puts it back; stepping on from it is bit for bit what stepping on from here
        is (Bullet's saveState keeps the contact points it warm-starts from).
        """
        own = copy.deepcopy({k: v for k, v in vars(self).items() if k != 'client'})
        return self.client.saveState(), own

    def restore(self, saved: Tuple[int, dict]) -> None:
        """Put the world back to a state `save` returned (of this object)."""
        state_id, own = saved
        self.client.restoreState(stateId=state_id)
        vars(self).update(copy.deepcopy(own))

    def perturb_joints(self, dq_rad: np.ndarray, keep_sole: Optional[str] = None) -> np.ndarray:
        """Displace the joints by `dq_rad` now (`perturbation.perturb_joints`)."""
        return perturb_joints(self, dq_rad, keep_sole)

    def _settle(self) -> None:
        """Let a static start sink into contact with braked joints; the clock does not move.

        Bullet builds contact forces over a few steps; without this, a controller's first torques
        would act on soles that do not yet carry the weight.
        """
        c, r = self.client, self.robot_id
        for _ in range(self.config.settle_steps):
            c.setJointMotorControlArray(r, self.joint_ids, pybullet.VELOCITY_CONTROL,
                                        targetVelocities=[0.0] * desc.NUM_JOINTS,
                                        forces=self.effort_limit_nm.tolist())
            c.stepSimulation()
        c.setJointMotorControlArray(r, self.joint_ids, pybullet.VELOCITY_CONTROL,
                                    forces=[0.0] * desc.NUM_JOINTS)

    def step(self, tau_nm: np.ndarray) -> None:
        """Apply joint torques `tau_nm` (18, `JOINT_NAMES` order) for one control period.

        The caller is responsible for validating and clipping; this only refuses non-finite input.
        """
        tau = np.asarray(tau_nm, dtype=float)
        if tau.shape != (desc.NUM_JOINTS,) or not np.all(np.isfinite(tau)):
            raise ValueError('torques must be 18 finite values')
        self._advance(pybullet.TORQUE_CONTROL, {'forces': tau.tolist()})
        self.applied_tau_nm = tau.copy()

    def brake(self, max_effort_nm: np.ndarray) -> None:
        """Safe fallback for one control period: drive every joint velocity to zero.

        Bullet's velocity motor solves this implicitly (stable for any link inertia, unlike an
        explicit -D qd), with at most `max_effort_nm` per joint; it acts as a saturating damper.
        """
        limit = np.clip(np.asarray(max_effort_nm, dtype=float), 0.0, None)
        self._advance(pybullet.VELOCITY_CONTROL,
                      {'targetVelocities': [0.0] * desc.NUM_JOINTS, 'forces': limit.tolist()})

    def hold(self, q_ref_rad: np.ndarray, max_effort_nm: np.ndarray) -> None:
        """Safe fallback for one control period: hold the joints at `q_ref_rad`, at rest.

        Bullet's position motor, a constraint solved with the rest of the step: the torque it
        finds includes what gravity and the contacts load each joint with (an implicit gravity
        compensation, with no dynamics model here), and a joint-space PD to the pose
        (`HOLD_POSITION_GAIN`, `HOLD_VELOCITY_GAIN`), with at most `max_effort_nm` per joint.
        """
        limit = np.clip(np.asarray(max_effort_nm, dtype=float), 0.0, None)
        self._advance(pybullet.POSITION_CONTROL, {
            'targetPositions': np.asarray(q_ref_rad, dtype=float).tolist(),
            'targetVelocities': [0.0] * desc.NUM_JOINTS,
            'positionGains': [HOLD_POSITION_GAIN] * desc.NUM_JOINTS,
            'velocityGains': [HOLD_VELOCITY_GAIN] * desc.NUM_JOINTS,
            'forces': limit.tolist()})

    def servo(self, q_ref_rad: np.ndarray, qd_ref_rad_s: np.ndarray, position_gain: float = 0.5,
              velocity_gain: float = 1.0) -> None:
        """Drive the joints along a reference with Bullet's own position servo, one period.

        Bullet's POSITION_CONTROL motor (constraint based, torques capped at the URDF effort
        limits). Used to check that a nominal gait is dynamically balanced independently of the
        project's controllers; the walking stack itself only sends torques.
        """
        self._advance(pybullet.POSITION_CONTROL, {
            'targetPositions': np.asarray(q_ref_rad, dtype=float).tolist(),
            'targetVelocities': np.asarray(qd_ref_rad_s, dtype=float).tolist(),
            'positionGains': [position_gain] * desc.NUM_JOINTS,
            'velocityGains': [velocity_gain] * desc.NUM_JOINTS,
            'forces': self.effort_limit_nm.tolist()})

    def set_external_wrenches(self, wrenches: Dict[str, Wrench]) -> None:
        """Push links during the next control periods (until set again; {} for none).

        Args:
            wrenches: link name -> (force [N], torque [N m]), both in that link's frame, the
                force applied at the link frame's origin (`push.PushSchedule.wrenches_at`).
        """
        unknown = set(wrenches) - set(self.link_index)
        if unknown:
            raise ValueError(f'no such links: {sorted(unknown)}')
        self.external = {k: (np.asarray(f, float), np.asarray(m, float))
                         for k, (f, m) in wrenches.items()}

    def _advance(self, mode: int, motor_args: dict) -> None:
        c, r = self.client, self.robot_id
        self._wrench_sum = {s: np.zeros(6) for s in self.sole_links}
        applied = np.zeros(desc.NUM_JOINTS)
        for _ in range(self.config.substeps):
            # Bullet forgets torque commands after every stepSimulation: re-apply each substep.
            c.setJointMotorControlArray(r, self.joint_ids, mode, **motor_args)
            apply_pushes(self)          # external forces too are cleared by each step
            c.stepSimulation()
            if mode != pybullet.TORQUE_CONTROL:
                # The torque Bullet's motors applied (it reports zero under TORQUE_CONTROL).
                applied += [js[3] for js in c.getJointStates(r, self.joint_ids)]
            for s in self.sole_links:
                self._wrench_sum[s] += self._sole_wrench_now(s)
        if mode != pybullet.TORQUE_CONTROL:
            # Leave the motors released, as torque control expects.
            c.setJointMotorControlArray(r, self.joint_ids, pybullet.VELOCITY_CONTROL,
                                        forces=[0.0] * desc.NUM_JOINTS)
        self._n_wrench = self.config.substeps
        dt = self.config.substeps * self.config.physics_dt_s
        self.t_s += dt
        self.applied_tau_nm = applied / self.config.substeps
        vel = self._trunk_velocity_world()
        self._trunk_acc = (vel - self._prev_trunk_vel) / dt
        self._prev_trunk_vel = vel
        self.fallen = self.fallen or self._fall_detected()

    def _trunk_velocity_world(self) -> np.ndarray:
        st = self.client.getLinkState(self.robot_id, self.link_index[desc.TRUNK_LINK],
                                      computeLinkVelocity=1)
        return np.array(st[6])

    def _sole_wrench_now(self, side: str) -> np.ndarray:
        return sole_wrench_from_contacts(self.client, self.robot_id, self.ground_id,
                                         self.foot_links[side], self.sole_links[side])

    def _fall_detected(self) -> bool:
        c, r = self.client, self.robot_id
        normal = self.ground_rotation[:, 2]
        base_pos = np.array(c.getBasePositionAndOrientation(r)[0])
        trunk_quat = c.getLinkState(r, self.link_index[desc.TRUNK_LINK])[5]
        trunk_z = rotation_from_quat(trunk_quat)[:, 2]
        tilt_deg = np.degrees(np.arccos(np.clip(trunk_z @ normal, -1.0, 1.0)))
        foot_links = set(self.foot_links.values())
        other_contact = any(cp[3] not in foot_links
                            for cp in c.getContactPoints(r, self.ground_id))
        return bool(base_pos @ normal < self.config.fall_height_m
                    or tilt_deg > self.config.fall_tilt_deg or other_contact)

    def state(self) -> RobotState:
        """Return the current sensors and ground truth, at time `t_s`."""
        c, r = self.client, self.robot_id
        js = c.getJointStates(r, self.joint_ids)
        base_pos, base_quat = c.getBasePositionAndOrientation(r)
        base_v, base_w = c.getBaseVelocity(r)
        # Forward kinematics again: after a reset (perturb_joints) the cached link state is stale.
        trunk = c.getLinkState(r, self.link_index[desc.TRUNK_LINK], computeLinkVelocity=1,
                               computeForwardKinematics=1)
        rot_trunk = rotation_from_quat(trunk[5])
        gravity = np.array([0.0, 0.0, -GRAVITY_M_S2])
        wrenches = {}
        for s in self.sole_links:
            w = self._wrench_sum[s] / self._n_wrench
            pos, quat = c.getLinkState(r, self.sole_links[s], computeForwardKinematics=1)[4:6]
            wrenches[s] = SoleWrench(force_n=w[:3], torque_nm=w[3:],
                                     sole_position_world_m=np.array(pos),
                                     sole_quat_world_xyzw=np.array(quat))
        return RobotState(
            t_s=self.t_s,
            q_rad=np.array([j[0] for j in js]),
            qd_rad_s=np.array([j[1] for j in js]),
            tau_applied_nm=self.applied_tau_nm.copy(),
            base_position_world_m=np.array(base_pos),
            base_quat_world_xyzw=np.array(base_quat),
            base_linear_velocity_world_m_s=np.array(base_v),
            base_angular_velocity_world_rad_s=np.array(base_w),
            trunk_quat_world_xyzw=np.array(trunk[5]),
            trunk_angular_velocity_trunk_rad_s=rot_trunk.T @ np.array(trunk[7]),
            trunk_specific_force_trunk_m_s2=rot_trunk.T @ (self._trunk_acc - gravity),
            sole_wrenches=wrenches,
            fallen=self.fallen,
        )

    def com_world_m(self) -> np.ndarray:
        """Whole-body centre of mass in world [m] (ground truth, for tests and reports)."""
        c, r = self.client, self.robot_id
        total, acc = 0.0, np.zeros(3)
        for i in range(-1, c.getNumJoints(r)):
            m = c.getDynamicsInfo(r, i)[0]
            pos = (c.getBasePositionAndOrientation(r)[0] if i < 0
                   else c.getLinkState(r, i, computeForwardKinematics=1)[0])
            total += m
            acc += m * np.array(pos)
        return acc / total

    def close(self) -> None:
        """Disconnect the physics client."""
        try:
            self.client.disconnect()
        except pybullet.error:
            pass
