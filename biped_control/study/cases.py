"""The paper's study, in-process: trials of a case, GARIC training, per-trial metrics.

Cases (issue 5): ``tracking`` (P1 alone, the paper's case i), ``fuzzy`` (P1 + the compensator
with its initial rule base, no learning: case ii-a) and ``garic`` (P1 + the trained compensator,
learning off during evaluation: case ii-b). Every trial runs the simulation core and the
controllers' cores in lockstep in this process (`trials.run_trial`), without the ROS transport.
Metrics are taken over the scenario's window (for ``paper_half_step`` the half-step after the
deviation; for ``walk`` the whole walk), up to a fall.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional, Sequence, Tuple

from biped_control.gait import scenarios
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.garic import compensator as comp
from biped_control.garic import weights as garic_weights
from biped_control.study.garic_trials import CompensatorHook, LOG_COLUMNS
from biped_control.study.recording import Recorder
from biped_control.study.trials import run_trial
from biped_control.tracking.double_support_law import DEFAULT_MIN_LOAD_N, DEFAULT_SHARE
from biped_sim.model.description import compensation_joints, config_path, JOINT_NAMES
from biped_sim.physics.push import Push
from biped_sim.ros.bag import BagWriter
import numpy as np
import yaml

CASES = ('tracking', 'fuzzy', 'garic')
#: A trial that did not fall but ends its window with a joint further than this from its
#: reference has not recovered either (the fall criteria do not see a folded swing leg).
ASTRAY_DEG = 10.0


@dataclass
class TrialResult:
    """One trial: metrics over the window and the series the figures need."""

    case: str
    seed: int
    rms_zmp_m: np.ndarray             # (2,) x, y
    max_zmp_m: float                  # max |error| over both axes
    fell_at_s: Optional[float]
    rms_joint_error_rad: np.ndarray   # (6,) the stance side's compensation joints
    distance_m: float                 # base x travelled, start to end
    t_s: np.ndarray                   # window samples
    zmp_error_m: np.ndarray           # (K, 2)
    joint_error_rad: np.ndarray       # (K, 6)
    learning: np.ndarray              # (L, len(garic_trials.LOG_COLUMNS)); empty for tracking
    compensation_joints: Tuple[str, ...]
    recorder: Recorder
    end_joint_error_rad: float = float('nan')   # largest |q0 - q| of any joint, window's end
    min_margin_m: float = float('nan')   # the ZMP's least stability margin over the window
    #: Footholds a step recovery moved (`trials.TrialLog.recovery_steps`).
    recovery_steps: Tuple[Tuple[int, float, float, float, float], ...] = ()

    @property
    def fell(self) -> bool:
        """Return whether the robot fell during the trial."""
        return self.fell_at_s is not None

    @property
    def astray(self) -> bool:
        """Return whether the trial did not fall but ended with a joint > ASTRAY_DEG off."""
        return ended_astray(self.fell_at_s, self.end_joint_error_rad)


def ended_astray(fell_at_s: Optional[float], end_joint_error_rad: float) -> bool:
    """Return whether a trial that did not fall ended with a joint > `ASTRAY_DEG` off."""
    return fell_at_s is None and bool(end_joint_error_rad > np.radians(ASTRAY_DEG))


def load_rules(path: Optional[Path] = None, compensation: str = 'posture') -> dict:
    """Return the rule-base file's content (default: the mode's, `compensator.RULES_FILES`)."""
    path = Path(path) if path else config_path(comp.RULES_FILES[compensation])
    return yaml.safe_load(path.read_text(encoding='utf-8'))


def make_compensator(case: str, rules: dict, seed: int, weights: Optional[Path] = None,
                     learning: bool = False, compensation: str = 'posture'
                     ) -> Optional[comp.ZmpCompensator]:
    """Return the compensator of a case (None for ``tracking``); ``garic`` loads `weights`."""
    if case not in CASES:
        raise ValueError(f'case must be one of {CASES}, not {case!r}')
    if case == 'tracking':
        return None
    c = comp.from_config(rules, comp.CompensatorParams(compensation=compensation), seed=seed,
                         learning=learning)
    if case == 'garic':
        if weights is None:
            raise ValueError("case 'garic' needs a weights file")
        garic_weights.load(c.garic, weights)
    return c


def window_stance(sc: scenarios.Scenario) -> str:
    """Return the stance foot whose compensation joints are reported ('left' for a walk)."""
    return sc.stance_at_perturbation() or 'left'


def run(case: str, sc: scenarios.Scenario, slope: Sequence[float], seed: int,
        compensator: Optional[comp.ZmpCompensator], bag: Optional[BagWriter] = None,
        pushes: Sequence[Push] = (), recovery: Optional[RecoveryParams] = None,
        observer: Optional[Callable] = None,
        duration_s: Optional[float] = None,
        double_support_share: str = DEFAULT_SHARE,
        double_support_min_load_n: float = DEFAULT_MIN_LOAD_N) -> TrialResult:
    """Run one trial of `sc` under a case's controllers, record it (also to `bag`), measure it.

    The trial runs to the end of the scenario's window, or for `duration_s` of sim time (the
    metrics stay the window's; `fell_at_s` is a fall's time anywhere in the run).
    `pushes` (sim time since the trial's start) act as /biped_sim/push does on the graph;
    `recovery` turns on balance recovery by stepping (the graph's `recovery: stepping`);
    `observer(sim)` is called after every period (`video.FrameGrabber`);
    `double_support_share` and `double_support_min_load_n` are the tracking law's, for P1 and
    the compensator's copy of the law alike (the shared keys both nodes read).
    """
    hook = (None if compensator is None
            else CompensatorHook.for_trial(compensator, sc.gait, recovery, double_support_share,
                                           double_support_min_load_n))
    rec = Recorder(hook, bag)
    rec.add_pushes(pushes)
    log = run_trial(sc, slope=tuple(slope), duration_s=duration_s, compensator=rec,
                    pushes=pushes, recovery=recovery, observer=observer,
                    double_support_share=double_support_share,
                    double_support_min_load_n=double_support_min_load_n)
    result = measure(case, seed, sc, rec, log.fell_at_s)
    result.recovery_steps = tuple(log.recovery_steps)
    return result


def measure(case: str, seed: int, sc: scenarios.Scenario, rec: Recorder,
            fell_at_s: Optional[float]) -> TrialResult:
    """Return the metrics of a recorded trial over the scenario's window."""
    t = np.array(rec.t_s)
    mask = (t >= sc.window_s[0] - 1e-9) & (t <= sc.window_s[1] + 1e-9)
    err = (np.array(rec.zmp_m).reshape(-1, 2) - np.array(rec.zmp_nominal_m).reshape(-1, 2))[mask]
    good = err[np.all(np.isfinite(err), axis=1)]
    stance = window_stance(sc)
    names, idx = compensation_joints(stance), comp.compensation_indices(stance)
    q_err = np.array(rec.q_error_rad).reshape(-1, len(JOINT_NAMES))[mask]
    jerr = q_err[:, idx]
    base = np.array(rec.base_m).reshape(-1, 3)
    margins = np.array(rec.margin_m)[mask] if len(rec.margin_m) else np.zeros(0)
    margins = margins[np.isfinite(margins)]
    learning = rec.hook.log if rec.hook is not None else np.zeros((0, len(LOG_COLUMNS)))
    return TrialResult(
        case, seed, np.sqrt(np.mean(good**2, axis=0)) if len(good) else np.full(2, np.nan),
        float(np.max(np.abs(good))) if len(good) else float('nan'), fell_at_s,
        np.sqrt(np.mean(jerr**2, axis=0)) if len(jerr) else np.full(6, np.nan),
        float(base[-1, 0] - base[0, 0]) if len(base) else 0.0,
        t[mask], err, jerr, learning, tuple(names), rec,
        float(np.max(np.abs(q_err[-1]))) if len(q_err) else float('nan'),
        float(np.min(margins)) if len(margins) else float('nan'))


def train_trial(compensator: comp.ZmpCompensator, sc: scenarios.Scenario,
                slope: Sequence[float], seed: int) -> TrialResult:
    """Run one training trial (learning on) and return its metrics."""
    compensator.garic.learning = compensator.garic.explore = True
    return run('garic', sc, slope, seed, compensator)
