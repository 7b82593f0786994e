"""The tracking law's parameters: one set, read by tracking_controller and garic_compensator.

The posture compensation computes its holding torque with a copy of the tracking core, so both
nodes must run the same law: these keys live in the `/**` section of config/biped.yaml and
both nodes declare them.
"""

from typing import Any, Dict, Optional

from biped_control.gait.nominal import NominalGait
from biped_control.gait.step_recovery import RECOVERY_MODES, RecoveryParams
from biped_control.tracking.computed_torque import TrackingController, ZMP_FEASIBLE_METHODS
from biped_control.tracking.double_support_law import DEFAULT_MIN_LOAD_N, DEFAULT_SHARE, SHARES
from biped_control.tracking.gains import TrackingGains
from biped_sim.ros.param_specs import ParamSpec

TRACKING_LAW_PARAMS = (
    ParamSpec('natural_frequency_rad_s', 20.0, 'float',
              'Kp = wn^2, Kv = 2 zeta wn on every joint [rad/s].', 1.0, 60.0),
    ParamSpec('damping_ratio', 1.0, 'float', 'zeta of the joint error dynamics.', 0.1, 3.0),
    ParamSpec('double_support_natural_frequency_rad_s', 0.0, 'float',
              'wn while both soles carry the body (0: natural_frequency_rad_s; with the '
              'projected feedback that tolerates commands a few periods late) [rad/s].',
              0.0, 60.0),
    ParamSpec('zmp_feasible_feedback', True, 'bool',
              'Limit the feedback so that the model ZMP stays in the sole.'),
    ParamSpec('zmp_margin_m', 0.01, 'float',
              'How far inside the sole edges the model ZMP is kept [m].', 0.0, 0.05),
    ParamSpec('zmp_feasible_method', 'project', 'str',
              "How the feedback is limited: 'project' (the nearest feedback acceleration whose "
              "model ZMP is inside) or 'scale' (eq. 2's feedback scaled as a whole).",
              choices=ZMP_FEASIBLE_METHODS),
    ParamSpec('landing_clearance_m', 0.01, 'float',
              'In a planned double support, an unloaded landing sole higher than this above '
              'the loaded one keeps single support (0: always share) [m].', 0.0, 0.1),
    ParamSpec('double_support_share', DEFAULT_SHARE, 'str',
              "How double support shares the ground reaction between the feet: 'nominal' (by "
              "the nominal ZMP's place between them), 'feasible' (that share, moved only as "
              "far as both feet's CoPs need to stay on their soles, while both are loaded) or "
              "'distributed' (moved so also with a sole unloaded, never towards it unless it "
              'is still coming down, then each sole kept at double_support_min_load_n where '
              'the ZMP allows: steep frontal slopes). Both nodes must have the same.',
              choices=SHARES),
    ParamSpec('double_support_min_load_n', DEFAULT_MIN_LOAD_N, 'float',
              "With double_support_share 'distributed': the least normal force each sole "
              'keeps in double support where the ZMP allows (its nominal share, if less) [N].',
              0.0, 300.0),
    ParamSpec('recovery', 'none', 'str',
              "Balance recovery: 'stepping' moves the next footholds where the capture point "
              "goes when the stance sole cannot hold it (gait/step_recovery.py); 'none' walks "
              "the nominal's footsteps (the paper's reproduction).", choices=RECOVERY_MODES),
    ParamSpec('recovery_step_threshold_m', RecoveryParams.step_threshold_m, 'float',
              'Stepping: the least capture-point error the stance sole cannot absorb before '
              'touchdown that moves the foot [m].', 0.005, 0.2),
    ParamSpec('recovery_step_timing', RecoveryParams.adapt_timing, 'bool',
              'Stepping: also bring a touchdown forward where the moved foothold is out of '
              'reach of the legs (the clock of the nominal runs ahead, gait/plan_clock.py); '
              'false: the timing of the nominal.'),
)


def gains_from_params(p: Dict[str, Any]) -> TrackingGains:
    """Return the tracking gains of validated parameters."""
    return TrackingGains(p['natural_frequency_rad_s'], p['damping_ratio'],
                         p['double_support_natural_frequency_rad_s'] or None)


def recovery_from_params(p: Dict[str, Any]) -> Optional[RecoveryParams]:
    """Return the step recovery's parameters, or None with `recovery: none`."""
    if p['recovery'] != 'stepping':
        return None
    return RecoveryParams(step_threshold_m=p['recovery_step_threshold_m'],
                          adapt_timing=p['recovery_step_timing'])


def controller_from_params(gait: NominalGait, p: Dict[str, Any]) -> TrackingController:
    """Return the tracking core for `gait` configured by validated parameters."""
    return TrackingController(gait, gains_from_params(p),
                              p['zmp_margin_m'] if p['zmp_feasible_feedback'] else None,
                              p['landing_clearance_m'] or None, p['zmp_feasible_method'],
                              p['double_support_share'], recovery_from_params(p),
                              p['double_support_min_load_n'])
