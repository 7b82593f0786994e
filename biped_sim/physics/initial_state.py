"""Where the simulated robot starts, and what a scenario asks of the simulator.

`InitialState`: the joint state and the placement of a sole on the slope. `SimScenario`: a
scenario as the simulator sees it (its start and its scheduled deviation); the controllers'
package builds it from their nominal gait (`biped_control.gait.scenarios`), so that the
simulator never imports the controllers.
"""

from dataclasses import dataclass, field
from typing import Optional, Sequence

from biped_sim.model import description as desc
import numpy as np


@dataclass
class InitialState:
    """Joint state and base placement to start (or reset) from.

    The base pose is derived so that the `anchor` sole ('left', 'right', or 'mid' for the
    midpoint of both) lies flat on the slope at `anchor_xy_m` (plane coordinates), heading
    `yaw_rad`.
    """

    q_rad: np.ndarray = field(default_factory=desc.standing_pose)
    qd_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(desc.NUM_JOINTS))
    anchor: str = 'mid'
    anchor_xy_m: Sequence[float] = (0.0, 0.0)
    yaw_rad: float = 0.0
    base_twist_world: np.ndarray = field(default_factory=lambda: np.zeros(6))  # v [m/s], w [rad/s]


def standing_initial_state(slope_sagittal_deg: float) -> InitialState:
    """Return the standing pose, both soles flat on the slope, body upright in the sagittal plane.

    The ankles absorb the sagittal slope; the frontal slope is left to tilt the body (with both
    soles flat, the legs cannot be both parallel and upright when the feet stand at different
    heights).
    """
    q = desc.standing_pose()
    for name in ('l_ankle_pitch', 'r_ankle_pitch'):
        q[desc.JOINT_NAMES.index(name)] -= np.radians(slope_sagittal_deg)
    return InitialState(q_rad=q)


@dataclass
class SimScenario:
    """A scenario as the simulator runs it: where it starts, and the deviation it applies when.

    `t_start_s` is the episode's start on the nominal's clock; at `perturb_at_s` on that clock
    (None: never) the joints are displaced by `deviation_rad`, `perturb_stance` keeping its sole
    where it is.
    """

    initial: InitialState
    t_start_s: float = 0.0
    perturb_at_s: Optional[float] = None
    deviation_rad: np.ndarray = field(default_factory=lambda: np.zeros(desc.NUM_JOINTS))
    perturb_stance: Optional[str] = None
