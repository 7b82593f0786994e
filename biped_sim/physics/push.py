"""Pushes: an external force and torque on one link of the robot for a while, in sim time.

Pure numpy, but for `apply_pushes`, which hands a plant's pushes to PyBullet. A push names a
link, a force [N] and a torque [N m] in that link's frame (applied at the link frame's
origin), a start in sim time and a duration. The simulator applies the sum of
the pushes active in a control period for the whole period, so a push stamped ahead of time
acts on exactly the same periods in every lockstep run.
"""

from dataclasses import dataclass
from typing import Dict, Iterable, List, Sequence, Tuple

from biped_sim.model.transforms import rotation_from_quat
import numpy as np
import pybullet

#: The largest force [N] and torque [N m] a push may have (a bigger one is an input error).
MAX_FORCE_N = 5000.0
MAX_TORQUE_NM = 1000.0
#: A push stamped further ahead than this [s of sim time] is refused as implausible.
MAX_LEAD_S = 3600.0

Wrench = Tuple[np.ndarray, np.ndarray]     # (force (3,) [N], torque (3,) [N m]), link frame


class PushRejected(ValueError):
    """A push that is not applied; `reason` names why."""

    def __init__(self, reason: str, detail: str):
        """Store the reason code and a human-readable detail."""
        super().__init__(f'{reason}: {detail}')
        self.reason = reason


@dataclass(frozen=True)
class Push:
    """A wrench on `link` (its frame) from `start_ns` for `duration_ns` of sim time."""

    link: str
    force_n: Tuple[float, float, float]
    torque_nm: Tuple[float, float, float]
    start_ns: int
    duration_ns: int

    def active(self, t_ns: int) -> bool:
        """Return whether the control period starting at `t_ns` is pushed."""
        return self.start_ns <= t_ns < self.start_ns + self.duration_ns

    def words(self) -> str:
        """Return a one-line description for logs and /diagnostics."""
        f = np.asarray(self.force_n)
        return (f'{np.linalg.norm(f):.1f} N ({f[0]:+.1f}, {f[1]:+.1f}, {f[2]:+.1f}) and torque '
                f'{np.linalg.norm(self.torque_nm):.1f} N m on {self.link} at '
                f't = {self.start_ns * 1e-9:.3f} s for {self.duration_ns * 1e-9:g} s')


def make_push(link: str, force_n: Sequence[float], torque_nm: Sequence[float], stamp_ns: int,
              duration_s: float, now_ns: int, links: Iterable[str]) -> Push:
    """Return the push a message asks for, or raise PushRejected.

    Args:
        link: the link whose frame the wrench is given in (a message's `header.frame_id`).
        force_n: the force [N], in that frame, at its origin.
        torque_nm: the torque [N m], in that frame.
        stamp_ns: the start in sim time [ns]; 0 (an unstamped message) means `now_ns`.
        duration_s: how long it lasts [s of sim time].
        now_ns: the sim time of the next control period [ns].
        links: the links that may be pushed.
    """
    links = list(links)
    if link not in links:
        raise PushRejected('unknown_frame', f'frame_id {link!r} is not a link of the robot; '
                           f'use one of {links}')
    f, m = np.asarray(force_n, dtype=float), np.asarray(torque_nm, dtype=float)
    if f.shape != (3,) or m.shape != (3,) or not (np.all(np.isfinite(f))
                                                  and np.all(np.isfinite(m))):
        raise PushRejected('non_finite', 'force and torque must be 3 finite numbers each')
    if np.linalg.norm(f) > MAX_FORCE_N or np.linalg.norm(m) > MAX_TORQUE_NM:
        raise PushRejected('implausible', f'|force| > {MAX_FORCE_N:g} N or |torque| > '
                           f'{MAX_TORQUE_NM:g} N m')
    if not (np.isfinite(duration_s) and duration_s > 0.0):
        raise PushRejected('bad_duration', f'duration {duration_s!r} s must be > 0')
    start = now_ns if stamp_ns == 0 else int(stamp_ns)
    if start < now_ns:
        raise PushRejected('stale', f'stamped {start * 1e-9:.3f} s, sim time is already '
                           f'{now_ns * 1e-9:.3f} s (stamp 0 pushes now)')
    if start > now_ns + MAX_LEAD_S * 1e9:
        raise PushRejected('future', f'stamped {start * 1e-9:.3f} s, more than {MAX_LEAD_S:g} s '
                           'ahead of sim time')
    return Push(link, tuple(f.tolist()), tuple(m.tolist()), start, int(round(duration_s * 1e9)))


class PushSchedule:
    """The pushes of an episode: which act on a control period, summed per link."""

    def __init__(self, pushes: Iterable[Push] = ()):
        """Start with `pushes` scheduled."""
        self.pending: List[Push] = list(pushes)

    def add(self, push: Push) -> None:
        """Schedule `push`."""
        self.pending.append(push)

    def clear(self) -> None:
        """Forget every push (a new episode)."""
        self.pending.clear()

    def wrenches_at(self, t_ns: int) -> Dict[str, Wrench]:
        """Return link -> summed (force, torque) of the pushes acting on the period at `t_ns`.

        Pushes that have ended by `t_ns` are forgotten.
        """
        self.pending = [p for p in self.pending if t_ns < p.start_ns + p.duration_ns]
        out: Dict[str, Wrench] = {}
        for p in self.pending:
            if p.active(t_ns):
                f, m = out.get(p.link, (np.zeros(3), np.zeros(3)))
                out[p.link] = (f + np.asarray(p.force_n), m + np.asarray(p.torque_nm))
        return out


def link_frame_world(sim, link: str) -> Tuple[np.ndarray, np.ndarray]:
    """Return (origin [m], rotation) of a link's URDF frame in world, from `sim`'s PyBullet."""
    c, r, i = sim.client, sim.robot_id, sim.link_index[link]
    if i >= 0:
        st = c.getLinkState(r, i, computeForwardKinematics=1)
        return np.array(st[4]), rotation_from_quat(st[5])
    # PyBullet's base pose is its inertial frame: undo the URDF's inertial offset.
    pos, orn = c.getBasePositionAndOrientation(r)
    local_pos, local_orn = c.getDynamicsInfo(r, -1)[3:5]
    inv_pos, inv_orn = c.invertTransform(local_pos, local_orn)
    pos, orn = c.multiplyTransforms(pos, orn, inv_pos, inv_orn)
    return np.array(pos), rotation_from_quat(orn)


def apply_pushes(sim) -> None:
    """Apply `sim.external` (link -> wrench in the link's frame) for the next physics step.

    PyBullet clears external forces after every step, so this runs before each one. The calls
    use world axes: PyBullet's LINK_FRAME is the link's inertial frame, not its URDF frame.
    """
    c, r = sim.client, sim.robot_id
    for link, (force, torque) in sim.external.items():
        origin, rot = link_frame_world(sim, link)
        i = sim.link_index[link]
        c.applyExternalForce(r, i, (rot @ force).tolist(), origin.tolist(), pybullet.WORLD_FRAME)
        c.applyExternalTorque(r, i, (rot @ torque).tolist(), pybullet.WORLD_FRAME)
