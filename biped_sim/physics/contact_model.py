"""Friction, damping and contact compliance of the robot's links and the ground, in Bullet.

Also the reading of a sole's contact points as the wrench a force/torque sensor would measure
(`sole_wrench_from_contacts`).
"""

from typing import Sequence, Tuple

from biped_sim.model.transforms import rotation_from_quat
import numpy as np
from pybullet_utils.bullet_client import BulletClient


def configure_contacts(client: BulletClient, robot_id: int, ground_id: int,
                       foot_links: Sequence[int], config) -> None:
    """Set every link's friction and damping, and the soles' compliance, from a `SimConfig`.

    Bullet's default link and joint damping are not part of the rigid-body model: removed.
    With `config.sole_stiffness_n_m` > 0 each contact point of a foot is a spring-damper
    (`sole_stiffness_n_m` [N/m], `sole_damping_n_s_m` [N s/m]) instead of Bullet's rigid
    contact: a sole with some compliance, as a rubber sole has.
    """
    for link in [-1] + list(range(client.getNumJoints(robot_id))):
        client.changeDynamics(robot_id, link, linearDamping=0.0, angularDamping=0.0,
                              jointDamping=0.0, lateralFriction=config.friction,
                              spinningFriction=0.0, rollingFriction=0.0, restitution=0.0)
    client.changeDynamics(ground_id, -1, lateralFriction=config.friction, restitution=0.0)
    if config.sole_stiffness_n_m > 0.0:
        for link in foot_links:
            client.changeDynamics(robot_id, link, contactStiffness=config.sole_stiffness_n_m,
                                  contactDamping=config.sole_damping_n_s_m)


def sole_wrench_from_contacts(client: BulletClient, robot_id: int, ground_id: int,
                              foot_link: int, sole_link: int) -> np.ndarray:
    """Return the ground's wrench on a foot now, (force, torque) in its sole frame (6,).

    Summed over Bullet's contact points of the foot with the ground; zero without contact.
    """
    contacts = client.getContactPoints(robot_id, ground_id, foot_link, -1)
    if not contacts:
        return np.zeros(6)
    pos, quat = client.getLinkState(robot_id, sole_link, computeForwardKinematics=1)[4:6]
    rot_t = rotation_from_quat(quat).T
    force_w, torque_w = _contact_sums(contacts, pos)
    return np.concatenate([rot_t @ np.array(force_w), rot_t @ np.array(torque_w)])


def _contact_sums(contacts: Sequence[tuple], origin: Sequence[float]
                  ) -> Tuple[Tuple[float, float, float], Tuple[float, float, float]]:
    """Return (force, torque about `origin`) [world] of Bullet's contact points, as plain floats.

    contactNormalOnB points from the ground (B) to the foot (A); the friction directions with
    their forces give the ground's tangential force on A. The arithmetic, in its order, is
    numpy's on (N, 3) arrays (`sole_wrench.contact_wrench_in_sole` after an einsum), bit for bit
    and signed zeros included, for the up to 4 points Bullet keeps for a box on a plane (numpy's
    sums turn pairwise from 8); numpy's per-call cost on so few points was most of the
    simulator's Python time per step.

    Args:
        contacts: Bullet's `getContactPoints` tuples (6: position on the ground, 7: its normal,
            9: normal force, 10 / 11 and 12 / 13: the friction forces and directions).
        origin: the sole frame's origin [m, world], which the torque is taken about.
    """
    ox, oy, oz = origin
    force = torque = (0.0, 0.0, 0.0)
    for cp in contacts:
        (px, py, pz), (nx, ny, nz), fn = cp[6], cp[7], cp[9]
        fa, (ax, ay, az), fb, (bx, by, bz) = cp[10], cp[11], cp[12], cp[13]
        # Normal, then the two friction directions (the einsum's order, from +0.0).
        fx = 0.0 + fn * nx + fa * ax + fb * bx
        fy = 0.0 + fn * ny + fa * ay + fb * by
        fz = 0.0 + fn * nz + fa * az + fb * bz
        lx, ly, lz = px - ox, py - oy, pz - oz
        force = (force[0] + fx, force[1] + fy, force[2] + fz)
        torque = (torque[0] + (ly * fz - lz * fy), torque[1] + (lz * fx - lx * fz),
                  torque[2] + (lx * fy - ly * fx))
    return force, torque
