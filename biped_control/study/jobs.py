"""The main job's units of work, as a worker process gets them (picklable, `run_job`).

A `TrialJob` is one recorded trial; a `SharedWalkInJob` runs trials that differ only in their
deviation from one walk-in (`shared_walk_in.run_seeds`); a `TrainJob` trains one compensation
mode. Any pool with an order-keeping `map` runs them (`parallel.map_ordered`).
"""

from contextlib import ExitStack
from dataclasses import dataclass, replace
from pathlib import Path
import shutil
from typing import Dict, List, Optional, Tuple

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.study import cases as study
from biped_control.study import training
from biped_control.study.shared_walk_in import run_seeds
from biped_sim.model.description import compensation_joints
from biped_sim.physics.sim_config import SimConfig
from biped_sim.ros.bag import BagWriter

#: The seed of every evaluated compensator (`TrialJob.compensator`).
EVAL_COMPENSATOR_SEED = 0


@dataclass
class TrialJob:
    """One recorded trial of the experiment, as a worker process gets it (picklable)."""

    out: Path
    label: str
    case: str
    mode: str
    name: str
    scenario: str
    build: Dict[str, float]           # `scenarios.build` keywords besides the name
    slope: Tuple[float, float]
    seed: int
    weights: Optional[Path]
    #: Where this trial's GIF goes, if it is the one the main job renders (`video.FrameGrabber`).
    video: Optional[Path] = None

    @property
    def bag(self) -> Path:
        """Return where the trial's bag goes."""
        return self.out / 'bags' / f'{self.name}_{self.label}'

    def scenario_and_metadata(self) -> Tuple[scenarios.Scenario, Dict[str, object]]:
        """Return the trial's scenario and its bag's metadata (the old bag removed)."""
        sc = scenarios.build(self.scenario, **self.build)
        if self.bag.exists():
            shutil.rmtree(self.bag)
        joints = compensation_joints(study.window_stance(sc))
        return sc, {'case': self.label, 'run': self.name, 'seed': self.seed,
                    'scenario': sc.name, 'compensation': self.mode or 'none',
                    'compensation_joints': ','.join(joints), 'window_start_s': sc.window_s[0],
                    'window_end_s': sc.window_s[1],
                    'slope_deg': f'{self.slope[0]},{self.slope[1]}'}

    def compensator(self) -> Optional[comp.ZmpCompensator]:
        """Return the case's compensator, learning off (None: tracking alone).

        Its seed (the critic's initial weights, which only its logged values depend on with
        learning off) is 0 for every trial: a case is one controller, the trial's seed draws
        the deviation.
        """
        rules = study.load_rules(compensation=self.mode) if self.mode else {}
        return study.make_compensator(self.case, rules, EVAL_COMPENSATOR_SEED, self.weights,
                                      compensation=self.mode or 'posture')

    def run(self) -> study.TrialResult:
        """Run the trial, record its bag (and its GIF, with `video`); return its metrics."""
        sc, custom = self.scenario_and_metadata()
        grabber = None
        if self.video is not None:
            from biped_control.study.video import FrameGrabber
            grabber = FrameGrabber()
        with BagWriter(self.bag, custom) as bag:
            res = study.run(self.case, sc, self.slope, self.seed, self.compensator(), bag,
                            observer=grabber)
        if grabber is not None:
            grabber.save_gif(self.video, grabber.fps(SimConfig().control_period_s))
        return replace(res, recorder=None)


@dataclass
class SharedWalkInJob:
    """Trials of one case that differ only in their deviation, run from one walk-in.

    `shared_walk_in.run_seeds`: each trial and its bag as `TrialJob.run` gives them, bit for bit.
    """

    trials: List[TrialJob]

    def run(self) -> List[study.TrialResult]:
        """Run the trials, record their bags; return their metrics."""
        first = self.trials[0]
        compensator = first.compensator()        # before any bag exists: a bad weights file
        built = [t.scenario_and_metadata() for t in self.trials]
        with ExitStack() as stack:
            bags = [stack.enter_context(BagWriter(t.bag, custom))
                    for t, (_, custom) in zip(self.trials, built)]
            res = run_seeds(first.case, [sc for sc, _ in built], first.slope,
                            [t.seed for t in self.trials], compensator, bags)
        return [replace(r, recorder=None) for r in res]


def share_walk_ins(trials: List[TrialJob], most: int = 25) -> List[SharedWalkInJob]:
    """Return `trials` (one case's, differing in deviation) as jobs of at most `most` each.

    A walk-in is shared by up to `most` trials: the fewer jobs, the less walking in, the more,
    the more workers share them.
    """
    n = -(-len(trials) // most)
    size = -(-len(trials) // n)
    return [SharedWalkInJob(trials[i:i + size]) for i in range(0, len(trials), size)]


@dataclass
class TrainJob:
    """The training of one compensation mode (its trials run in order: GARIC learns online)."""

    out: Path
    settings: object                  # `experiment.Settings`
    mode: str

    def run(self) -> Tuple[Path, str]:
        """Train, or reuse the previous run's weights; return (path, what was done)."""
        path = self.out / f'garic_weights_{self.mode}.npz'
        if path.is_file() and not self.settings.retrain:
            return path, f'reused the weights of a previous run ({path}; --retrain to train anew)'
        s = self.settings
        rows = training.train(s.train_trials, path, self.out / f'training_{self.mode}',
                              fresh=True, deviation_max_deg=s.train_deviation_max_deg,
                              slope=s.slope_deg, progress=lambda _msg: None,
                              compensation=self.mode)
        return path, f'trained {len(rows)} trials into {path}'


def run_job(job):
    """Run a job in whichever process gets it (`parallel.map_ordered` pickles it)."""
    return job.run()
