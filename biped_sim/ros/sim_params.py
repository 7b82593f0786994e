"""Parameters of the simulator node (the biped_sim keys of config/biped.yaml).

The parameter table, and the pure functions that turn validated values into the physics
configuration, the scenario and the initial state.
"""

import copy
from typing import Optional, Tuple

from biped_sim.model.description import NUM_JOINTS, standing_pose
from biped_sim.physics.initial_state import SimScenario
from biped_sim.physics.plant import InitialState, standing_initial_state
from biped_sim.physics.sim_config import SimConfig
from biped_sim.ros.param_specs import ParameterError, ParamSpec, SHARED_PARAMS
import numpy as np

#: The simulator's control period; garic_compensator declares the same spec (its dM/dt).
CONTROL_PERIOD_PARAM = ParamSpec(
    'control_period_s', 0.002, 'float',
    'Sim time between published states; a multiple of physics_dt_s [s].', 1e-4, 0.1)

SIM_PARAMS: Tuple[ParamSpec, ...] = SHARED_PARAMS + (
    ParamSpec('physics_dt_s', 0.001, 'float', 'Physics time step [s].', 1e-4, 0.01),
    CONTROL_PERIOD_PARAM,
    ParamSpec('command_timeout_s', 0.5, 'float',
              'lockstep: wall time after which an overdue command is reported and the state '
              'sent again; sim time waits for the command however long it takes [s].',
              1e-3, 60.0),
    ParamSpec('realtime_hold_s', 0.05, 'float',
              'realtime: sim time the latest command is applied for (zero-order hold) before '
              'the safe fallback takes over; older commands are refused [s].', 1e-3, 10.0),
    ParamSpec('hold_until_first_command', True, 'bool',
              'Republish the initial state, without stepping, until a first command arrives '
              '(so a sim started before its controllers does not fall); both steppings.'),
    ParamSpec('fallback', 'hold', 'str',
              'realtime: the safe fallback when no valid command is due: hold (a stiff joint '
              'servo to the pose measured when the fallback began, gravity included) or damp '
              '(each joint braked towards zero velocity).', choices=('hold', 'damp')),
    ParamSpec('fallback_effort_fraction', 0.3, 'float',
              "Safe fallback: at most this fraction of each joint's effort limit.", 0.0, 1.0),
    ParamSpec('solver_iterations', 50, 'int',
              "Iterations of Bullet's constraint solver per physics step (Bullet's default: "
              '50; stiff position servos need more).', 1, 5000),
    ParamSpec('sole_stiffness_n_m', 0.0, 'float',
              "Stiffness of each sole contact point (0: rigid contact, Bullet's default) [N/m].",
              0.0, 1e9),
    ParamSpec('sole_damping_n_s_m', 0.0, 'float',
              'Damping of each sole contact point, with a stiffness [N s/m].', 0.0, 1e8),
    ParamSpec('friction', 1.0, 'float', 'Coulomb friction coefficient of feet and ground.',
              0.0, 5.0),
    ParamSpec('fall_height_m', 0.55, 'float',
              'Fallen when the pelvis is closer than this to the ground plane [m].', 0.0, 2.0),
    ParamSpec('fall_tilt_deg', 45.0, 'float',
              'Fallen when the trunk tilts further than this from the ground normal [deg].',
              0.0, 180.0),
    ParamSpec('initial_state', 'scenario', 'str',
              'scenario: the nominal state where the scenario starts (with its deviations); '
              'standing: the standing pose; custom: the initial_* parameters below.',
              choices=('scenario', 'standing', 'custom')),
    ParamSpec('initial_joint_positions_rad', standing_pose().tolist(), 'float_list',
              'custom: initial joint positions in joint_names order (default: the standing '
              'pose on flat ground) [rad].', length=(NUM_JOINTS,)),
    ParamSpec('initial_joint_velocities_rad_s', [0.0] * NUM_JOINTS, 'float_list',
              'custom: initial joint velocities in joint_names order [rad/s].',
              length=(NUM_JOINTS,)),
    ParamSpec('initial_base_twist', [0.0] * 6, 'float_list',
              'custom: initial base twist in world, vx vy vz wx wy wz [m/s, rad/s].',
              length=(6,)),
    ParamSpec('initial_anchor', 'mid', 'str',
              'Which sole lies flat on the slope at initial_anchor_xy_m (mid: the midpoint '
              'of both soles).', choices=('mid', 'left', 'right')),
    ParamSpec('initial_anchor_xy_m', [0.0, 0.0], 'float_list',
              'Anchor position in ground-plane coordinates [m].', length=(2,)),
    ParamSpec('push_duration_s', 0.1, 'float',
              'How long a push on /biped_sim/push lasts [s of sim time].', 0.002, 10.0),
    ParamSpec('diagnostics_period_s', 1.0, 'float', 'Wall time between /diagnostics [s].',
              0.05, 60.0),
    ParamSpec('tf_period_s', 0.02, 'float',
              "Sim time between /tf messages of the robot's frames (0: none; needs tf2_msgs) "
              '[s].', 0.0, 10.0),
    ParamSpec('gui', False, 'bool', 'Open the PyBullet window (needs a display).'),
)


def config_from_params(p: dict) -> SimConfig:
    """Build the physics configuration from validated parameters.

    Raises:
        ParameterError: if the control period is not a whole number of physics steps.
    """
    ratio = p['control_period_s'] / p['physics_dt_s']
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise ParameterError(
            f"parameter 'control_period_s' = {p['control_period_s']} is not allowed: expected a "
            f"whole multiple of physics_dt_s = {p['physics_dt_s']}")
    return SimConfig(
        physics_dt_s=p['physics_dt_s'], control_period_s=p['control_period_s'],
        slope_sagittal_deg=p['slope_sagittal_deg'], slope_frontal_deg=p['slope_frontal_deg'],
        friction=p['friction'], fall_height_m=p['fall_height_m'], fall_tilt_deg=p['fall_tilt_deg'],
        solver_iterations=p['solver_iterations'], sole_stiffness_n_m=p['sole_stiffness_n_m'],
        sole_damping_n_s_m=p['sole_damping_n_s_m'])


def initial_state_from_params(p: dict, config: SimConfig,
                              scenario: Optional[SimScenario] = None) -> InitialState:
    """Build the initial state from validated parameters.

    Raises:
        ParameterError: for `initial_state` 'scenario' without a `scenario`.
    """
    if p['initial_state'] == 'scenario':
        if scenario is None:
            raise ParameterError(
                "parameter 'initial_state' = 'scenario' needs the controllers' scenarios: run "
                'the biped_sim executable (biped_control.nodes.scenario_sim_node), or choose '
                "'standing' or 'custom'")
        return copy.deepcopy(scenario.initial)
    if p['initial_state'] == 'standing':
        return standing_initial_state(config.slope_sagittal_deg)
    return InitialState(q_rad=np.array(p['initial_joint_positions_rad']),
                        qd_rad_s=np.array(p['initial_joint_velocities_rad_s']),
                        anchor=p['initial_anchor'],
                        anchor_xy_m=tuple(p['initial_anchor_xy_m']),
                        base_twist_world=np.array(p['initial_base_twist']))
