"""The main job: the paper's study end to end, headless and in-process (``biped_experiment``).

1. GARIC's weights: reuse REPORT/garic_weights.npz if a previous run left it (said so), else
   train (`train_cli.train`) on `paper_half_step` trials and keep the learning curve.
2. Cases tracking / fuzzy / garic on held-out seeds 0..N-1 of `paper_half_step` on the slope
   with initial deviations |dq| <= `deviation_max_deg` (the paper's set), on the slope-only
   half-step (no deviation), and on a `walk` flat and on the slope. Every run is recorded to a
   bag under REPORT/bags/.
3. Figures from the bags (REPORT/*.png: the half-step; REPORT/walk_slope/*.png: the walk),
   summary.md and summary.json.
"""

from dataclasses import asdict, dataclass, field
import json
from pathlib import Path
import shutil
import time
from typing import Callable, Dict, List, Tuple

from biped_control import report, scenarios, study, train_cli
from biped_control.summary import markdown
from biped_sim.bag import BagWriter
from biped_sim.description import compensation_joints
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
        """Return the smoke-run settings (about a minute)."""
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
    return {'rms_zmp_x_m': float(rms[:, 0].mean()) if len(rms) else None,
            'rms_zmp_y_m': float(rms[:, 1].mean()) if len(rms) else None,
            'max_zmp_m': float(max(maxes)) if maxes else None,
            'falls': sum(r.fell for r in results), 'trials': len(results),
            'ended_astray': sum(r.astray for r in results),
            'trials_with_zmp': int(len(rms)),
            'rms_joint_error_deg': (np.degrees(joints.mean(axis=0)).round(3).tolist()
                                    if len(joints) else None)}


class Experiment:
    """Runs the study into a report directory."""

    def __init__(self, out: Path, settings: Settings = Settings(), progress: Callable = print):
        """Write everything under `out` (created)."""
        self.out = Path(out)
        self.s = settings
        self.progress = progress
        self.rules = study.load_rules()
        self.bags: List[Path] = []

    def weights(self) -> Tuple[Path, str]:
        """Train, or reuse the previous run's weights; return (path, what was done)."""
        path = self.out / 'garic_weights.npz'
        if path.is_file() and not self.s.retrain:
            return path, f'reused the weights of a previous run ({path}; --retrain to train anew)'
        rows = train_cli.train(self.s.train_trials, path, self.out / 'training', fresh=True,
                               deviation_max_deg=self.s.train_deviation_max_deg,
                               slope=self.s.slope_deg, progress=self.progress)
        return path, f'trained {len(rows)} trials into {path}'

    def run(self, case: str, name: str, sc: scenarios.Scenario, slope, seed: int,
            weights: Path) -> study.TrialResult:
        """Run one recorded trial of a case."""
        bag_path = self.out / 'bags' / f'{name}_{case}'
        if bag_path.exists():
            shutil.rmtree(bag_path)
        joints = compensation_joints(study.window_stance(sc))
        custom = {'case': case, 'run': name, 'seed': seed, 'scenario': sc.name,
                  'compensation_joints': ','.join(joints), 'window_start_s': sc.window_s[0],
                  'window_end_s': sc.window_s[1], 'slope_deg': f'{slope[0]},{slope[1]}'}
        with BagWriter(bag_path, custom) as bag:
            res = study.run(case, sc, slope, seed,
                            study.make_compensator(case, self.rules, seed, weights), bag)
        self.bags.append(bag_path)
        return res

    def execute(self) -> Outcome:
        """Run everything and write the report."""
        t0 = time.monotonic()
        self.out.mkdir(parents=True, exist_ok=True)
        weights, how = self.weights()
        self.progress(f'GARIC weights: {how}')
        s = self.s
        cases: Dict[str, dict] = {}
        extra: Dict[str, dict] = {}
        series: Dict[str, List[report.Series]] = {'half_step': [], 'walk_slope': []}
        held: Dict[str, List[study.TrialResult]] = {}
        for case in study.CASES:
            held_out = []
            for seed in range(s.eval_seeds):
                sc = scenarios.build('paper_half_step', seed=seed,
                                     deviation_max_deg=s.deviation_max_deg,
                                     slope_sagittal_deg=s.slope_deg[0],
                                     slope_frontal_deg=s.slope_deg[1])
                held_out.append(self.run(case, f'half_step_seed{seed}', sc, s.slope_deg,
                                         seed, weights))
                if (seed + 1) % 5 == 0 and seed + 1 < s.eval_seeds:
                    self.progress(f'{case}: {seed + 1}/{s.eval_seeds} held-out half-steps, '
                                  f'{sum(r.fell for r in held_out)} falls so far '
                                  f'({time.monotonic() - t0:.0f} s)')
            cases[case] = aggregate(held_out)
            held[case] = held_out
            self.progress(f'{case}: {s.eval_seeds} held-out half-steps, '
                          f'{cases[case]["falls"]} falls')
            sc = scenarios.build('paper_half_step', slope_sagittal_deg=s.slope_deg[0],
                                 slope_frontal_deg=s.slope_deg[1])
            only_slope = self.run(case, 'half_step_no_deviation', sc, s.slope_deg, 0, weights)
            extra.setdefault('half_step_no_deviation', {})[case] = aggregate([only_slope])
            for label, slope in (('flat', (0.0, 0.0)), ('slope', s.slope_deg)):
                sc = scenarios.build('walk', steps=s.walk_steps, slope_sagittal_deg=slope[0],
                                     slope_frontal_deg=slope[1])
                walk = self.run(case, f'walk_{label}', sc, slope, 0, weights)
                cases[case][f'walk_distance_{label}_m'] = walk.distance_m
                extra.setdefault(f'walk_{label}', {})[case] = {
                    **aggregate([walk]), 'distance_m': walk.distance_m}
            self.progress(f'{case}: half-step without deviation and walks done '
                          f'({time.monotonic() - t0:.0f} s)')
        # A paired comparison: the held-out seeds on which no case fell.
        common = [k for k in range(s.eval_seeds) if not any(held[c][k].fell for c in held)]
        extra['held_out_seeds_no_case_fell'] = {
            c: {**aggregate([held[c][k] for k in common]), 'seeds': common} for c in held}
        for name in series:
            bag_name = 'half_step_no_deviation' if name == 'half_step' else 'walk_slope'
            series[name] = [report.from_bag(self.out / 'bags' / f'{bag_name}_{c}')
                            for c in study.CASES]
        figures = report.plot(series['half_step'], self.out, 'Half-step on the slope:')
        figures += report.plot(series['walk_slope'], self.out / 'walk_slope', 'Walk on the slope:')
        curve = self.out / 'training' / 'learning_curve.png'
        if curve.is_file():
            figures.append(curve)
        summary = {'settings': {**asdict(s), 'slope_deg': list(s.slope_deg)},
                   'weights': how, 'cases': cases, 'extra': extra,
                   'elapsed_s': round(time.monotonic() - t0, 1)}
        (self.out / 'summary.json').write_text(json.dumps(summary, indent=2), encoding='utf-8')
        (self.out / 'summary.md').write_text(markdown(summary), encoding='utf-8')
        return Outcome(summary, figures, list(self.bags))
