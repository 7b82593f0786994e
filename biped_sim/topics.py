"""Single source of truth for the graph's topic and service names."""

CLOCK = '/clock'
JOINT_STATES = '/joint_states'
FOOT_WRENCH = {'left': '/left_foot/wrench', 'right': '/right_foot/wrench'}
IMU = '/imu'
GROUND_TRUTH_ODOM = '/ground_truth/odom'
JOINT_TORQUE_CMD = '/joint_torque_cmd'
DIAGNOSTICS = '/diagnostics'
SIM_RESET = '/biped_sim/reset'

TRACKING_TORQUE = '/tracking/torque'
GARIC_TORQUE = '/garic/torque'
ZMP = '/zmp'

#: Frame ids used in headers.
WORLD_FRAME = 'world'
IMU_FRAME = 'trunk'
