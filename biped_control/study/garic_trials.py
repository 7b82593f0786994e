"""GARIC inside the in-process trial loop (`trials.run_trial`): the same core as the node.

`CompensatorHook` is the `compensator` of a trial: per control period it does what the
garic_compensator node does with its topics (stance from the loaded sole, ZMP error against the
nominal, tracking errors of the compensation joints) and keeps every learning signal, so that a
study can plot the internal reinforcement over the walk.
"""

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

from biped_control.gait.nominal import NominalGait
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.garic.compensator import CompensatorOutput, ZmpCompensator
from biped_control.tracking.computed_torque import TrackingController
from biped_control.tracking.double_support_law import DEFAULT_MIN_LOAD_N, DEFAULT_SHARE
from biped_sim.physics.sole_wrench import ZmpEstimate
import numpy as np

#: Columns of `CompensatorHook.log`, one row per control period with a P2.
LOG_COLUMNS = ('t_s', 'reinforcement', 'internal_reinforcement', 'value', 'moment_x_nm',
               'moment_y_nm', 'delta_m_x_nm', 'delta_m_y_nm', 'failure')


@dataclass
class CompensatorHook:
    """Adds P2 to a trial's torques; `log` rows follow `LOG_COLUMNS`."""

    compensator: ZmpCompensator
    rows: List[tuple] = field(default_factory=list)
    skipped: int = 0
    last: Optional[CompensatorOutput] = None        # the latest step's result
    #: (dq0, dq0_dot) of the latest P2 (None: it had none): what the tracking law's step
    #: recovery takes as part of its plan in the next period, as the node's P2 message carries.
    posture_offset: Optional[Tuple[np.ndarray, np.ndarray]] = None

    @classmethod
    def for_trial(cls, compensator: ZmpCompensator, gait: NominalGait,
                  recovery: Optional[RecoveryParams] = None,
                  double_support_share: str = DEFAULT_SHARE,
                  double_support_min_load_n: float = DEFAULT_MIN_LOAD_N
                  ) -> 'CompensatorHook':
        """Return a hook for a new trial of `gait` (the compensator starts a trial).

        In posture mode the compensator gets its copy of the tracking core: `run_trial`'s law
        with the default gains and limits, for the same nominal, the same `recovery` (its
        footsteps must move with the tracking law's), `double_support_share` and
        `double_support_min_load_n`.
        """
        if compensator.posture is not None:
            compensator.controller = TrackingController(
                gait, recovery=recovery, double_support_share=double_support_share,
                double_support_min_load_n=double_support_min_load_n)
        compensator.start_trial()
        return cls(compensator)

    def __call__(self, t_s: float, state, out, zmp: ZmpEstimate) -> Dict[str, float]:
        """Return P2 by joint name for this state (empty when no sole is loaded or no ZMP).

        Args:
            t_s: trial time [s] (the tracking law's clock).
            state: the simulator's state (what /joint_states, /imu and the wrenches carry).
            out: the tracking core's output for this state (P1 and the reference).
            zmp: the ZMP estimator's step for this state (what /zmp carries).
        """
        fz = {side: float(w.force_n[2]) for side, w in state.sole_wrenches.items()}
        ref = out.reference
        res = None if zmp.zmp_m is None else self.compensator.step_state(
            zmp.zmp_m[:2] - ref.zmp_nominal_m, fz, t_s, state.q_rad, state.qd_rad_s, ref.q,
            ref.qd, state.trunk_quat_world_xyzw, out.tau_nm,
            state.trunk_angular_velocity_trunk_rad_s, self.posture_offset)
        self.posture_offset = None if res is None else res.recovery_offset
        if res is None:
            self.skipped += 1
            return {}
        self.last = res
        self.rows.append((t_s, res.reinforcement, res.internal_reinforcement, res.value,
                          *res.moment_nm, *res.delta_m_nm, float(res.failure)))
        return dict(res.tau_nm)

    @property
    def log(self) -> np.ndarray:
        """Return the learning signals as a (K, len(LOG_COLUMNS)) array."""
        return np.array(self.rows, dtype=float).reshape(-1, len(LOG_COLUMNS))


def column(log: np.ndarray, name: str) -> np.ndarray:
    """Return one column of a learning log (rows as `LOG_COLUMNS`) by its name."""
    return np.asarray(log)[:, LOG_COLUMNS.index(name)]
