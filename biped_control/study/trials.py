"""One trial of a scenario, closed in-process around the simulation core (no ROS, lockstep).

The loop the lockstep ROS graph runs, without the transport: each state goes through the same
steps the nodes call (ZMP estimator, tracking, compensator, mux), the sum drives the simulation
core, the simulator node's `DeviationSchedule` applies the scheduled deviation, falls end the
trial. test/test_equivalence.py holds its torques and ZMP equal, period by period, to the
graph's. Used by the study, the tests and the benchmarks.
"""

import copy
from dataclasses import dataclass, field, fields
import json
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from biped_control.dynamics.measured_zmp import zmp_xy_or_nan, ZmpEstimator
from biped_control.gait import nominal
from biped_control.gait.scenarios import Scenario
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.tracking.computed_torque import TrackingController
from biped_control.tracking.double_support_law import DEFAULT_MIN_LOAD_N, DEFAULT_SHARE
from biped_control.tracking.gains import TrackingGains
from biped_control.tracking.reference import reference_at
from biped_control.tracking.torque_mux import MuxInputError, TorqueMux
from biped_sim.model.description import JOINT_NAMES
from biped_sim.physics.plant import BipedPhysics
from biped_sim.physics.push import Push, PushSchedule
from biped_sim.physics.sim_config import SimConfig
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
    #: Footholds the step recovery moved: (step index, decision time on the nominal's clock
    #: [s], dx [m], dy [m], how much earlier its touchdown came [s]).
    recovery_steps: List[Tuple[int, float, float, float, float]] = field(default_factory=list)
    #: Periods whose base twist took its rotation from the gyro (`dynamics/base_velocity.py`).
    gyro_twists: int = 0

    def in_window(self, window) -> np.ndarray:
        """Return the mask of samples within [window[0], window[1]]."""
        return (self.t_s >= window[0] - 1e-9) & (self.t_s <= window[1] + 1e-9)


def run_trial(scenario: Scenario, slope=(0.0, 0.0), duration_s: Optional[float] = None,
              **options) -> TrialLog:
    """Run `scenario` as the lockstep graph does: ZMP, P1, P2 and their sum for every state.

    `options` are `TrialLoop`'s (gains, limits, compensator, pushes, recovery, ...).
    """
    loop = TrialLoop(scenario, slope, duration_s, **options)
    try:
        return loop.run()
    finally:
        loop.close()


class TrialLoop:
    """One trial, period by period: the loop of `run_trial`, which can be saved and resumed.

    A saved loop (`save`) resumes (`resume`) with another scenario that differs only in its
    deviation: the trials of the held-out set walk the same 2.5 s before their deviation, so
    they share it (`shared_walk_in`); a resumed trial is the fresh one, bit for bit.
    """

    def __init__(self, scenario: Scenario, slope=(0.0, 0.0), duration_s: Optional[float] = None,
                 gains: TrackingGains = TrackingGains(),
                 contact_threshold_n: float = CONTACT_THRESHOLD_N,
                 extra_torque: Optional[Callable] = None,
                 observer: Optional[Callable[[BipedPhysics], None]] = None,
                 zmp_margin_m: Optional[float] = 0.01,
                 landing_clearance_m: Optional[float] = 0.01,
                 zmp_feasible_method: str = 'project',
                 double_support_share: str = DEFAULT_SHARE,
                 compensator: Optional[Callable] = None,
                 pushes: Sequence[Push] = (),
                 recovery: Optional[RecoveryParams] = None,
                 double_support_min_load_n: float = DEFAULT_MIN_LOAD_N):
        """Build the controllers' steps and the simulation core; the robot at its start.

        Per control period the state goes through the nodes' own steps in the graph's order:
        the ZMP estimator's (`measured_zmp.ZmpEstimator`), the tracking law's (P1), the
        compensator's (`compensator(t, state, out, zmp)`, if given: P2 by joint name, as
        /garic/torque) and the mux's (`torque_mux.TorqueMux`: checks, sum, clip); the sum
        drives the simulation core. `extra_torque(t, state, out)`, if given, returns an (18,)
        torque added to P1 before the mux (a disturbance or a delay model of a study; the graph
        has none). `observer(sim)`, if given, is called after every control period (e.g. to
        render frames). `zmp_margin_m` is the tracking's ZMP-feasible feedback margin (None:
        eq. 2 as it is), `landing_clearance_m` its late-touchdown rule (None: a planned double
        support is shared), `zmp_feasible_method` how the feedback is limited ('project' or
        'scale'), `double_support_share` and `double_support_min_load_n` how double support
        shares the reaction (`tracking.double_support_law`; the compensator's copy of the
        tracking core keeps its own: `cases.run` sets both in both). `pushes` act
        on the robot as the simulator node's /biped_sim/push does (their times are sim time
        since the trial's start, as /clock's in the node's first episode). `recovery` turns on
        balance recovery by stepping (`gait.step_recovery`) in the tracking law.
        """
        self.scenario = scenario
        self.contact_threshold_n = contact_threshold_n
        self.extra_torque, self.observer, self.compensator = extra_torque, observer, compensator
        self.ctl = TrackingController(scenario.gait, gains, zmp_margin_m, landing_clearance_m,
                                      zmp_feasible_method, double_support_share, recovery,
                                      double_support_min_load_n)
        self.zmp_core = ZmpEstimator(contact_threshold_n)
        self.mux = TorqueMux()
        self.sim = BipedPhysics(SimConfig(slope_sagittal_deg=slope[0],
                                          slope_frontal_deg=slope[1]))
        try:
            self.sim.reset(scenario.initial, t_s=0.0)
            end = scenario.window_s[1] if duration_s is None else scenario.t_start_s + duration_s
            self.periods = int(round((end - scenario.t_start_s)
                                     / self.sim.config.control_period_s))
            self.k = 0
            self.t_log: List[float] = []
            self.zmp_log: List[np.ndarray] = []
            self.q_log: List[np.ndarray] = []
            self.base_log: List[np.ndarray] = []
            self.fell_at_s: Optional[float] = None
            self.deviation = DeviationSchedule(scenario.for_simulator())
            self.push_schedule = PushSchedule(pushes)
            self.state = self.sim.state()
            self.zmp = self.zmp_core.estimate_state(self.state)
        except BaseException:
            self.sim.close()
            raise

    @property
    def done(self) -> bool:
        """Return True once the robot fell or the trial's periods are stepped."""
        return self.fell_at_s is not None or self.k >= self.periods

    @property
    def deviation_due(self) -> bool:
        """Return True when the next period starts by applying the scheduled deviation."""
        return self.deviation.is_due(self.sim.t_s)

    def step(self) -> None:
        """Run one control period (as the lockstep graph does for one state)."""
        sc, sim, k = self.scenario, self.sim, self.k
        # The nodes' clock: integer nanoseconds since the episode's start (the sum of the
        # simulator's float steps drifts from it in the last bits, which the step recovery's
        # filters and thresholds would see).
        t = sc.t_start_s + (k * sim.config.control_period_ns) * 1e-9
        if self.deviation.apply_if_due(sim, sim.t_s) is not None:
            self.state = sim.state()
            self.zmp = self.zmp_core.estimate_state(self.state)
        s = self.state
        contact = {side: w.force_n[2] > self.contact_threshold_n
                   for side, w in s.sole_wrenches.items()}
        out = self.ctl.torque(
            t, s.q_rad, s.qd_rad_s, s.trunk_quat_world_xyzw, contact,
            trunk_angular_velocity_trunk_rad_s=s.trunk_angular_velocity_trunk_rad_s,
            # The posture offsets of the previous period's P2, as /garic/torque carries them
            # to the tracking node.
            recovery_offset=getattr(self.compensator, 'posture_offset', None))
        p1 = out.tau_nm if self.extra_torque is None else out.tau_nm + self.extra_torque(t, s, out)
        if self.compensator is not None:
            p2 = self.compensator(t, s, out, self.zmp)
            try:
                self.mux.add_p2(k, list(p2), list(p2.values()))
            except MuxInputError:
                pass         # refused and counted, as the mux node does: P1 alone
        self.t_log.append(t)
        self.q_log.append(out.reference.q - s.q_rad)
        sim.set_external_wrenches(self.push_schedule.wrenches_at(k * sim.config.control_period_ns))
        sim.step(self.mux.combine(k, JOINT_NAMES, p1))
        if self.observer is not None:
            self.observer(sim)
        self.state = s = sim.state()
        self.zmp = self.zmp_core.estimate_state(s)
        t_next = t + sim.config.control_period_s
        if self.ctl.recovery is not None:
            t_next = self.ctl.recovery.nominal_time(t_next)     # ahead once a step came early
        self.zmp_log.append(zmp_xy_or_nan(self.zmp) - reference_at(sc.gait, t_next).zmp_nominal_m)
        self.base_log.append(s.base_position_world_m)
        self.k += 1
        if s.fallen:
            self.fell_at_s = sc.t_start_s + sim.t_s

    def run(self) -> TrialLog:
        """Step to the trial's end (or a fall); return its log."""
        while not self.done:
            self.step()
        return self.log()

    def log(self) -> TrialLog:
        """Return what the trial logged so far."""
        recovery = self.ctl.recovery
        moved = [] if recovery is None else [
            (a.step, float(self.scenario.gait.t[a.k0]), float(a.du_m[0]), float(a.du_m[1]),
             0.0 if a.warp is None else float(a.warp.lead_s))
            for a in recovery.adjustments]
        return TrialLog(np.array(self.t_log), np.array(self.zmp_log), np.array(self.q_log),
                        np.array(self.base_log), self.fell_at_s, self.ctl.feedback_scaled,
                        dict(self.mux.counters), moved, self.ctl.gyro_twists)

    def save(self) -> 'SavedTrial':
        """Return this trial as it stands, to resume from (the simulation core stays shared).

        Everything but the simulation core is deep-copied, the compensator, `observer` and
        `extra_torque` included: a resumed trial calls copies of them, so an observer that
        collects (frames, say) collects into its copy (`resumed.observer`).
        """
        return SavedTrial(self.sim, self.sim.save(), copy.deepcopy(
            {k: v for k, v in vars(self).items() if k != 'sim'}, self._shared_memo()))

    @classmethod
    def resume(cls, saved: 'SavedTrial', scenario: Scenario) -> 'TrialLoop':
        """Return the saved trial continued as a trial of `scenario` (its deviation pending).

        `scenario` must be the saved one's but for its deviation, and the deviation not yet
        applied (or the saved trial over before it: a fall in the walk-in is every trial's).
        The simulation core is put back to the saved state: the loops resumed from one
        `SavedTrial` run one after the other, not side by side, and only the `TrialLoop` that
        was saved closes it.
        """
        own = saved.own
        over = own['fell_at_s'] is not None or own['k'] >= own['periods']
        if not (own['deviation'].pending or over):
            raise ValueError('a trial resumes only from before its deviation')
        sc = own['scenario']
        if (scenario.t_start_s, scenario.window_s, scenario.perturb_at_s) != (
                sc.t_start_s, sc.window_s, sc.perturb_at_s) or not same_gait(
                scenario.gait, sc.gait) or not same_start(scenario.initial, sc.initial):
            raise ValueError('a saved trial resumes only with the same scenario but for the '
                             'deviation')
        loop = cls.__new__(cls)
        vars(loop).update(copy.deepcopy(own, loop._shared_memo(own)))
        loop.scenario = scenario
        loop.deviation = DeviationSchedule(scenario.for_simulator())
        loop.sim = saved.sim
        loop.sim.restore(saved.physics)
        return loop

    def _shared_memo(self, own: Optional[dict] = None) -> dict:
        """Return a deepcopy memo that shares the (read-only) nominal gait, not a copy of it."""
        gait = (own or vars(self))['scenario'].gait
        return {id(gait): gait}

    def close(self) -> None:
        """Close the simulation core."""
        self.sim.close()


def same_gait(a, b) -> bool:
    """Return True if two nominal gaits are the same samples (the same object or equal)."""
    def plain(params):                   # a generated gait's tuples are a loaded one's lists
        return json.dumps(params or {}, sort_keys=True, default=float)
    return a is b or (plain(a.params) == plain(b.params) and all(
        np.array_equal(getattr(a, k), getattr(b, k)) for k in nominal.FIELDS))


def same_start(a, b) -> bool:
    """Return True if two initial states (`InitialState`) are equal, field by field."""
    return all(np.array_equal(getattr(a, f.name), getattr(b, f.name)) for f in fields(a))


@dataclass
class SavedTrial:
    """A `TrialLoop` saved: its simulation core and that core's state, and the rest copied."""

    sim: BipedPhysics
    physics: object
    own: dict
