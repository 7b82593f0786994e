"""The named scenarios: the nominal gait each node follows and the simulator's initial state.

- ``walk``: a standing start, `steps` steps, a stop in double support; starts at t = 0 at rest.
- ``paper_half_step``: the paper's experiment, one half-step (0.40 m in 0.75 s) from the start of a
  single-support phase: the third step of a 5-step walk; at its liftoff the joints are displaced
  by the initial deviations (seeded), optionally on the inclined ground.

Pure numpy; every node that needs the nominal builds the same scenario from the shared
parameters, so the graph stays consistent.
"""

import copy
from dataclasses import dataclass
from typing import Optional

from biped_control.gait import footsteps as fs
from biped_control.gait.nominal import load_or_generate, NominalGait
from biped_sim.model.transforms import slope_rotation
from biped_sim.physics.initial_state import InitialState, SimScenario
from biped_sim.ros.param_specs import SCENARIOS
import numpy as np

HALF_STEP_WALK_STEPS = 5
HALF_STEP_INDEX = 2


@dataclass
class Scenario:
    """A scenario: its nominal, the simulator's start and the evaluated window.

    The simulator always starts at rest on the nominal's clock at `t_start_s`; `paper_half_step`
    walks two steps in, then at `perturb_at_s` (the third liftoff) the joints are displaced by
    `deviation_rad`, and the half-step that follows is the window the paper analyses. (Bullet
    cannot start a moving robot with its contact forces already built; walking in gives them.)
    """

    name: str
    gait: NominalGait
    t_start_s: float
    window_s: tuple
    initial: InitialState
    perturb_at_s: Optional[float]
    deviation_rad: np.ndarray

    def stance_at_perturbation(self) -> Optional[str]:
        """Return the stance foot ('left'/'right') when the deviation is applied, or None."""
        if self.perturb_at_s is None:
            return None
        k = int(np.argmin(np.abs(self.gait.t - self.perturb_at_s)))
        return fs.STANCE_NAME.get(int(self.gait.stance[k]))

    def for_simulator(self) -> SimScenario:
        """Return what the simulator needs of this scenario (its start and its deviation)."""
        return SimScenario(copy.deepcopy(self.initial), self.t_start_s, self.perturb_at_s,
                           self.deviation_rad.copy(), self.stance_at_perturbation())


def gait_params(name: str, steps: int, base: Optional[fs.GaitParams] = None) -> fs.GaitParams:
    """Return the gait parameters of a scenario (`base` gives the other settings)."""
    base = base or fs.GaitParams()
    if name == 'walk':
        return fs.GaitParams(**{**base.__dict__, 'steps': int(steps)})
    if name == 'paper_half_step':
        return fs.GaitParams(**{**base.__dict__, 'steps': HALF_STEP_WALK_STEPS})
    raise ValueError(f'unknown scenario {name!r}: expected one of {SCENARIOS}')


def initial_deviation_rad(deviation_max_deg: float, seed: int, n: int = 18) -> np.ndarray:
    """Return joint deviations drawn uniformly in +/- `deviation_max_deg` (seeded) [rad]."""
    rng = np.random.default_rng(seed)
    return np.radians(rng.uniform(-deviation_max_deg, deviation_max_deg, size=n))


def from_params(p: dict) -> Scenario:
    """Build the scenario named by validated shared parameters (`biped_sim.ros.param_specs`)."""
    from biped_control.gait.nominal import params_from_mapping
    base = params_from_mapping({k: v for k, v in p.items() if k != 'steps'})
    return build(p['scenario'], p['steps'], p['seed'], p['deviation_max_deg'],
                 p['slope_sagittal_deg'], p['slope_frontal_deg'], base)


def simulator_scenario(p: dict) -> SimScenario:
    """Return the simulator's view of the scenario validated shared parameters name."""
    return from_params(p).for_simulator()


def build(name: str, steps: int = 10, seed: int = 0, deviation_max_deg: float = 0.0,
          slope_sagittal_deg: float = 0.0, slope_frontal_deg: float = 0.0,
          base: Optional[fs.GaitParams] = None) -> Scenario:
    """Build a scenario: load (or generate) its gait and derive the initial condition."""
    p = gait_params(name, steps, base)
    gait = load_or_generate(p)
    dev = initial_deviation_rad(deviation_max_deg, seed)
    rot = slope_rotation(slope_sagittal_deg, slope_frontal_deg)
    twist = gait.base_twist[0]
    initial = InitialState(
        q_rad=gait.q[0].copy(), qd_rad_s=gait.qd[0].copy(),
        base_twist_world=np.concatenate([rot @ twist[:3], rot @ twist[3:]]),
        anchor='mid', anchor_xy_m=(0.0, 0.0))
    if name == 'walk':
        initial.q_rad = initial.q_rad + dev
        return Scenario(name, gait, 0.0, (0.0, float(gait.t[-1])), initial, None, dev)
    step = fs.plan_steps(p)[HALF_STEP_INDEX]
    window = (step.liftoff_s, step.liftoff_s + p.step_time_s)
    return Scenario(name, gait, 0.0, window, initial, step.liftoff_s, dev)
