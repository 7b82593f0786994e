"""Parameter specifications: names, defaults, ranges and descriptions, validated without ROS.

Each node declares its parameters from these specs (see `ros_params.py`); config/biped.yaml holds
the same defaults and a test keeps the two equal.
"""

from dataclasses import dataclass
import math
from typing import Any, Dict, Iterable, Optional, Tuple

from biped_sim.physics.sole_wrench import CONTACT_THRESHOLD_N


class ParameterError(ValueError):
    """A parameter has a value outside its allowed set; the message names it and the range."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: `kind` is 'float', 'int', 'bool', 'str', 'float_list' or 'str_list'."""

    name: str
    default: Any
    kind: str
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    choices: Optional[Tuple[str, ...]] = None
    length: Optional[Tuple[int, ...]] = None   # allowed list lengths

    def allowed(self) -> str:
        """Human-readable description of the allowed values."""
        if self.choices is not None:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.length is not None:
            return f'a list of {" or ".join(str(n) for n in self.length)} finite numbers'
        if self.kind == 'str_list':
            return "a list of strings, e.g. ['/zmp']"
        if self.low is not None or self.high is not None:
            lo = '-inf' if self.low is None else f'{self.low:g}'
            hi = 'inf' if self.high is None else f'{self.high:g}'
            article = 'an' if self.kind == 'int' else 'a'
            return f'{article} {self.kind} in [{lo}, {hi}]'
        return f'an {self.kind}' if self.kind == 'int' else f'a {self.kind}'

    def validate(self, value: Any) -> Any:
        """Return `value` converted to this spec's type, or raise ParameterError."""
        def bad() -> ParameterError:
            return ParameterError(
                f"parameter '{self.name}' = {value!r} is not allowed: expected {self.allowed()}")
        if self.kind == 'bool':
            if not isinstance(value, bool):
                raise bad()
            return value
        if self.kind == 'str':
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise bad()
            return value
        if self.kind == 'str_list':
            if isinstance(value, str) or not all(isinstance(v, str) for v in value):
                raise bad()
            return [str(v) for v in value]
        if self.kind == 'float_list':
            try:
                out = [float(v) for v in value]
            except (TypeError, ValueError):
                raise bad() from None
            if not all(math.isfinite(v) for v in out) or (
                    self.length is not None and len(out) not in self.length):
                raise bad()
            return out
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise bad()
        if self.kind == 'int':
            if float(value) != int(value):
                raise bad()
            value = int(value)
        else:
            value = float(value)
        if not math.isfinite(value) or (self.low is not None and value < self.low) or (
                self.high is not None and value > self.high):
            raise bad()
        return value


def validate_all(specs: Iterable[ParamSpec], values: Dict[str, Any]) -> Dict[str, Any]:
    """Validate a mapping name -> value against `specs` (missing names take their default)."""
    return {s.name: s.validate(values.get(s.name, s.default)) for s in specs}


#: How the simulator advances (the `stepping` key).
STEPPINGS = ('lockstep', 'realtime')

#: The executors a node or the in-process harness spins with (the `executor` key;
#: `node_main.make_executor`).
EXECUTORS = ('single_threaded', 'events')
DEFAULT_EXECUTOR = 'events'

#: The scenarios every node can run (`biped_control.gait.scenarios` builds them).
SCENARIOS = ('walk', 'paper_half_step')

#: Keys every node reads (config/biped.yaml, `/**: ros__parameters:`).
SHARED_PARAMS: Tuple[ParamSpec, ...] = (
    ParamSpec('scenario', 'walk', 'str', 'Nominal gait scenario.',
              choices=SCENARIOS),
    ParamSpec('steps', 10, 'int', 'Number of steps of the walk scenario.', 1, 100),
    ParamSpec('seed', 0, 'int', 'Seed of every random draw (initial deviations, exploration).',
              0, 2**31 - 1),
    ParamSpec('deviation_max_deg', 0.0, 'float',
              'Initial joint deviations are drawn uniformly in +/- this [deg].', 0.0, 10.0),
    ParamSpec('slope_sagittal_deg', 0.0, 'float', 'Ground slope, rising along +x [deg].',
              -10.0, 10.0),
    ParamSpec('slope_frontal_deg', 0.0, 'float', 'Ground slope, rising along +y [deg].',
              -10.0, 10.0),
    ParamSpec('stepping', 'lockstep', 'str',
              'lockstep: the simulator waits for the command answering each state, and the '
              'mux for the P2 of each P1 while a /garic/torque publisher exists; realtime: '
              'wall-clock pacing, zero-order hold of the latest command, bounded waits.',
              choices=STEPPINGS),
    ParamSpec('contact_threshold_n', CONTACT_THRESHOLD_N, 'float',
              'A sole counts as loaded above this normal force: for the ZMP, the stance and '
              'the tracking law alike [N].', 0.0, 500.0),
    ParamSpec('executor', DEFAULT_EXECUTOR, 'str',
              "The executor `ros2 run` spins the node with: rclpy's experimental C++ "
              'EventsExecutor (less overhead per message), or its SingleThreadedExecutor.',
              choices=EXECUTORS),
    # The nominal gait (biped_control.gait.footsteps.GaitParams): every node must see the same one.
    ParamSpec('step_length_m', 0.40, 'float', 'Step length, the half-step of the paper [m].',
              0.05, 0.6),
    ParamSpec('step_time_s', 0.75, 'float', 'Duration of one step [s].', 0.3, 3.0),
    ParamSpec('double_support_fraction', 0.2, 'float',
              'Share of each step spent in double support after touchdown.', 0.05, 0.6),
    ParamSpec('swing_clearance_m', 0.05, 'float', 'Swing-foot apex height [m].', 0.0, 0.2),
    ParamSpec('com_height_m', 0.88, 'float',
              'Constant CoM height of the cart-table model [m] (above ~0.89 m the legs cannot '
              'reach 0.40 m steps).', 0.6, 0.95),
)
