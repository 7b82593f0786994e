"""The robot's link frames from its URDF and a joint state: what /tf carries (pure numpy).

`KinematicTree` reads the URDF's joints once (parent, child, origin, axis, type).
`joint_transforms` gives each joint's parent -> child transform for given joint angles, the
tree robot_state_publisher would broadcast; `link_poses_world` composes them from the pelvis
pose in world. A test checks the sole frames against Pinocchio's kinematics.
"""

from dataclasses import dataclass
from typing import Dict, List, Tuple
import xml.etree.ElementTree as ET

import numpy as np

Transform = np.ndarray     # (4, 4) homogeneous, parent <- child


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """Return URDF's rotation of fixed-axis roll, pitch, yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def axis_rotation(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Return the rotation by `angle_rad` about the unit `axis` (Rodrigues)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1.0 - np.cos(angle_rad)) * (k @ k)


def _vector(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


@dataclass(frozen=True)
class UrdfJoint:
    """One URDF joint: `origin` is parent <- joint frame at zero angle; `axis` in that frame."""

    name: str
    kind: str              # 'revolute', 'continuous', 'prismatic' or 'fixed'
    parent: str
    child: str
    origin: Transform
    axis: np.ndarray

    def transform(self, position: float = 0.0) -> Transform:
        """Return parent <- child at joint position `position` [rad or m]."""
        motion = np.eye(4)
        if self.kind in ('revolute', 'continuous'):
            motion[:3, :3] = axis_rotation(self.axis, position)
        elif self.kind == 'prismatic':
            motion[:3, 3] = self.axis * position
        return self.origin @ motion


class KinematicTree:
    """The joints of a URDF, in an order where every parent link comes before its children."""

    def __init__(self, urdf_text: str):
        """Parse the URDF's joints (links without joints are roots)."""
        joints = []
        for j in ET.fromstring(urdf_text).iter('joint'):
            origin = j.find('origin')
            origin = {} if origin is None else origin.attrib
            tf = np.eye(4)
            tf[:3, :3] = rpy_matrix(_vector(origin.get('rpy', '0 0 0')))
            tf[:3, 3] = _vector(origin.get('xyz', '0 0 0'))
            axis = j.find('axis')
            a = _vector('1 0 0' if axis is None else axis.get('xyz', '1 0 0'))
            joints.append(UrdfJoint(j.get('name'), j.get('type'), j.find('parent').get('link'),
                                    j.find('child').get('link'), tf, a / np.linalg.norm(a)))
        children = {j.child for j in joints}
        known = {j.parent for j in joints} - children      # the root link(s)
        self.roots = sorted(known)
        ordered, pending = [], list(joints)
        while pending:
            ready = [j for j in pending if j.parent in known]
            if not ready:
                raise ValueError('the URDF joints do not form a tree')
            for j in ready:
                ordered.append(j)
                known.add(j.child)
                pending.remove(j)
        self.joints: List[UrdfJoint] = ordered

    def joint_transforms(self, positions: Dict[str, float]
                         ) -> List[Tuple[str, str, Transform]]:
        """Return (parent, child, parent <- child) of every joint (fixed ones at zero)."""
        return [(j.parent, j.child, j.transform(positions.get(j.name, 0.0)))
                for j in self.joints]

    def link_poses_world(self, root_pose_world: Transform,
                         positions: Dict[str, float]) -> Dict[str, Transform]:
        """Return world <- link of every link, given world <- root and the joint positions."""
        poses = {root: root_pose_world for root in self.roots}
        for parent, child, tf in self.joint_transforms(positions):
            poses[child] = poses[parent] @ tf
        return poses
