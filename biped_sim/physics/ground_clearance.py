"""Keep a leg out of the ground after a state reset (a deviation applied mid-walk).

At a liftoff the swing foot still touches the ground; an initial deviation that lowers it would
start the simulation with the leg inside the ground, and Bullet then throws the robot. `lift_leg`
changes that leg's joints, least squares on the sole's Jacobian with the sole's orientation kept,
until every link of the leg is `clearance_m` above the ground plane.
"""

from typing import Sequence

import numpy as np


def penetration_m(client, robot_id: int, ground_id: int, links: Sequence[int],
                  search_m: float = 0.05) -> float:
    """Return the smallest signed distance [m] of `links` to the ground (search_m if none)."""
    nearest = search_m
    for link in links:
        for cp in client.getClosestPoints(robot_id, ground_id, search_m, linkIndexA=link):
            nearest = min(nearest, cp[8])
    return float(nearest)


def lift_leg(client, robot_id: int, ground_id: int, ground_normal: np.ndarray,
             leg_joints: Sequence[int], sole_link: int, leg_links: Sequence[int],
             clearance_m: float = 0.005, iterations: int = 8) -> np.ndarray:
    """Move `leg_joints` until `leg_links` clear the ground; return the joint change [rad].

    Velocities are kept. The sole is moved along the ground normal by the missing clearance
    (its orientation held) through the damped pseudo-inverse of its Jacobian over the leg joints.
    """
    movable = [j for j in range(client.getNumJoints(robot_id))
               if client.getJointInfo(robot_id, j)[2] != 4]        # 4: JOINT_FIXED
    column = {j: k for k, j in enumerate(movable)}
    total = np.zeros(len(leg_joints))
    for _ in range(iterations):
        depth = penetration_m(client, robot_id, ground_id, leg_links)
        if depth >= clearance_m:
            break
        q = [client.getJointState(robot_id, j)[0] for j in movable]
        zeros = [0.0] * len(movable)
        lin, ang = client.calculateJacobian(robot_id, sole_link, [0.0, 0.0, 0.0], q, zeros,
                                            zeros)
        jac = np.vstack([np.array(lin), np.array(ang)])
        offset = jac.shape[1] - len(movable)                         # 6 for a floating base
        j_leg = jac[:, [offset + column[j] for j in leg_joints]]
        target = np.concatenate([(clearance_m - depth + 1e-3) * np.asarray(ground_normal),
                                 np.zeros(3)])
        dq = j_leg.T @ np.linalg.solve(j_leg @ j_leg.T + 1e-6 * np.eye(6), target)
        for j, d in zip(leg_joints, dq):
            pos, vel = client.getJointState(robot_id, j)[:2]
            client.resetJointState(robot_id, j, pos + d, vel)
        total += dq
    return total
