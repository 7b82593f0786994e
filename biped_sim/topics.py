"""Single source of truth for the graph's topic and service names."""

CLOCK = '/clock'
JOINT_STATES = '/joint_states'
FOOT_WRENCH = {'left': '/left_foot/wrench', 'right': '/right_foot/wrench'}
IMU = '/imu'
GROUND_TRUTH_ODOM = '/ground_truth/odom'
JOINT_TORQUE_CMD = '/joint_torque_cmd'
DIAGNOSTICS = '/diagnostics'
SIM_RESET = '/biped_sim/reset'
EPISODE_START = '/biped_sim/episode_start'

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

#: Frame ids used in headers.
WORLD_FRAME = 'world'
IMU_FRAME = 'trunk'
