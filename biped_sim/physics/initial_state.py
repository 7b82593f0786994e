"""Where the simulated robot starts, and what a scenario asks of the simulator.

`InitialState`: the joint state and the placement of a sole on the slope. `SimScenario`: a
scenario as the simulator sees it (its start and its scheduled deviation); the controllers'
package builds it from their nominal gait (`biped_control.gait.scenarios`), so that the
simulator never imports the controllers.
"""

from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence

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


def base_pose_world(initial: InitialState, sole_in_base: Dict[str, np.ndarray],
                    ground_rotation: np.ndarray) -> np.ndarray:
    """Return the base pose in world (4 x 4) that puts `initial`'s anchor sole on the ground.

    Args:
        initial: the start (its `anchor`, `anchor_xy_m` and `yaw_rad`).
        sole_in_base: side -> the sole's pose in the base frame (4 x 4) at `initial.q_rad`.
        ground_rotation: the ground plane's axes in world (3 x 3; z its normal).
    """
    if initial.anchor == 'mid':
        anchor_in_base = sole_in_base['left'].copy()
        anchor_in_base[:3, 3] = 0.5 * (sole_in_base['left'][:3, 3]
                                       + sole_in_base['right'][:3, 3])
    else:
        anchor_in_base = sole_in_base[initial.anchor]
    cy, sy = np.cos(initial.yaw_rad), np.sin(initial.yaw_rad)
    anchor_in_world = np.eye(4)
    anchor_in_world[:3, :3] = ground_rotation @ np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    anchor_in_world[:3, 3] = ground_rotation @ np.array(
        [initial.anchor_xy_m[0], initial.anchor_xy_m[1], 0.0])
    return anchor_in_world @ np.linalg.inv(anchor_in_base)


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
