"""One trial of a scenario, closed in-process around the simulation core (no ROS, lockstep).

The loop the lockstep ROS graph runs, without the transport: each state goes through the same
steps the nodes call (ZMP estimator, tracking, compensator, mux), the sum drives the simulation
core, the simulator node's `DeviationSchedule` applies the scheduled deviation, falls end the
trial. test/test_equivalence.py holds its torques and ZMP equal, period by period, to the
graph's. Used by the study, the tests and the benchmarks.
"""

from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from biped_control.dynamics.measured_zmp import zmp_xy_or_nan, ZmpEstimator
from biped_control.gait.scenarios import Scenario
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.tracking.computed_torque import reference_at, TrackingController, TrackingGains
from biped_control.tracking.torque_mux import MuxInputError, TorqueMux
from biped_sim.model.description import JOINT_NAMES
from biped_sim.physics.plant import BipedPhysics, SimConfig
from biped_sim.physics.push import Push, PushSchedule
from biped_sim.physics.sole_wrench import CONTACT_THRESHOLD_N
from biped_sim.stepping.deviation import DeviationSchedule
import numpy as np


@dataclass
class TrialLog:
    """Per control period: nominal time, ZMP error (x, y) [m], max joint error [rad], etc."""

    t_s: np.ndarray
    #: (K, 2) against the gait's nominal (`cases.run` records the nominal the tracking law
    #: used, a step recovery's shifted one included).
    zmp_error_m: np.ndarray
    joint_error_rad: np.ndarray       # (K, 18) q0 - q
    base_position_m: np.ndarray       # (K, 3)
    fell_at_s: Optional[float]
    feedback_scaled: int = 0          # periods where the ZMP-feasible feedback scaled P1's PD
    mux_counters: Dict[str, int] = field(default_factory=dict)    # the mux's, as on /diagnostics
    #: Footholds the step recovery moved: (step index, decision time [s], dx [m], dy [m]).
    recovery_steps: List[Tuple[int, float, float, float]] = field(default_factory=list)

    def in_window(self, window) -> np.ndarray:
        """Return the mask of samples within [window[0], window[1]]."""
        return (self.t_s >= window[0] - 1e-9) & (self.t_s <= window[1] + 1e-9)


def run_trial(scenario: Scenario, slope=(0.0, 0.0), duration_s: Optional[float] = None,
              gains: TrackingGains = TrackingGains(),
              contact_threshold_n: float = CONTACT_THRESHOLD_N,
              extra_torque: Optional[Callable] = None,
              observer: Optional[Callable[[BipedPhysics], None]] = None,
              zmp_margin_m: Optional[float] = 0.01,
              landing_clearance_m: Optional[float] = 0.01,
              zmp_feasible_method: str = 'project',
              double_support_share: str = 'feasible',
              compensator: Optional[Callable] = None,
              pushes: Sequence[Push] = (),
              recovery: Optional[RecoveryParams] = None) -> TrialLog:
    """Run `scenario` as the lockstep graph does: ZMP, P1, P2 and their sum for every state.

    Per control period the state goes through the nodes' own steps in the graph's order: the
    ZMP estimator's (`measured_zmp.ZmpEstimator`), the tracking law's (P1), the compensator's
    (`compensator(t, state, out, zmp)`, if given: P2 by joint name, as /garic/torque) and the
    mux's (`torque_mux.TorqueMux`: checks, sum, clip); the sum drives the simulation core.
    `extra_torque(t, state, out)`, if given, returns an (18,) torque added to P1 before the mux
    (a disturbance or a delay model of a study; the graph has none). `observer(sim)`, if given,
    is called after every control period (e.g. to render frames).
    `zmp_margin_m` is the tracking's ZMP-feasible feedback margin (None: eq. 2 as it is),
    `landing_clearance_m` its late-touchdown rule (None: a planned double support is shared),
    `zmp_feasible_method` how the feedback is limited ('project' or 'scale'),
    `double_support_share` how double support shares the reaction ('feasible' or 'nominal'; the
    compensator's copy of the tracking core uses the defaults). `pushes` act on the robot as
    the simulator node's /biped_sim/push does (their times are sim time since the trial's
    start, as /clock's in the node's first episode). `recovery` turns on balance recovery by
    stepping (`gait.step_recovery`) in the tracking law.
    """
    ctl = TrackingController(scenario.gait, gains, zmp_margin_m, landing_clearance_m,
                             zmp_feasible_method, double_support_share, recovery)
    zmp_core = ZmpEstimator(contact_threshold_n)
    mux = TorqueMux()
    sim = BipedPhysics(SimConfig(slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1]))
    try:
        sim.reset(scenario.initial, t_s=0.0)
        end = scenario.window_s[1] if duration_s is None else scenario.t_start_s + duration_s
        periods = int(round((end - scenario.t_start_s) / sim.config.control_period_s))
        t_log, zmp_log, q_log, base_log, fell = [], [], [], [], None
        deviation = DeviationSchedule(scenario.for_simulator())
        push_schedule = PushSchedule(pushes)
        period_ns = sim.config.control_period_ns
        s = sim.state()
        zmp = zmp_core.estimate_state(s)
        for k in range(periods):
            t = scenario.t_start_s + sim.t_s
            if deviation.apply_if_due(sim, sim.t_s) is not None:
                s = sim.state()
                zmp = zmp_core.estimate_state(s)
            contact = {side: w.force_n[2] > contact_threshold_n
                       for side, w in s.sole_wrenches.items()}
            out = ctl.torque(t, s.q_rad, s.qd_rad_s, s.trunk_quat_world_xyzw, contact)
            p1 = out.tau_nm if extra_torque is None else out.tau_nm + extra_torque(t, s, out)
            if compensator is not None:
                p2 = compensator(t, s, out, zmp)
                try:
                    mux.add_p2(k, list(p2), list(p2.values()))
                except MuxInputError:
                    pass         # refused and counted, as the mux node does: P1 alone
            t_log.append(t)
            q_log.append(out.reference.q - s.q_rad)
            sim.set_external_wrenches(push_schedule.wrenches_at(k * period_ns))
            sim.step(mux.combine(k, JOINT_NAMES, p1))
            if observer is not None:
                observer(sim)
            s = sim.state()
            zmp = zmp_core.estimate_state(s)
            zmp_log.append(zmp_xy_or_nan(zmp)
                           - reference_at(scenario.gait, t + sim.config.control_period_s
                                          ).zmp_nominal_m)
            base_log.append(s.base_position_world_m)
            if s.fallen:
                fell = scenario.t_start_s + sim.t_s
                break
        moved = [] if ctl.recovery is None else [
            (a.step, float(scenario.gait.t[a.k0]), float(a.du_m[0]), float(a.du_m[1]))
            for a in ctl.recovery.adjustments]
        return TrialLog(np.array(t_log), np.array(zmp_log), np.array(q_log),
                        np.array(base_log), fell, ctl.feedback_scaled, dict(mux.counters),
                        moved)
    finally:
        sim.close()
