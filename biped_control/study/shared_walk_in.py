"""Trials that differ only in their deviation, resumed from one shared walk-in.

A `paper_half_step` trial walks 2.5 s on the nominal before its deviation (Bullet cannot start
a moving robot with its contacts built, so every trial walks in) and is evaluated over the 0.75 s
half-step after it. With the compensator's learning off, that walk-in is the same for every
seed of a case: `SharedWalkIn` walks in once, saves the trial (`trials.TrialLoop.save`) and
resumes each seed from there. Every resumed trial, its bag included, is the fresh trial
(`cases.run`) bit for bit (test/test_shared_walk_in.py).

A training trial is the half-step itself: `trial(..., learner=garic)` resumes with that learner
(learning and exploring, r_hat = 0 at the deviation) in place of the walk-in compensator's.
"""

from typing import List, Optional, Sequence

from biped_control.gait.scenarios import Scenario
from biped_control.gait.step_recovery import RecoveryParams
from biped_control.garic.compensator import ZmpCompensator
from biped_control.garic.learner import Garic
from biped_control.study.cases import measure, TrialResult
from biped_control.study.garic_trials import CompensatorHook
from biped_control.study.recording import MessageBuffer, Recorder
from biped_control.study.trials import TrialLoop
from biped_sim.ros.bag import BagWriter


class SharedWalkIn:
    """One walk-in of a scenario under a case's controllers, and the trials resumed from it."""

    def __init__(self, case: str, scenario: Scenario, slope: Sequence[float],
                 compensator: Optional[ZmpCompensator], recovery: Optional[RecoveryParams] = None,
                 bags: bool = False):
        """Walk `scenario` in up to its deviation (`compensator`'s learning must be off).

        Args:
            case: the case's name, for the results.
            scenario: any of the trials' scenarios (they differ only in their deviation).
            slope: (sagittal, frontal) ground slope [deg].
            compensator: the case's compensator (None: tracking alone).
            recovery: balance recovery by stepping, as `cases.run`'s.
            bags: whether the trials are recorded to bags (the walk-in is kept for each).
        """
        if compensator is not None and compensator.garic.learning:
            raise ValueError('trials share a walk-in only with learning off')
        self.case = case
        hook = (None if compensator is None
                else CompensatorHook.for_trial(compensator, scenario.gait, recovery))
        self.loop = TrialLoop(scenario, slope=tuple(slope), recovery=recovery,
                              compensator=Recorder(hook, MessageBuffer() if bags else None))
        try:
            # A fall before the deviation ends every trial there, as it would end each fresh.
            while not (self.loop.deviation_due or self.loop.done):
                self.loop.step()
            self.saved = self.loop.save()
        except BaseException:
            self.loop.close()
            raise

    def trial(self, scenario: Scenario, seed: int, bag: Optional[BagWriter] = None,
              learner: Optional[Garic] = None) -> TrialResult:
        """Run one trial of `scenario` from the walk-in; return its metrics.

        Args:
            scenario: the trial's scenario (the walk-in's but for its deviation).
            seed: the trial's seed, for the result.
            bag: where the trial is recorded (the walk-in's messages first), if anywhere.
            learner: a GARIC learner that takes over from the walk-in's at the deviation,
                learning and exploring (a training trial); it keeps what it learns.
        """
        trial = TrialLoop.resume(self.saved, scenario)
        recorder = trial.compensator
        if learner is not None:
            if recorder.hook is None:
                raise ValueError('a learner needs a walk-in with a compensator')
            recorder.hook.compensator.garic = learner
            learner.learning = learner.explore = True
            learner.start_trial()
        if bag is not None:
            recorder.continue_into(bag)
        log = trial.run()
        result = measure(self.case, seed, scenario, recorder, log.fell_at_s)
        result.recovery_steps = tuple(log.recovery_steps)
        return result

    def close(self) -> None:
        """Close the simulation core the trials share."""
        self.loop.close()

    def __enter__(self) -> 'SharedWalkIn':
        """Return self."""
        return self

    def __exit__(self, *exc) -> None:
        """Close."""
        self.close()


def run_seeds(case: str, scs: Sequence[Scenario], slope: Sequence[float], seeds: Sequence[int],
              compensator: Optional[ZmpCompensator],
              bags: Optional[Sequence[BagWriter]] = None,
              recovery: Optional[RecoveryParams] = None) -> List[TrialResult]:
    """Run trials that differ only in their deviation from one walk-in; `seeds` label them.

    Each result (and bag) is `cases.run`'s for that scenario with the same compensator (its
    learning off), bit for bit.
    """
    bags = list(bags) if bags is not None else [None] * len(scs)
    if not len(scs) == len(seeds) == len(bags):
        raise ValueError('one seed and one bag (or none) per scenario')
    with SharedWalkIn(case, scs[0], slope, compensator, recovery,
                      bags=any(b is not None for b in bags)) as walk_in:
        return [walk_in.trial(sc, seed, bag) for sc, seed, bag in zip(scs, seeds, bags)]
