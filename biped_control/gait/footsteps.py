"""Footstep plan, support phases, ZMP reference, swing-foot trajectories and support polygons.

World frame REP 103, flat ground z = 0, walking along +x. Timeline: a standing double support of
`start_duration_s`, then `steps` steps of `step_time_s` each (single support of
(1 - double_support_fraction) of it, then double support after touchdown), then a standing end of
`end_duration_s`. Each step puts the swing foot `step_length_m` ahead of the other foot.
"""

from dataclasses import dataclass
from typing import Dict, List, Tuple

from biped_sim.model.description import sole_size_m
import numpy as np

DSP, LEFT, RIGHT = 0, 1, 2
STANCE_CODE = {'left': LEFT, 'right': RIGHT}
STANCE_NAME = {LEFT: 'left', RIGHT: 'right'}     # the support code's stance foot
OTHER = {'left': 'right', 'right': 'left'}


@dataclass(frozen=True)
class GaitParams:
    """Parameters of the nominal gait (defaults: the paper's half-step, 0.40 m in 0.75 s)."""

    steps: int = 10
    step_length_m: float = 0.40
    step_time_s: float = 0.75
    double_support_fraction: float = 0.2
    swing_clearance_m: float = 0.05
    com_height_m: float = 0.88
    foot_separation_m: float = 0.18
    start_duration_s: float = 1.0
    end_duration_s: float = 1.5
    dt_s: float = 0.002
    preview_horizon_s: float = 1.6
    first_swing: str = 'left'

    @property
    def single_support_s(self) -> float:
        """Duration of each single-support (swing) phase [s]."""
        return (1.0 - self.double_support_fraction) * self.step_time_s


@dataclass(frozen=True)
class Step:
    """One step: `side` swings from `x_from_m` to `x_to_m` between liftoff and touchdown."""

    side: str
    liftoff_s: float
    touchdown_s: float
    end_s: float          # end of the double support that follows
    x_from_m: float
    x_to_m: float


def plan_steps(p: GaitParams) -> List[Step]:
    """Return the steps of the walk, alternating feet, starting with `first_swing`."""
    steps, x = [], {'left': 0.0, 'right': 0.0}
    side = p.first_swing
    for k in range(p.steps):
        t0 = p.start_duration_s + k * p.step_time_s
        x_to = x[OTHER[side]] + p.step_length_m
        steps.append(Step(side, t0, t0 + p.single_support_s, t0 + p.step_time_s, x[side], x_to))
        x[side] = x_to
        side = OTHER[side]
    return steps


def sample_times(p: GaitParams) -> np.ndarray:
    """Return the sample times [s] of the whole gait at the control period."""
    total = p.start_duration_s + p.steps * p.step_time_s + p.end_duration_s
    return np.arange(int(round(total / p.dt_s)) + 1) * p.dt_s


def foot_y(p: GaitParams, side: str) -> float:
    """Return the lateral position [m] of a foot's sole centre."""
    return p.foot_separation_m / 2 * (1.0 if side == 'left' else -1.0)


def smoothstep(s: np.ndarray) -> np.ndarray:
    """Return the quintic 10s^3 - 15s^4 + 6s^5 of s clipped to [0, 1] (flat at both ends)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def stance_codes(t: np.ndarray, steps: List[Step]) -> np.ndarray:
    """Return the support code per sample: 0 double support, 1 left stance, 2 right stance."""
    code = np.full(t.size, DSP, dtype=np.int8)
    for st in steps:
        swing = (t >= st.liftoff_s) & (t < st.touchdown_s)
        code[swing] = STANCE_CODE[OTHER[st.side]]
    return code


def zmp_reference(t: np.ndarray, steps: List[Step], p: GaitParams) -> np.ndarray:
    """Return the planned ZMP (K, 2) [m]: at the stance sole centre, crossing in double support.

    It rests between the feet for the first 30 % of the start, moves onto the first stance foot by
    the first liftoff, shifts to each new stance foot during the double support after touchdown,
    and returns between the feet after the last step.
    """
    feet = {'left': 0.0, 'right': 0.0}
    mid0 = np.array([0.0, 0.0])
    first_stance = OTHER[steps[0].side] if steps else 'left'
    # Piecewise: (t_start, t_end, from, to) segments with smoothstep transitions.
    segments: List[Tuple[float, float, np.ndarray, np.ndarray]] = []
    start = np.array([feet[first_stance], foot_y(p, first_stance)])
    segments.append((0.3 * p.start_duration_s, p.start_duration_s, mid0, start))
    for k, st in enumerate(steps):
        stance = OTHER[st.side]
        here = np.array([feet[stance], foot_y(p, stance)])
        feet[st.side] = st.x_to_m
        if k + 1 < len(steps):
            nxt = np.array([st.x_to_m, foot_y(p, st.side)])
        else:
            nxt = np.array([(feet['left'] + feet['right']) / 2, 0.0])
        segments.append((st.touchdown_s, st.end_s, here, nxt))
    zmp = np.tile(mid0, (t.size, 1))
    for t0, t1, a, b in segments:
        s = smoothstep((t - t0) / (t1 - t0))[:, None]
        active = t >= t0
        zmp[active] = (a + (b - a) * s)[active]
    return zmp


def sole_trajectories(t: np.ndarray, steps: List[Step], p: GaitParams
                      ) -> Dict[str, Tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Return per side the sole centre's (position, velocity, acceleration), each (K, 3), world.

    Swing: x follows a quintic from liftoff to touchdown, z a bump h 64 s^3 (1 - s)^3 of height
    `swing_clearance_m`; both have zero velocity and acceleration at liftoff and touchdown.
    """
    out = {}
    for side in ('left', 'right'):
        pos = np.zeros((t.size, 3))
        vel = np.zeros((t.size, 3))
        acc = np.zeros((t.size, 3))
        pos[:, 1] = foot_y(p, side)
        x_now = 0.0
        pos[:, 0] = x_now
        for st in (s for s in steps if s.side == side):
            dur = st.touchdown_s - st.liftoff_s
            s = (t - st.liftoff_s) / dur
            swing = (s >= 0) & (s < 1)
            dx = st.x_to_m - st.x_from_m
            ss = s[swing]
            pos[swing, 0] = st.x_from_m + dx * ss**3 * (10 - 15 * ss + 6 * ss**2)
            vel[swing, 0] = dx * 30 * ss**2 * (1 - ss)**2 / dur
            acc[swing, 0] = dx * 60 * ss * (1 - ss) * (1 - 2 * ss) / dur**2
            h = p.swing_clearance_m
            pos[swing, 2] = h * 64 * ss**3 * (1 - ss)**3
            vel[swing, 2] = h * 64 * 3 * ss**2 * (1 - ss)**2 * (1 - 2 * ss) / dur
            acc[swing, 2] = h * 64 * 6 * ss * (1 - ss) * (1 - 5 * ss + 5 * ss**2) / dur**2
            pos[s >= 1, 0] = st.x_to_m
        out[side] = (pos, vel, acc)
    return out


def sole_corners(center_xy: np.ndarray) -> np.ndarray:
    """Return the 4 corners (4, 2) of a flat sole rectangle centred at `center_xy` (no yaw)."""
    length, width = sole_size_m()
    half = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * [length / 2, width / 2]
    return np.asarray(center_xy, dtype=float) + half


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Return the convex hull's vertices, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points_xy, dtype=float)))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for pt in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], pt) <= 0:
            lower.pop()
        lower.append(pt)
    for pt in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], pt) <= 0:
            upper.pop()
        upper.append(pt)
    return np.array(lower[:-1] + upper[:-1])


def convex_margin(point_xy: np.ndarray, corners_xy: np.ndarray) -> float:
    """Return the signed distance [m] from a point to the convex hull's edges, positive inside.

    Inside, it is the distance to the nearest edge; outside, minus the largest distance beyond
    an edge's line (a lower bound of the true distance, enough to flag a ZMP outside).
    """
    hull = convex_hull(corners_xy)
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])       # outward for CCW order
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return float(-np.max(np.einsum('ij,ij->i', normals, np.asarray(point_xy) - hull)))


def support_margin(zmp_xy: np.ndarray, code: int, left_xy: np.ndarray,
                   right_xy: np.ndarray) -> float:
    """Return the ZMP's margin [m] to the support polygon of the given support code."""
    if code == LEFT:
        corners = sole_corners(left_xy)
    elif code == RIGHT:
        corners = sole_corners(right_xy)
    else:
        corners = np.vstack([sole_corners(left_xy), sole_corners(right_xy)])
    return convex_margin(np.asarray(zmp_xy, dtype=float), corners)
