"""The tracking law in double support: how the two soles share the reaction it asks for.

The double-support law holds both soles on the ground (`dynamics.double_support`); the ground
reaction the motion needs is shared by the left foot's share of it, both CoPs offset alike, and
eq. 2's feedback projected so that the common offset stays on a sole (`feasible_feedback`).
`double_support_share` picks the share:

- 'nominal': the nominal ZMP's place between the feet.
- 'feasible' (the default): that share, moved only as far as both CoPs need to stay on their
  soles, while both soles are loaded; the nominal's while one is not, which presses it down.
  Where the feasible share itself unloads the uphill foot (7 deg frontal ground) this switches
  every period: the share unloads the foot, the nominal's loads it again.
- 'distributed': the feasible share also while a sole is unloaded, but never towards it (it may
  lose share, never gain any over the nominal's), except a sole still above the ground (more
  than `LANDING_HEIGHT_M` over the loaded sole's plane: a foot coming down), which gets its
  nominal share and is pressed down as with 'feasible'. Then the split is moved to the nearest
  one in which each sole carries at least `min_load_n` (its nominal share, if less) with its
  CoP on it, where the ZMP allows one (`dynamics.wrench_distribution`): an internal force
  between the feet, which the closed chain carries without moving. Nothing then switches with
  the measured contact of a sole that stands on the ground.

bench/RESULTS.md, "Slopes", weighs them.
"""

import dataclasses
from typing import Dict, Optional, Tuple

from biped_control.dynamics import double_support as ds
from biped_control.dynamics import robot_model as dyn
from biped_control.dynamics import wrench_distribution as wd
from biped_control.dynamics.zmp_feasible import cop_inside
from biped_control.tracking import feasible_feedback
from biped_sim.model import description as desc
import numpy as np

SHARES = ('feasible', 'nominal', 'distributed')
DEFAULT_SHARE = SHARES[0]
#: The least normal force [N] 'distributed' leaves each sole where the ZMP allows: well above
#: the 30 N at which a sole counts as loaded, a ninth of the robot's weight.
DEFAULT_MIN_LOAD_N = 80.0
#: How far above the loaded sole's plane an unloaded sole is still coming down [m]: a sole
#: resting on the ground reads a fraction of a millimetre.
LANDING_HEIGHT_M = 0.002
#: The friction pyramid the redistributed split keeps (below the simulated ground's 1.0).
FRICTION = 0.7
#: The sole's half-sizes [m]: the redistributed CoPs may use the whole sole, the projection's
#: margin leaving them room.
SOLE_HALF_M = tuple(x / 2 for x in desc.sole_size_m())


def torque(rm: dyn.RobotModel, data, q: np.ndarray, v: np.ndarray, qdd_nominal: np.ndarray,
           qdd: np.ndarray, left_share: float, stance: str,
           in_contact: Optional[Dict[str, bool]], share_rule: str, sole_half_m,
           project: bool, min_load_n: float = DEFAULT_MIN_LOAD_N, landing: bool = False
           ) -> Tuple[np.ndarray, feasible_feedback.LimitedFeedback, bool]:
    """Return (torques (18,), the feedback's limit, whether the split was redistributed).

    Args:
        rm: the robot model.
        data: its Pinocchio data.
        q: Pinocchio configuration of the measured state (base from the `stance` sole).
        v: its velocity.
        qdd_nominal: (18,) the reference's joint accelerations [rad/s^2].
        qdd: (18,) eq. 2's joint accelerations, feedback included [rad/s^2].
        left_share: the nominal's share of the left foot.
        stance: the foot the model's base is computed from.
        in_contact: per side, whether the sole is loaded (None: both).
        share_rule: one of `SHARES`.
        sole_half_m: (half length, half width) [m] the CoPs are kept within.
        project: project the feedback (the ZMP-feasible feedback is on).
        min_load_n: 'distributed': each sole's least normal force [N].
        landing: 'distributed': the unloaded sole is more than `LANDING_HEIGHT_M` above the
            loaded one's plane (a foot still coming down).
    """
    soles = dyn.sole_placements(rm, data, q)
    share = (left_share * soles['left'].translation
             + (1.0 - left_share) * soles['right'].translation)
    tau, wrenches = ds.inverse_dynamics(rm, data, q, v, qdd, share, base_from=stance)
    # 'feasible' shares by the nominal while a sole is unloaded: that presses the foot down
    # (pushes towards the stance side, a steep uphill stop need it) but switches every period
    # where the feasible share itself unloads the uphill foot (7 deg frontal ground).
    # 'distributed' presses only a sole above the ground (a landing foot).
    off_unloaded = share_rule == 'distributed' and not landing
    if off_unloaded or (share_rule == 'feasible'
                        and (in_contact is None or all(in_contact.values()))):
        alpha = feasible_share(wrenches, soles, stance, left_share,
                               in_contact if off_unloaded else None, sole_half_m)
        if alpha != left_share:
            share = alpha * soles['left'].translation + (1.0 - alpha) * soles['right'].translation
            tau, wrenches = ds.inverse_dynamics(rm, data, q, v, qdd, share, base_from=stance)
    limited = feasible_feedback.NOT_LIMITED
    if project and not cop_inside(ds.total_wrench(wrenches, soles, stance, share), *sole_half_m):
        limited = feasible_feedback.double_support(rm, data, q, v, qdd_nominal,
                                                   qdd - qdd_nominal, share, stance, tau,
                                                   sole_half_m)
        if limited.limited:
            tau, wrenches = limited.tau_nm, limited.wrenches
    moved = False
    if share_rule == 'distributed':
        total = sum(float(w[0][2]) for w in wrenches.values())
        floors = {'left': min(min_load_n, max(left_share * total, 0.0)),
                  'right': min(min_load_n, max((1.0 - left_share) * total, 0.0))}
        tau, moved = wd.redistributed_torque(rm, data, q, tau, wrenches, soles, floors,
                                             *SOLE_HALF_M, FRICTION)
        if moved and limited.limited:
            limited = dataclasses.replace(limited, tau_nm=tau, wrenches=None)
    return tau, limited, moved


def feasible_share(wrenches: dict, soles: dict, stance: str, alpha_nominal: float,
                   in_contact: Optional[Dict[str, bool]], sole_half_m) -> float:
    """Return the nominal left share, moved only as far as both CoPs need to stay on.

    `wrenches` are the feet's shares of the full law's ground reaction in the measured state;
    their total (whatever the share) gives the ZMP: where the body stands off the nominal (a
    frontal slope) the share follows it. (From the nominal accelerations alone the posture mode
    fell on 5 deg frontal ground at 2.0 s.)

    A sole that carries no load (`in_contact`; None: both do) may lose share but never gain any
    over the nominal's: moved onto a landing foot not yet loaded, the share asked for 1.5e5 N m
    (seed 13 at 2 deg, 3 mm up at the planned touchdown, bench/RESULTS.md).
    """
    sole = soles[stance]
    w = ds.total_wrench(wrenches, soles, stance, sole.translation)   # stance sole axes
    if not w[2] > 1e-6:
        return alpha_nominal
    zmp = sole.translation + sole.rotation @ np.array([-w[4] / w[2], w[3] / w[2], 0.0])
    alpha = ds.feasible_share(zmp, soles['left'].translation, soles['right'].translation,
                              sole.rotation, alpha_nominal, *sole_half_m)
    if in_contact is not None and not in_contact.get('left', False):
        alpha = min(alpha, alpha_nominal)
    if in_contact is not None and not in_contact.get('right', False):
        alpha = max(alpha, alpha_nominal)
    return alpha
