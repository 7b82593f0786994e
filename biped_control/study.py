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
from typing import Optional, Sequence, Tuple

from biped_control import compensator as comp
from biped_control import garic_weights, scenarios
from biped_control.garic_trials import CompensatorHook
from biped_control.trials import run_trial, TrialLog
from biped_sim.description import COMPENSATION_JOINTS, config_path, JOINT_NAMES
import numpy as np
import yaml

CASES = ('tracking', 'fuzzy', 'garic')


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

    @property
    def fell(self) -> bool:
        """Return whether the robot fell during the trial."""
        return self.fell_at_s is not None


def load_rules(path: Optional[Path] = None) -> dict:
    """Return the rule-base file's content (default: config/garic_biped.yaml)."""
    path = Path(path) if path else config_path('garic_biped.yaml')
    return yaml.safe_load(path.read_text(encoding='utf-8'))


def make_compensator(case: str, rules: dict, seed: int, weights: Optional[Path] = None,
                     learning: bool = False) -> Optional[comp.ZmpCompensator]:
    """Return the compensator of a case (None for ``tracking``); ``garic`` loads `weights`."""
    if case not in CASES:
        raise ValueError(f'case must be one of {CASES}, not {case!r}')
    if case == 'tracking':
        return None
    c = comp.from_config(rules, seed=seed, learning=learning)
    if case == 'garic':
        if weights is None:
            raise ValueError("case 'garic' needs a weights file")
        garic_weights.load(c.garic, weights)
    return c


def window_stance(sc: scenarios.Scenario) -> str:
    """Return the stance foot whose compensation joints are reported ('left' for a walk)."""
    return sc.stance_at_perturbation() or 'left'


def run(case: str, sc: scenarios.Scenario, slope: Sequence[float], seed: int,
        compensator: Optional[comp.ZmpCompensator]) -> TrialResult:
    """Run one trial of `sc` under a case's controllers and measure it."""
    hook = None
    if compensator is not None:
        compensator.start_trial()
        hook = CompensatorHook(compensator)
    log = run_trial(sc, slope=tuple(slope), extra_torque=hook)
    return measure(case, seed, sc, log, hook.log if hook else np.zeros((0, 9)))


def measure(case: str, seed: int, sc: scenarios.Scenario, log: TrialLog,
            learning: np.ndarray) -> TrialResult:
    """Return the metrics of a trial log over the scenario's window."""
    mask = log.in_window(sc.window_s)
    err = log.zmp_error_m[mask] if len(log.t_s) else np.zeros((0, 2))
    finite = np.all(np.isfinite(err), axis=1) if len(err) else np.zeros(0, bool)
    joints = COMPENSATION_JOINTS[window_stance(sc)]
    names = joints['x'] + joints['y']
    idx = [JOINT_NAMES.index(n) for n in names]
    jerr = log.joint_error_rad[mask][:, idx] if len(log.t_s) else np.zeros((0, 6))
    good = err[finite]
    rms = np.sqrt(np.mean(good**2, axis=0)) if len(good) else np.full(2, np.nan)
    return TrialResult(
        case, seed, rms, float(np.max(np.abs(good))) if len(good) else float('nan'),
        log.fell_at_s,
        np.sqrt(np.mean(jerr**2, axis=0)) if len(jerr) else np.full(6, np.nan),
        float(log.base_position_m[-1, 0] - log.base_position_m[0, 0]) if len(log.t_s) else 0.0,
        log.t_s[mask], err, jerr, learning, tuple(names))


def train_trial(compensator: comp.ZmpCompensator, sc: scenarios.Scenario,
                slope: Sequence[float], seed: int) -> TrialResult:
    """Run one training trial (learning on) and return its metrics."""
    compensator.garic.learning = compensator.garic.explore = True
    return run('garic', sc, slope, seed, compensator)
