"""The main job: the paper's study end to end, headless and in-process (``biped_experiment``).

1. GARIC's weights, per compensation mode: reuse REPORT/garic_weights_MODE.npz if a previous
   run left it (said so), else train (`training.train`) on `paper_half_step` trials and keep
   the learning curve (REPORT/training_MODE/).
2. Cases tracking, and fuzzy / garic in each mode (posture, additive), on held-out seeds
   0..N-1 of `paper_half_step` on the slope with initial deviations |dq| <=
   `deviation_max_deg` (the paper's set), on the slope-only half-step (no deviation), and on
   `walk`s flat, on the slope, on 5 deg frontal and on 5 deg sagittal ground. Every run is
   recorded to a bag under REPORT/bags/.
3. Figures from the bags (REPORT/*.png: the half-step; REPORT/walk_slope/*.png: the walk),
   summary.md and summary.json.
"""

from dataclasses import asdict, dataclass, field
import json
from pathlib import Path
import shutil
import time
from typing import Callable, Dict, List, Tuple

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.study import cases as study
from biped_control.study import report
from biped_control.study import training
from biped_control.study.summary import markdown
from biped_sim.model.description import compensation_joints
from biped_sim.ros.bag import BagWriter
import numpy as np


@dataclass
class Settings:
    """What the experiment runs (defaults: the full study; `quick()`: a smoke run)."""

    train_trials: int = 20
    train_deviation_max_deg: float = 10.0
    eval_seeds: int = 20
    deviation_max_deg: float = 10.0
    slope_deg: Tuple[float, float] = (3.0, 2.0)
    walk_steps: int = 10
    retrain: bool = False

    @classmethod
    def quick(cls) -> 'Settings':
        """Return the smoke-run settings (about two minutes)."""
        return cls(train_trials=2, eval_seeds=2, walk_steps=2)


@dataclass
class Outcome:
    """What the experiment produced."""

    summary: dict
    figures: List[Path]
    bags: List[Path] = field(default_factory=list)


def aggregate(results: List[study.TrialResult]) -> dict:
    """Return mean RMS (trials with samples), max error, falls and trial count of one case."""
    rms = np.array([r.rms_zmp_m for r in results if np.all(np.isfinite(r.rms_zmp_m))])
    maxes = [r.max_zmp_m for r in results if np.isfinite(r.max_zmp_m)]
    joints = np.array([r.rms_joint_error_rad for r in results
                       if np.all(np.isfinite(r.rms_joint_error_rad))])
    margins = [r.min_margin_m for r in results if np.isfinite(r.min_margin_m)]
    return {'rms_zmp_x_m': float(rms[:, 0].mean()) if len(rms) else None,
            'rms_zmp_y_m': float(rms[:, 1].mean()) if len(rms) else None,
            'max_zmp_m': float(max(maxes)) if maxes else None,
            'falls': sum(r.fell for r in results), 'trials': len(results),
            'ended_astray': sum(r.astray for r in results),
            'trials_with_zmp': int(len(rms)),
            'min_margin_m': float(min(margins)) if margins else None,
            'mean_min_margin_m': float(np.mean(margins)) if margins else None,
            'rms_joint_error_deg': (np.degrees(joints.mean(axis=0)).round(3).tolist()
                                    if len(joints) else None)}


#: The compensation modes of the study (`compensator.COMPENSATIONS`), the default first.
MODES = comp.COMPENSATIONS
#: The 10-step walks: name -> slope (sagittal, frontal) [deg]; None = the study's slope.
WALKS = {'flat': (0.0, 0.0), 'slope': None, 'frontal_5deg': (0.0, 5.0),
         'sagittal_5deg': (5.0, 0.0)}


def labels() -> List[Tuple[str, str, str]]:
    """Return (label, case, mode) of every run: tracking once, the compensated cases per mode."""
    return [('tracking', 'tracking', '')] + [
        (f'{case}_{mode}', case, mode) for mode in MODES for case in study.CASES[1:]]


class Experiment:
    """Runs the study into a report directory."""

    def __init__(self, out: Path, settings: Settings = Settings(), progress: Callable = print):
        """Write everything under `out` (created)."""
        self.out = Path(out)
        self.s = settings
        self.progress = progress
        self.rules = {mode: study.load_rules(compensation=mode) for mode in MODES}
        self.bags: List[Path] = []

    def weights(self, mode: str) -> Tuple[Path, str]:
        """Train, or reuse the previous run's weights of a mode; return (path, what was done)."""
        path = self.out / f'garic_weights_{mode}.npz'
        if path.is_file() and not self.s.retrain:
            return path, f'reused the weights of a previous run ({path}; --retrain to train anew)'
        rows = training.train(self.s.train_trials, path, self.out / f'training_{mode}',
                              fresh=True, deviation_max_deg=self.s.train_deviation_max_deg,
                              slope=self.s.slope_deg, progress=lambda _msg: None,
                              compensation=mode)
        return path, f'trained {len(rows)} trials into {path}'

    def run(self, label: str, case: str, mode: str, name: str, sc: scenarios.Scenario, slope,
            seed: int, weights: Dict[str, Path]) -> study.TrialResult:
        """Run one recorded trial of a case in a mode."""
        bag_path = self.out / 'bags' / f'{name}_{label}'
        if bag_path.exists():
            shutil.rmtree(bag_path)
        joints = compensation_joints(study.window_stance(sc))
        custom = {'case': label, 'run': name, 'seed': seed, 'scenario': sc.name,
                  'compensation': mode or 'none',
                  'compensation_joints': ','.join(joints), 'window_start_s': sc.window_s[0],
                  'window_end_s': sc.window_s[1], 'slope_deg': f'{slope[0]},{slope[1]}'}
        with BagWriter(bag_path, custom) as bag:
            compensator = study.make_compensator(case, self.rules.get(mode, {}), seed,
                                                 weights.get(mode), compensation=mode or
                                                 'posture')
            res = study.run(case, sc, slope, seed, compensator, bag)
        self.bags.append(bag_path)
        return res

    def execute(self) -> Outcome:
        """Run everything and write the report."""
        t0 = time.monotonic()
        self.out.mkdir(parents=True, exist_ok=True)
        weights, how = {}, {}
        for mode in MODES:
            weights[mode], how[mode] = self.weights(mode)
            self.progress(f'GARIC weights ({mode}): {how[mode]} '
                          f'({time.monotonic() - t0:.0f} s)')
        s = self.s
        cases: Dict[str, dict] = {}
        extra: Dict[str, dict] = {}
        held: Dict[str, List[study.TrialResult]] = {}
        runs = labels()
        for n, (label, case, mode) in enumerate(runs):
            held_out = []
            for seed in range(s.eval_seeds):
                sc = scenarios.build('paper_half_step', seed=seed,
                                     deviation_max_deg=s.deviation_max_deg,
                                     slope_sagittal_deg=s.slope_deg[0],
                                     slope_frontal_deg=s.slope_deg[1])
                held_out.append(self.run(label, case, mode, f'half_step_seed{seed}', sc,
                                         s.slope_deg, seed, weights))
            cases[label] = aggregate(held_out)
            held[label] = held_out
            sc = scenarios.build('paper_half_step', slope_sagittal_deg=s.slope_deg[0],
                                 slope_frontal_deg=s.slope_deg[1])
            only_slope = self.run(label, case, mode, 'half_step_no_deviation', sc, s.slope_deg,
                                  0, weights)
            extra.setdefault('half_step_no_deviation', {})[label] = aggregate([only_slope])
            for walk_name, slope in WALKS.items():
                slope = s.slope_deg if slope is None else slope
                sc = scenarios.build('walk', steps=s.walk_steps, slope_sagittal_deg=slope[0],
                                     slope_frontal_deg=slope[1])
                walk = self.run(label, case, mode, f'walk_{walk_name}', sc, slope, 0, weights)
                cases[label][f'walk_distance_{walk_name}_m'] = walk.distance_m
                extra.setdefault(f'walk_{walk_name}', {})[label] = {
                    **aggregate([walk]), 'distance_m': walk.distance_m,
                    'slope_deg': list(slope)}
            elapsed = time.monotonic() - t0
            eta = elapsed / (n + 1) * (len(runs) - n - 1)
            self.progress(f'{label}: {s.eval_seeds} held-out half-steps '
                          f'({cases[label]["falls"]} falls), the half-step without deviation '
                          f'and {len(WALKS)} walks done ({elapsed:.0f} s, about {eta:.0f} s '
                          'to go)')
        # A paired comparison: the held-out seeds on which no case fell.
        common = [k for k in range(s.eval_seeds) if not any(held[c][k].fell for c in held)]
        extra['held_out_seeds_no_case_fell'] = {
            c: {**aggregate([held[c][k] for k in common]), 'seeds': common} for c in held}
        figures = []
        for bag_name, sub, title in (('half_step_no_deviation', '', 'Half-step on the slope:'),
                                     ('walk_slope', 'walk_slope', 'Walk on the slope:')):
            series = [report.from_bag(self.out / 'bags' / f'{bag_name}_{label}')
                      for label, _, _ in runs]
            figures += report.plot(series, self.out / sub if sub else self.out, title)
        for mode in MODES:
            curve = self.out / f'training_{mode}' / 'learning_curve.png'
            if curve.is_file():
                figures.append(curve)
        summary = {'settings': {**asdict(s), 'slope_deg': list(s.slope_deg)},
                   'weights': how, 'cases': cases, 'extra': extra,
                   'elapsed_s': round(time.monotonic() - t0, 1)}
        (self.out / 'summary.json').write_text(json.dumps(summary, indent=2), encoding='utf-8')
        (self.out / 'summary.md').write_text(markdown(summary), encoding='utf-8')
        return Outcome(summary, figures, list(self.bags))
