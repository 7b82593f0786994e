"""Friction, damping and contact compliance of the robot's links and the ground, in Bullet."""

from typing import Sequence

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
