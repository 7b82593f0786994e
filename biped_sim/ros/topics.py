"""Single source of truth for the graph's topic and service names.

The names are written as they appear in the root namespace (what bags, reports and
``ros2 topic echo`` see there); the nodes use them relative (`in_namespace`), so that
``-r __ns:=/robot1`` moves a whole graph, except the global names (`GLOBAL_NAMES`).
"""

CLOCK = '/clock'
JOINT_STATES = '/joint_states'
FOOT_WRENCH = {'left': '/left_foot/wrench', 'right': '/right_foot/wrench'}
IMU = '/imu'
GROUND_TRUTH_ODOM = '/ground_truth/odom'
JOINT_TORQUE_CMD = '/joint_torque_cmd'
DIAGNOSTICS = '/diagnostics'
SIM_RESET = '/biped_sim/reset'
EPISODE_START = '/biped_sim/episode_start'
#: geometry_msgs/WrenchStamped: a push on the link `header.frame_id`, from `header.stamp`.
PUSH = '/biped_sim/push'
#: tf2_msgs/TFMessage: the robot's frames (where tf2_msgs is installed).
TF = '/tf'
TF_STATIC = '/tf_static'
#: std_msgs/String, transient local: the URDF the simulator runs (for RViz and the like).
ROBOT_DESCRIPTION = '/robot_description'

TRACKING_TORQUE = '/tracking/torque'
TRACKING_REFERENCE = '/tracking/reference'
TRACKING_SUPPORT = '/tracking/support'
ZMP_NOMINAL = '/zmp/nominal'
GARIC_TORQUE = '/garic/torque'
#: Vector3Stamped: x = external reinforcement R, y = internal reinforcement r_hat, z = value v.
GARIC_REINFORCEMENT = '/garic/reinforcement'
#: Vector3Stamped: x, y = the applied ground-moment command [N m].
GARIC_MOMENT = '/garic/moment'
#: Vector3Stamped: x, y = the deviation of the ground moment about the nominal ZMP [N m].
GARIC_DELTA_M = '/garic/delta_m'
ZMP = '/zmp'
ZMP_STANCE = '/zmp/stance'

#: The latched topics (transient local, depth 1).
LATCHED = frozenset({EPISODE_START, ROBOT_DESCRIPTION, TRACKING_SUPPORT, TF_STATIC})

#: Names that stay global in any namespace: /diagnostics collects every node's status.
GLOBAL_NAMES = frozenset({DIAGNOSTICS})
# (/tf and /tf_static are namespaced too, as robot_state_publisher's are under a namespace.)


def in_namespace(name: str) -> str:
    """Return the name a node creates an endpoint with: relative, unless it is global."""
    return name if name in GLOBAL_NAMES or not name.startswith('/') else name[1:]


#: Frame ids used in headers.
WORLD_FRAME = 'world'
IMU_FRAME = 'trunk'

#: Every topic the graph publishes, with its ROS type (the bag recorder's default list).
GRAPH_TOPIC_TYPES = {
    CLOCK: 'rosgraph_msgs/msg/Clock',
    JOINT_STATES: 'sensor_msgs/msg/JointState',
    FOOT_WRENCH['left']: 'geometry_msgs/msg/WrenchStamped',
    FOOT_WRENCH['right']: 'geometry_msgs/msg/WrenchStamped',
    IMU: 'sensor_msgs/msg/Imu',
    GROUND_TRUTH_ODOM: 'nav_msgs/msg/Odometry',
    JOINT_TORQUE_CMD: 'sensor_msgs/msg/JointState',
    PUSH: 'geometry_msgs/msg/WrenchStamped',
    DIAGNOSTICS: 'diagnostic_msgs/msg/DiagnosticArray',
    EPISODE_START: 'builtin_interfaces/msg/Time',
    ROBOT_DESCRIPTION: 'std_msgs/msg/String',
    TRACKING_TORQUE: 'sensor_msgs/msg/JointState',
    TRACKING_REFERENCE: 'sensor_msgs/msg/JointState',
    TRACKING_SUPPORT: 'std_msgs/msg/String',
    ZMP_NOMINAL: 'geometry_msgs/msg/PointStamped',
    ZMP: 'geometry_msgs/msg/PointStamped',
    ZMP_STANCE: 'geometry_msgs/msg/PointStamped',
    GARIC_TORQUE: 'sensor_msgs/msg/JointState',
    GARIC_REINFORCEMENT: 'geometry_msgs/msg/Vector3Stamped',
    GARIC_MOMENT: 'geometry_msgs/msg/Vector3Stamped',
    GARIC_DELTA_M: 'geometry_msgs/msg/Vector3Stamped',
}
