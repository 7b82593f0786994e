"""/tf and /tf_static of the simulated robot, where tf2_msgs is installed.

The pure core `biped_sim.model.frames.KinematicTree` computes the transforms: world -> pelvis
out of the simulator's ground truth, every movable joint's parent -> child out of the joint
angles on /tf, the fixed joints (the soles) once on /tf_static. A ROS 2 Jazzy install has
tf2_msgs; the PyPI wheels this project's CI uses do not, and there the broadcaster says so once
and publishes nothing.
"""

from typing import List, Optional

from biped_sim.model.description import BASE_LINK, JOINT_NAMES, urdf_path
from biped_sim.model.frames import KinematicTree, Transform
from biped_sim.model.transforms import pose_matrix, quat_from_rotation
from biped_sim.physics.robot_state import RobotState
from biped_sim.ros import topics
from biped_sim.ros.messages import time_msg
from biped_sim.ros.pubsub import latched_qos, make_publisher
from rclpy.node import Node

try:
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage
except ImportError:          # not among the PyPI wheels: no /tf then (logged once)
    TFMessage = None


def transform_msg(t_ns: int, parent: str, child: str, tf: Transform):
    """Return a geometry_msgs/TransformStamped of parent <- child at `t_ns`."""
    msg = TransformStamped()
    msg.header.stamp = time_msg(t_ns)
    msg.header.frame_id, msg.child_frame_id = parent, child
    tr, rot = msg.transform.translation, msg.transform.rotation
    tr.x, tr.y, tr.z = (float(v) for v in tf[:3, 3])
    rot.x, rot.y, rot.z, rot.w = (float(v) for v in quat_from_rotation(tf[:3, :3]))
    return msg


def state_transforms(tree: KinematicTree, state: RobotState, t_ns: int) -> List:
    """Return the TransformStamped messages of /tf for a state: world -> pelvis, then the joints.

    The fixed joints are left out (they go on /tf_static, `static_transforms`).
    """
    positions = dict(zip(JOINT_NAMES, state.q_rad))
    base = pose_matrix(state.base_position_world_m, state.base_quat_world_xyzw)
    msgs = [transform_msg(t_ns, topics.WORLD_FRAME, BASE_LINK, base)]
    msgs += [transform_msg(t_ns, p, c, tf)
             for (p, c, tf), j in zip(tree.joint_transforms(positions), tree.joints)
             if j.kind != 'fixed']
    return msgs


def static_transforms(tree: KinematicTree) -> List:
    """Return the TransformStamped messages of /tf_static: the fixed joints."""
    return [transform_msg(0, j.parent, j.child, j.transform()) for j in tree.joints
            if j.kind == 'fixed']


class TfBroadcaster:
    """Publishes the robot's frames for a node (every `period_ns` of sim time)."""

    def __init__(self, node: Node, period_ns: int):
        """Read the URDF's tree and make the publishers (or log that tf2_msgs is missing)."""
        self.available = TFMessage is not None and period_ns > 0
        self.period_ns = period_ns
        self.next_ns: Optional[int] = None
        if TFMessage is None:
            node.get_logger().warning('tf2_msgs is not installed: no /tf or /tf_static (a '
                                      'ROS 2 Jazzy install has it)')
        if not self.available:
            return
        self.tree = KinematicTree(urdf_path().read_text(encoding='utf-8'))
        self.pub_tf = make_publisher(node, TFMessage, topics.TF, 100)
        self.pub_static = make_publisher(node, TFMessage, topics.TF_STATIC, latched_qos())
        self.pub_static.publish(TFMessage(transforms=static_transforms(self.tree)))

    def maybe_publish(self, state: RobotState, t_ns: int) -> None:
        """Publish /tf for this state if a period has passed since the last one."""
        if not self.available or (self.next_ns is not None and t_ns < self.next_ns):
            return
        self.next_ns = t_ns + self.period_ns
        self.pub_tf.publish(TFMessage(transforms=state_transforms(self.tree, state, t_ns)))
