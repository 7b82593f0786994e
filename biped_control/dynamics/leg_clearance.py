"""How far apart the two legs are: the gap between their collision shapes (numpy + Pinocchio).

The simulation does not collide the robot with itself, so a step recovery could plan a narrow
step that moves one leg through the other; `ShiftedPlan.take` refuses a plan whose legs come
closer than its least clearance. The shapes are the URDF's: each thigh a cylinder of radius
r_t from the hip to the knee, each shank one of radius r_s from the knee to the ankle (taken as
capsules, a little larger at their ends), each foot a box on its sole (taken as the world-axis
box around its corners).
"""

from typing import Dict

from biped_control.dynamics.robot_model import RobotModel
from biped_sim.model import description as desc
import numpy as np
import pinocchio as pin

LEG_JOINTS = ('hip_pitch', 'knee', 'ankle_pitch')


def segment_distance_m(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray) -> float:
    """Return the least distance between the segments p1–q1 and p2–q2 [m] (3D)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f, c, b = d1 @ d1, d2 @ d2, d2 @ r, d1 @ r, d1 @ d2
    if a < 1e-18 or e < 1e-18:       # a point: against the other segment (or point)
        if a < 1e-18 and e < 1e-18:
            return float(np.linalg.norm(r))
        if a < 1e-18:
            return float(np.linalg.norm(p2 + d2 * np.clip(f / e, 0.0, 1.0) - p1))
        return float(np.linalg.norm(p1 + d1 * np.clip(-c / a, 0.0, 1.0) - p2))
    den = a * e - b * b
    s = float(np.clip((b * f - c * e) / den, 0.0, 1.0)) if den > 1e-12 * a * e else 0.0
    t = (b * s + f) / e
    if t < 0.0:
        t, s = 0.0, float(np.clip(-c / a, 0.0, 1.0))
    elif t > 1.0:
        t, s = 1.0, float(np.clip((b - c) / a, 0.0, 1.0))
    return float(np.linalg.norm(p1 + d1 * s - (p2 + d2 * t)))


def box_gap_m(corners_a: np.ndarray, corners_b: np.ndarray) -> float:
    """Return the gap between the world-axis boxes around two sets of corners [m].

    Positive: their distance; negative: the least depth by which they overlap.
    """
    lo_a, hi_a = corners_a.min(axis=0), corners_a.max(axis=0)
    lo_b, hi_b = corners_b.min(axis=0), corners_b.max(axis=0)
    gaps = np.maximum(lo_a - hi_b, lo_b - hi_a)
    if np.all(gaps < 0.0):
        return float(np.max(gaps))
    return float(np.linalg.norm(np.maximum(gaps, 0.0)))


class LegClearance:
    """The legs' collision shapes on a robot model (data of its own)."""

    def __init__(self, rm: RobotModel):
        """Find the legs' joint and sole frames of `rm`."""
        self.rm = rm
        self.data = rm.new_data()
        self.frames = {(side, j): rm.model.getFrameId(f'{side[0]}_{j}')
                       for side in ('left', 'right') for j in LEG_JOINTS}
        self.thigh_radius_m, self.shank_radius_m = desc.leg_radii_m()
        length, width, height = desc.foot_box_m()
        # The foot box sits on its sole (`biped.urdf`: the box's bottom face is the sole).
        self._foot_corners = np.array([[sx * length / 2, sy * width / 2, z]
                                       for sx in (-1, 1) for sy in (-1, 1) for z in (0, height)])

    def gaps_m(self, q: np.ndarray) -> Dict[str, float]:
        """Return the gaps [m] between the legs' shapes at Pinocchio configuration `q`.

        Keys: 'thighs', 'shanks', 'thigh_shank' (either thigh and the other shank), 'feet'.
        """
        model, data = self.rm.model, self.data
        pin.framesForwardKinematics(model, data, q)
        p = {k: data.oMf[i].translation.copy() for k, i in self.frames.items()}
        thigh = {s: (p[(s, 'hip_pitch')], p[(s, 'knee')]) for s in ('left', 'right')}
        shank = {s: (p[(s, 'knee')], p[(s, 'ankle_pitch')]) for s in ('left', 'right')}
        feet = {}
        for side, frame in self.rm.sole_frame.items():
            sole = data.oMf[frame]
            feet[side] = sole.translation + self._foot_corners @ sole.rotation.T
        rt, rs = self.thigh_radius_m, self.shank_radius_m
        return {
            'thighs': segment_distance_m(*thigh['left'], *thigh['right']) - 2 * rt,
            'shanks': segment_distance_m(*shank['left'], *shank['right']) - 2 * rs,
            'thigh_shank': min(segment_distance_m(*thigh['left'], *shank['right']),
                               segment_distance_m(*thigh['right'], *shank['left'])) - rt - rs,
            'feet': box_gap_m(feet['left'], feet['right']),
        }

    def least_m(self, q: np.ndarray) -> float:
        """Return the least gap between the legs' shapes at `q` [m] (negative: they overlap)."""
        return min(self.gaps_m(q).values())
