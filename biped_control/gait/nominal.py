"""The off-line, dynamically balanced nominal gait: preview-control CoM, whole-body IK, model ZMP.

Generation (Kajita et al. 2003, with their second-stage ZMP correction):
1. footstep plan, ZMP reference and swing-foot trajectories (`footsteps.py`);
2. CoM (x, y) from the cart-table preview servo at constant height (`preview_control.py`);
3. q, q_dot, q_ddot by whole-body IK (`whole_body_ik.py`);
4. the full-model ZMP from the RNEA ground wrench; its error to the reference drives a second
   preview servo whose CoM offset is added; steps 3-4 repeat `corrections` times.

The result is stored as an .npz (no pickle) and cached under a key of every input.
"""

import dataclasses
import hashlib
import json
import os
from pathlib import Path
import tempfile
from typing import Dict, Optional

from biped_control.dynamics import robot_model as dyn
from biped_control.gait import footsteps as fs
from biped_control.gait.preview_control import preview_gains, track_zmp
from biped_control.gait.whole_body_ik import TaskTargets, WholeBodyIK
from biped_sim.model import description as desc
import numpy as np

GENERATOR_VERSION = 1
#: Waist and arms during the gait (no arm swing): elbows slightly bent.
FIXED_JOINTS_RAD = {'l_elbow': -0.3, 'r_elbow': -0.3}

#: Arrays of a nominal gait file (see README, "Nominal gait file").
FIELDS = ('t', 'q', 'qd', 'qdd', 'zmp_nominal', 'zmp_reference', 'com', 'stance', 'base_pose',
          'base_twist', 'ground_force', 'ground_moment', 'left_load_fraction', 'sole_left',
          'sole_right', 'ik_residual')


@dataclasses.dataclass
class NominalGait:
    """A nominal gait sampled at the control period; arrays have one row per sample."""

    t: np.ndarray                  # (K,) [s]
    q: np.ndarray                  # (K, 18) [rad], JOINT_NAMES order
    qd: np.ndarray                 # (K, 18) [rad/s]
    qdd: np.ndarray                # (K, 18) [rad/s^2]
    zmp_nominal: np.ndarray        # (K, 2) full-model ZMP, world [m]
    zmp_reference: np.ndarray      # (K, 2) planned ZMP, world [m]
    com: np.ndarray                # (K, 3) world [m]
    stance: np.ndarray             # (K,) 0 double support, 1 left, 2 right
    base_pose: np.ndarray          # (K, 7) pelvis x y z qx qy qz qw, world
    base_twist: np.ndarray         # (K, 6) pelvis v [m/s], w [rad/s], world axes
    ground_force: np.ndarray       # (K, 3) total ground reaction force, world [N]
    ground_moment: np.ndarray      # (K, 3) its moment about the world origin [N m]
    left_load_fraction: np.ndarray  # (K,) share of the ground reaction on the left foot
    sole_left: np.ndarray          # (K, 3) sole centre, world [m]
    sole_right: np.ndarray         # (K, 3)
    ik_residual: np.ndarray        # (K,) IK task residual norm
    joint_names: tuple = desc.JOINT_NAMES
    params: Optional[dict] = None

    def save(self, path: Path) -> None:
        """Write the gait as .npz (atomically: a temporary file, then a rename).

        The temporary file's name is unique, so that processes that generate the same gait at
        once (parallel trials on an empty cache) do not write into each other's file.
        """
        path = Path(path)
        fd, tmp = tempfile.mkstemp(prefix=path.name + '.', suffix='.tmp.npz', dir=path.parent)
        try:
            with os.fdopen(fd, 'wb') as f:
                arrays = {k: getattr(self, k) for k in FIELDS}
                np.savez_compressed(f, joint_names=np.array(self.joint_names),
                                    params_json=np.array(json.dumps(self.params or {})),
                                    **arrays)
            os.replace(tmp, path)
        finally:
            Path(tmp).unlink(missing_ok=True)

    @classmethod
    def load(cls, path: Path) -> 'NominalGait':
        """Read a gait file written by `save`.

        Raises:
            ValueError: if the file lacks a field or its joints are not `JOINT_NAMES`.
        """
        with np.load(Path(path), allow_pickle=False) as f:
            missing = [k for k in FIELDS + ('joint_names',) if k not in f.files]
            if missing:
                raise ValueError(f'{path}: not a nominal gait file, missing {missing}')
            names = tuple(str(n) for n in f['joint_names'])
            if names != desc.JOINT_NAMES:
                raise ValueError(f'{path}: joints {names} are not {desc.JOINT_NAMES}')
            params = json.loads(str(f['params_json'])) if 'params_json' in f.files else None
            return cls(**{k: f[k] for k in FIELDS}, joint_names=names, params=params)


def _com_from_preview(gains, zmp_ref: np.ndarray) -> np.ndarray:
    """Return (K, 2, 3): per axis the CoM (c, c', c'') tracking the ZMP reference from rest."""
    return np.stack([track_zmp(gains, zmp_ref[:, i], np.array([zmp_ref[0, i], 0.0, 0.0]))
                     for i in range(2)], axis=1)


def left_load_fraction(zmp: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Return the left foot's share: the ZMP's position along the segment right -> left sole."""
    seg = left[:, :2] - right[:, :2]
    s = np.einsum('ij,ij->i', zmp - right[:, :2], seg) / np.einsum('ij,ij->i', seg, seg)
    return np.clip(s, 0.0, 1.0)


def generate(p: fs.GaitParams, corrections: int = 2) -> NominalGait:
    """Generate the nominal gait for `p` (a few seconds for a 10-step walk)."""
    rm = dyn.RobotModel()
    ik = WholeBodyIK(rm, FIXED_JOINTS_RAD)
    steps = fs.plan_steps(p)
    t = fs.sample_times(p)
    zmp_ref = fs.zmp_reference(t, steps, p)
    soles = fs.sole_trajectories(t, steps, p)
    gains = preview_gains(p.dt_s, p.com_height_m, p.preview_horizon_s)
    com_xy = _com_from_preview(gains, zmp_ref)
    k_n = t.size
    for it in range(corrections + 1):
        q_all = np.empty((k_n, rm.model.nq))
        v_all = np.empty((k_n, rm.model.nv))
        a_all = np.empty((k_n, rm.model.nv))
        residual = np.empty(k_n)
        zmp_full = np.empty((k_n, 2))
        force = np.empty((k_n, 3))
        moment = np.empty((k_n, 3))
        q = ik.initial_configuration()
        data = rm.new_data()
        for k in range(k_n):
            tgt = TaskTargets(
                sole_pos_m={s: soles[s][0][k] for s in soles},
                sole_vel_m_s={s: soles[s][1][k] for s in soles},
                sole_acc_m_s2={s: soles[s][2][k] for s in soles},
                com_pos_m=np.array([com_xy[k, 0, 0], com_xy[k, 1, 0], p.com_height_m]),
                com_vel_m_s=np.array([com_xy[k, 0, 1], com_xy[k, 1, 1], 0.0]),
                com_acc_m_s2=np.array([com_xy[k, 0, 2], com_xy[k, 1, 2], 0.0]))
            q, residual[k] = ik.solve(q, tgt)
            if not residual[k] < 1e-6:
                raise ValueError(
                    f'whole-body IK failed at t = {t[k]:.3f} s (residual {residual[k]:.3g}): the '
                    'legs cannot reach the planned soles; lower com_height_m or step_length_m')
            v = ik.velocity(q, tgt)
            a = ik.acceleration(q, v, tgt)
            q_all[k], v_all[k], a_all[k] = q, v, a
            force[k], moment[k] = dyn.total_ground_wrench_world(rm, data, q, v, a)
            zmp_full[k] = dyn.zmp_on_plane(force[k], moment[k])[:2]
        if it == corrections:
            break
        # Second-stage preview: move the CoM so that the full-model ZMP meets the reference.
        err = zmp_ref - zmp_full
        dcom = np.stack([track_zmp(gains, err[:, i], np.zeros(3)) for i in range(2)], axis=1)
        com_xy = com_xy + dcom
    base_rot = [dyn.pin.Quaternion(qk[3:7]).toRotationMatrix() for qk in q_all]
    base_twist = np.hstack([np.einsum('kij,kj->ki', base_rot, v_all[:, :3]),
                            np.einsum('kij,kj->ki', base_rot, v_all[:, 3:6])])
    com = np.column_stack([com_xy[:, 0, 0], com_xy[:, 1, 0], np.full(k_n, p.com_height_m)])
    sole_l, sole_r = soles['left'][0], soles['right'][0]
    return NominalGait(
        t=t, q=q_all[:, 7:], qd=v_all[:, 6:], qdd=a_all[:, 6:], zmp_nominal=zmp_full,
        zmp_reference=zmp_ref, com=com, stance=fs.stance_codes(t, steps),
        base_pose=q_all[:, :7], base_twist=base_twist, ground_force=force,
        ground_moment=moment, left_load_fraction=left_load_fraction(zmp_ref, sole_l, sole_r),
        sole_left=sole_l, sole_right=sole_r, ik_residual=residual,
        params=dataclasses.asdict(p))


def cache_key(p: fs.GaitParams) -> str:
    """Return a key of everything the gait depends on: parameters, generator and URDF."""
    h = hashlib.sha256()
    h.update(json.dumps(dataclasses.asdict(p), sort_keys=True).encode())
    h.update(f'v{GENERATOR_VERSION}'.encode())
    h.update(desc.urdf_path().read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Return the gait cache folder: $BIPED_GARIC_CACHE, else ~/.cache/biped_garic."""
    env = os.environ.get('BIPED_GARIC_CACHE')
    return Path(env) if env else Path.home() / '.cache' / 'biped_garic'


def load_or_generate(p: fs.GaitParams, directory: Optional[Path] = None) -> NominalGait:
    """Return the cached gait for `p`, generating and caching it when absent or unreadable."""
    folder = Path(directory) if directory is not None else cache_dir()
    path = folder / f'gait-{cache_key(p)}.npz'
    if path.exists():
        try:
            return NominalGait.load(path)
        except (ValueError, OSError) as err:
            print(f'biped_garic: regenerating the gait, the cached file is unusable ({err})')
    gait = generate(p)
    folder.mkdir(parents=True, exist_ok=True)
    gait.save(path)
    return gait


def params_from_mapping(values: Dict[str, object]) -> fs.GaitParams:
    """Build GaitParams from a mapping (e.g. validated ROS parameters), ignoring other keys."""
    names = {f.name for f in dataclasses.fields(fs.GaitParams)}
    return fs.GaitParams(**{k: v for k, v in values.items() if k in names})
