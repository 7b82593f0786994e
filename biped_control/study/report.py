"""The paper's figures from recorded runs: in memory (`Recorder`) or from any bag of the graph.

Series per run: the ZMP error (x, y) at the stamps that have both /zmp and /zmp/nominal, the
position tracking errors q0 - q of the six compensation joints (/tracking/reference vs
/joint_states), and the internal reinforcement (y of /garic/reinforcement). Figures, one line
per run (case): fig4_zmp_error_x.png, fig5_zmp_error_y.png, fig6_joint_errors.png and
fig7_internal_reinforcement.png, the numbering of the seed paper's Figs. 4-7.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from biped_control.study.garic_trials import column, LOG_COLUMNS
from biped_control.study.recording import Recorder
from biped_sim.model.description import compensation_joints, JOINT_NAMES
from biped_sim.ros import topics
from biped_sim.ros.bag import read_bag
from biped_sim.ros.messages import stamp_ns, zmp_error_by_stamp
import numpy as np

FIGURES = ('fig4_zmp_error_x.png', 'fig5_zmp_error_y.png', 'fig6_joint_errors.png',
           'fig7_internal_reinforcement.png')


@dataclass
class Series:
    """What the figures plot for one run; times in seconds of the trial's clock."""

    label: str
    t_zmp_s: np.ndarray
    zmp_error_m: np.ndarray          # (K, 2)
    t_joint_s: np.ndarray
    joint_error_rad: np.ndarray      # (J, 6)
    joint_names: Tuple[str, ...]
    t_learning_s: np.ndarray
    internal_reinforcement: np.ndarray
    window_s: Optional[Tuple[float, float]] = None


def from_recorder(label: str, rec: Recorder, joint_names: Sequence[str],
                  window_s=None) -> Series:
    """Return the series of an in-memory recording."""
    t = np.array(rec.t_s)
    zmp, nom = np.array(rec.zmp_m).reshape(-1, 2), np.array(rec.zmp_nominal_m).reshape(-1, 2)
    ok = np.all(np.isfinite(zmp), axis=1)
    idx = [JOINT_NAMES.index(n) for n in joint_names]
    q_err = np.array(rec.q_error_rad).reshape(-1, len(JOINT_NAMES))[:, idx]
    rows = rec.hook.log if rec.hook is not None else np.zeros((0, len(LOG_COLUMNS)))
    return Series(label, t[ok], (zmp - nom)[ok], t, q_err, tuple(joint_names),
                  column(rows, 't_s'), column(rows, 'internal_reinforcement'), window_s)


def _by_stamp(msgs) -> Dict[int, object]:
    return {stamp_ns(m.header.stamp): m for _, m in msgs}


def from_bag(path: Path) -> Series:
    """Return the series of a bag (ours, or one recorded from the graph with ros2 bag record).

    The bag's custom data may name the run (`case`), the six joints (`compensation_joints`,
    comma-separated) and the window (`window_start_s`, `window_end_s`); otherwise the label is
    the bag's directory name and the joints those of a left stance.
    """
    msgs, custom = read_bag(path, [topics.ZMP, topics.ZMP_NOMINAL, topics.JOINT_STATES,
                                   topics.TRACKING_REFERENCE, topics.GARIC_REINFORCEMENT])
    both, err = zmp_error_by_stamp((m for _, m in msgs.get(topics.ZMP, [])),
                                   (m for _, m in msgs.get(topics.ZMP_NOMINAL, [])))
    names = tuple(custom['compensation_joints'].split(',')) if 'compensation_joints' in custom \
        else compensation_joints('left')
    js = _by_stamp(msgs.get(topics.JOINT_STATES, []))
    ref = _by_stamp(msgs.get(topics.TRACKING_REFERENCE, []))
    common = sorted(set(js) & set(ref))
    q_err = []
    for s in common:
        q = dict(zip(js[s].name, js[s].position))
        q0 = dict(zip(ref[s].name, ref[s].position))
        q_err.append([q0[n] - q[n] for n in names])
    learn = sorted(_by_stamp(msgs.get(topics.GARIC_REINFORCEMENT, [])).items())
    window = ((float(custom['window_start_s']), float(custom['window_end_s']))
              if 'window_start_s' in custom else None)
    return Series(custom.get('case', Path(path).name), np.array(both) * 1e-9, err,
                  np.array(common) * 1e-9, np.array(q_err).reshape(-1, len(names)), names,
                  np.array([s for s, _ in learn]) * 1e-9,
                  np.array([m.vector.y for _, m in learn]), window)


def plot(series: List[Series], out: Path, title: str = '') -> List[Path]:
    """Write the four figures for `series` into `out`; return their paths."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f for f in FIGURES]
    for axis, path in ((0, paths[0]), (1, paths[1])):
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for s in series:
            ax.plot(s.t_zmp_s, 100 * s.zmp_error_m[:, axis], label=s.label, lw=1)
        _finish(ax, series, f'ZMP error in {"xy"[axis]} [cm]', f'{title} ZMP error, '
                f'{"sagittal (x)" if axis == 0 else "frontal (y)"}')
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
    fig, axes = plt.subplots(2, 3, figsize=(11, 5.5), sharex=True)
    for j, ax in enumerate(axes.flat):
        for s in series:
            if s.joint_error_rad.shape[0]:
                ax.plot(s.t_joint_s, np.degrees(s.joint_error_rad[:, j]), label=s.label, lw=1)
        ax.set_title(series[0].joint_names[j] if series else '', fontsize=9)
        ax.grid(alpha=0.3)
    axes[1, 0].set_ylabel('q0 - q [deg]')
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f'{title} position tracking errors of the compensation joints')
    fig.tight_layout()
    fig.savefig(paths[2], dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for s in series:
        if len(s.t_learning_s):
            ax.plot(s.t_learning_s, s.internal_reinforcement, label=s.label, lw=1)
    _finish(ax, series, 'internal reinforcement r_hat', f'{title} internal reinforcement')
    fig.tight_layout()
    fig.savefig(paths[3], dpi=100)
    plt.close(fig)
    return paths


def _finish(ax, series: List[Series], ylabel: str, title: str) -> None:
    window = next((s.window_s for s in series if s.window_s), None)
    if window:
        ax.axvspan(*window, color='0.9', zorder=0, label='evaluated window')
    ax.set_xlabel('t [s]')
    ax.set_ylabel(ylabel)
    ax.set_title(title.strip(), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
