"""The step recovery fed the simulator's true CoM velocity instead of its own estimate.

For the benchmarks only (`heldout_stepping.py`, `push_recovery.py`: `--true-com-velocity`): it
asks whether the recovery's misses come from its CoM velocity, which it reads from the
stance-foot kinematics (the base twist that keeps the stance sole at rest, the joint rates) and
which is wrong for a few periods after an impact or a sudden joint deviation. `install()`
replaces, in this process, `StepRecovery._measured_state` by one that returns the same CoM
position and the CoM velocity of the simulator's base twist (`RobotState`'s ground truth, which
no node sees), read from the trial loop's state of the period. Everything else is the
controller's own.
"""

from biped_control.dynamics import robot_model as dyn
from biped_control.gait import step_recovery
from biped_control.study import trials
import pinocchio as pin

#: What the benchmarks' printed headers add when it is on.
LABEL = ', the true CoM velocity'
_STATE = {}


def add_flag(parser) -> None:
    """Add `--true-com-velocity` to a benchmark's argparse parser."""
    parser.add_argument('--true-com-velocity', action='store_true',
                        help="the recovery reads the simulator's true CoM velocity")


def install() -> None:
    """Patch the trial loop and the recovery of this process (idempotent)."""
    if _STATE.get('installed'):
        return
    _STATE['installed'] = True
    step = trials.TrialLoop.step
    estimated = step_recovery.StepRecovery._measured_state

    def step_keeping_state(self):
        _STATE['loop'] = self
        return step(self)

    def measured_state(self, q, v, stance):
        # The loop's state of this period: `step` replaces it when it applies a deviation.
        s = _STATE['loop'].state
        rel, _ = estimated(self, q, v, stance)
        q_true = q.copy()
        q_true[3:7] = s.base_quat_world_xyzw
        v_true = dyn.generalized_velocity(s.base_quat_world_xyzw,
                                          s.base_linear_velocity_world_m_s,
                                          s.base_angular_velocity_world_rad_s, s.qd_rad_s)
        pin.centerOfMass(self.rm.model, self.data, q_true, v_true)
        return rel, self.data.vcom[0][:2].copy()

    trials.TrialLoop.step = step_keeping_state
    step_recovery.StepRecovery._measured_state = measured_state
