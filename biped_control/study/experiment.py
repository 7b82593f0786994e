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
import time
from typing import Callable, Dict, List, Optional, Tuple

from biped_control.garic import compensator as comp
from biped_control.study import cases as study
from biped_control.study import parallel
from biped_control.study import report
from biped_control.study.jobs import run_job, share_walk_ins, SharedWalkInJob, TrainJob, TrialJob
from biped_control.study.summary import markdown
from biped_sim.runtime import cpu_kernels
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


#: The walk the GIF shows: (case label, walk).
VIDEO_OF = ('fuzzy_posture', 'slope')


def labels() -> List[Tuple[str, str, str]]:
    """Return (label, case, mode) of every run: tracking once, the compensated cases per mode."""
    return [('tracking', 'tracking', '')] + [
        (f'{case}_{mode}', case, mode) for mode in MODES for case in study.CASES[1:]]


class Experiment:
    """Runs the study into a report directory."""

    def __init__(self, out: Path, settings: Settings = Settings(), progress: Callable = print,
                 workers: int = 1, video: Optional[Path] = None, executor=None):
        """Write everything under `out` (created), with `workers` processes.

        `video`, if given, is where the GIF of the slope walk goes (`VIDEO_OF`'s walk, rendered
        as it runs).
        `executor`, if given, runs the jobs instead of a pool of `workers`: anything with an
        order-keeping `map(fn, jobs)` (a `concurrent.futures` executor, a multiprocessing or
        cluster pool) whose processes see the same `out`.
        """
        self.out = Path(out)
        self.s = settings
        self.progress = progress
        self.workers = parallel.check_workers(workers)
        self.video = video
        self.executor = executor
        self.bags: List[Path] = []

    def _ran_on(self):
        """Return the number of worker processes, or the name of the pool given."""
        if self.executor is None:
            return self.workers
        return getattr(self.executor, 'name', type(self.executor).__name__)

    def weights(self, mode: str) -> Tuple[Path, str]:
        """Train, or reuse the previous run's weights of a mode; return (path, what was done)."""
        return TrainJob(self.out, self.s, mode).run()

    def jobs(self, label: str, case: str, mode: str, weights: Dict[str, Path]) -> List[object]:
        """Return a case's jobs: the held-out and the slope-only half-steps, the walks.

        The half-steps share their walk-in (`SharedWalkInJob`).
        """
        s = self.s
        slope = tuple(s.slope_deg)
        on_slope = {'slope_sagittal_deg': slope[0], 'slope_frontal_deg': slope[1]}
        w = weights.get(mode)
        half_steps = [TrialJob(self.out, label, case, mode, f'half_step_seed{seed}',
                               'paper_half_step', {'seed': seed,
                                                   'deviation_max_deg': s.deviation_max_deg,
                                                   **on_slope}, slope, seed, w)
                      for seed in range(s.eval_seeds)]
        half_steps.append(TrialJob(self.out, label, case, mode, 'half_step_no_deviation',
                                   'paper_half_step', on_slope, slope, 0, w))
        jobs: List[object] = list(share_walk_ins(half_steps))
        for walk_name, walk_slope in WALKS.items():
            walk_slope = slope if walk_slope is None else tuple(walk_slope)
            video = self.video if (label, walk_name) == VIDEO_OF else None
            jobs.append(TrialJob(self.out, label, case, mode, f'walk_{walk_name}', 'walk',
                                 {'steps': s.walk_steps, 'slope_sagittal_deg': walk_slope[0],
                                  'slope_frontal_deg': walk_slope[1]}, walk_slope, 0, w, video))
        return jobs

    def execute(self) -> Outcome:
        """Run everything and write the report."""
        t0 = time.monotonic()
        self.out.mkdir(parents=True, exist_ok=True)
        s = self.s
        weights, how = {}, {}
        trained = parallel.map_ordered(run_job, [TrainJob(self.out, s, m) for m in MODES],
                                       self.workers, self.executor)
        for mode, (weights[mode], how[mode]) in zip(MODES, trained):
            self.progress(f'GARIC weights ({mode}): {how[mode]} '
                          f'({time.monotonic() - t0:.0f} s)')
        runs = labels()
        per_label = [self.jobs(label, case, mode, weights) for label, case, mode in runs]
        jobs = [j for js in per_label for j in js]
        if self.video is not None and not any(getattr(j, 'video', None) for j in jobs):
            raise ValueError(f'no walk {VIDEO_OF} to render the video from')
        results = parallel.map_ordered(run_job, jobs, self.workers, self.executor)
        cases: Dict[str, dict] = {}
        extra: Dict[str, dict] = {}
        held: Dict[str, List[study.TrialResult]] = {}
        t_eval = time.monotonic()
        for n, ((label, _, _), label_jobs) in enumerate(zip(runs, per_label)):
            trials, res = [], []
            for job in label_jobs:
                done = next(results)
                shared = isinstance(job, SharedWalkInJob)
                trials += job.trials if shared else [job]
                res += done if shared else [done]
            self.bags += [t.bag for t in trials]
            held[label] = res[:s.eval_seeds]
            cases[label] = aggregate(held[label])
            extra.setdefault('half_step_no_deviation', {})[label] = aggregate(
                [res[s.eval_seeds]])
            for job, walk in zip(trials[s.eval_seeds + 1:], res[s.eval_seeds + 1:]):
                walk_name = job.name[len('walk_'):]
                cases[label][f'walk_distance_{walk_name}_m'] = walk.distance_m
                extra.setdefault(job.name, {})[label] = {
                    **aggregate([walk]), 'distance_m': walk.distance_m,
                    'slope_deg': list(job.slope)}
            elapsed = time.monotonic() - t0
            eta = (time.monotonic() - t_eval) / (n + 1) * (len(runs) - n - 1)
            self.progress(f'{label}: {s.eval_seeds} held-out half-steps '
                          f'({cases[label]["falls"]} falls), the half-step without deviation '
                          f'and {len(WALKS)} walks done ({elapsed:.0f} s, about {eta:.0f} s '
                          'to go)')
        if self.video is not None:
            self.progress(f'video: {self.video}')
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
                   'elapsed_s': round(time.monotonic() - t0, 1), 'workers': self._ran_on(),
                   'machine': cpu_kernels.provenance()}
        (self.out / 'summary.json').write_text(json.dumps(summary, indent=2), encoding='utf-8')
        (self.out / 'summary.md').write_text(markdown(summary), encoding='utf-8')
        return Outcome(summary, figures, list(self.bags))
