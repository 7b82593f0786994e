"""Initial deviations applied mid-simulation: joints displaced, a sole kept on the ground.

Used by the in-process trial loop for the `paper_half_step` scenario. `sim` is a
`biped_sim.physics.plant.BipedPhysics` (its client, robot, links and joints).
"""

from typing import Optional

from biped_sim.model import description as desc
from biped_sim.model.transforms import pose_matrix, quat_from_rotation
from biped_sim.physics.ground_clearance import lift_leg
import numpy as np


def perturb_joints(sim, dq_rad: np.ndarray, keep_sole: Optional[str] = None) -> np.ndarray:
    """Displace the joint angles by `dq_rad` now, keeping every velocity (a deviation).

    With `keep_sole` ('left' or 'right') that sole keeps its pose on the ground and the rest
    of the body moves (the stance foot as the base link, as in the paper); the other leg is
    then lifted out of the ground if the deviation put it there (`ground_clearance`).
    Otherwise the pelvis keeps its pose. Returns the deviation applied [rad] (18).
    """
    applied = np.asarray(dq_rad, dtype=float).copy()
    c, r = sim.client, sim.robot_id
    sole_before = None
    if keep_sole is not None:
        sole_before = pose_matrix(*c.getLinkState(r, sim.sole_links[keep_sole],
                                                  computeForwardKinematics=1)[4:6])
    for j, dq in zip(sim.joint_ids, np.asarray(dq_rad, dtype=float)):
        q, qd = c.getJointState(r, j)[:2]
        c.resetJointState(r, j, q + dq, qd)
    if sole_before is None:
        return applied
    base = pose_matrix(*c.getBasePositionAndOrientation(r))
    sole_after = pose_matrix(*c.getLinkState(r, sim.sole_links[keep_sole],
                                             computeForwardKinematics=1)[4:6])
    new_base = sole_before @ np.linalg.inv(sole_after) @ base
    c.resetBasePositionAndOrientation(r, new_base[:3, 3],
                                      quat_from_rotation(new_base[:3, :3]))
    # The same joint rates on the new geometry move the sole: change the base twist by the
    # rigid motion that brings the sole back to rest (omega_s -> 0, v_s -> 0).
    v, w = (np.array(x) for x in c.getBaseVelocity(r))
    st = c.getLinkState(r, sim.sole_links[keep_sole], computeLinkVelocity=1,
                        computeForwardKinematics=1)
    v_s, w_s = np.array(st[6]), np.array(st[7])
    lever = np.array(st[4]) - new_base[:3, 3]
    c.resetBaseVelocity(r, v - v_s + np.cross(w_s, lever), w - w_s)
    other = 'right' if keep_sole == 'left' else 'left'
    prefix = other[0] + '_'
    leg = [k for k, n in enumerate(desc.JOINT_NAMES)
           if n.startswith(prefix) and n[2:] in desc.LEG_JOINTS]
    leg_ids = [sim.joint_ids[k] for k in leg]
    applied[leg] += lift_leg(c, r, sim.ground_id, sim.ground_rotation[:, 2], leg_ids,
                             sim.sole_links[other], leg_ids + [sim.sole_links[other]])
    return applied
