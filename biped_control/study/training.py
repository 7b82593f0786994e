"""GARIC training on repeated in-process trials: the learning curve, resumable (`biped_train`).

Each trial is a scenario (default `paper_half_step`) on the slope, with initial deviations of
seed B + k; the learner keeps its weights from trial to trial. A trial of a scenario with a
deviation is its half-step: the walk before the deviation is walked once, by the initial rule
base with learning off, and every trial resumes from there with the learner in charge
(`shared_walk_in.SharedWalkIn`); a scenario without one (`walk`) is run whole
(`trials.run_trial`). After every trial the weights are saved (atomically) and a row is appended
to DIR/learning_curve.csv; a rerun continues from both unless `fresh`. DIR/learning_curve.png
plots the curve.
"""

import csv
from pathlib import Path
import time
from typing import List, Optional

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.garic import weights as garic_weights
from biped_control.study import cases as study
from biped_control.study.garic_trials import column
from biped_control.study.shared_walk_in import SharedWalkIn
import numpy as np

#: `span`: what a trial's row covers, 'deviation_on' (a half-step, resumed from the shared
#: walk-in at its deviation) or 'whole' (the trial from its start).
CURVE_COLUMNS = ('trial', 'seed', 'span', 'rms_zmp_x_m', 'rms_zmp_y_m', 'max_zmp_m',
                 'fell_at_s', 'mean_internal_reinforcement', 'failures')


class CurveError(ValueError):
    """A learning curve that a rerun cannot continue (the message says why)."""


def read_curve(path: Path, span: Optional[str] = None) -> List[dict]:
    """Return the rows of a learning-curve CSV (empty if there is none).

    Raises:
        CurveError: if the file is not a curve of this layout, or (with `span`) holds rows
            whose trials cover another span: continuing it would mix two meanings in one curve.
    """
    if not path.is_file():
        return []
    with open(path, newline='', encoding='utf-8') as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        header = tuple(reader.fieldnames or ())
    if header != CURVE_COLUMNS:
        raise CurveError(f'{path} is not a learning curve of this version (columns '
                         f'{list(header)}, expected {list(CURVE_COLUMNS)}); pass --fresh to '
                         'start over')
    try:
        for r in rows:
            for name in CURVE_COLUMNS:
                if name == 'span' or (name == 'fell_at_s' and r[name] == ''):
                    continue                  # a word; an empty fall time: no fall
                float(r[name])
    except (TypeError, ValueError) as e:
        raise CurveError(f'{path}: a row that is not a number ({e}); pass --fresh to start '
                         'over') from e
    other = sorted({r['span'] for r in rows} - {span}) if span else []
    if other:
        raise CurveError(f'{path} holds trials of span {other}, this run trains on {span!r} '
                         'trials; pass --fresh (or another --out) to start a new curve')
    return rows


def plot_curve(rows: List[dict], path: Path) -> None:
    """Write the learning curve (RMS ZMP error per trial, mean r_hat) as a PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    k = [int(r['trial']) for r in rows]
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for col, label in (('rms_zmp_x_m', 'x'), ('rms_zmp_y_m', 'y')):
        a.plot(k, [100 * float(r[col]) for r in rows], '.-', label=label)
    a.set_ylabel('RMS ZMP error [cm]')
    a.legend()
    b.plot(k, [float(r['mean_internal_reinforcement']) for r in rows], '.-')
    b.set_ylabel('mean internal reinforcement')
    b.set_xlabel('training trial')
    fig.suptitle('GARIC training')
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def train(trials: int, weights: Path, out: Path, fresh: bool = False,
          scenario: str = 'paper_half_step', deviation_max_deg: float = 10.0,
          slope=(3.0, 2.0), seed_base: int = 1000, rules: Optional[Path] = None,
          progress=print, compensation: str = 'posture',
          params: Optional[comp.CompensatorParams] = None) -> List[dict]:
    """Train for `trials` more trials; return every row of the learning curve.

    `params` (default: the node's defaults in the `compensation` mode) sets the learner's
    limits and reinforcement.
    """
    out.mkdir(parents=True, exist_ok=True)
    curve = out / 'learning_curve.csv'
    params = params or comp.CompensatorParams(compensation=compensation)
    config = study.load_rules(rules, params.compensation)
    learner = comp.from_config(config, params, seed=seed_base, learning=True)
    probe = scenarios.build(scenario, seed=seed_base, deviation_max_deg=deviation_max_deg,
                            slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1])
    span = 'deviation_on' if probe.perturb_at_s is not None else 'whole'
    rows = [] if fresh else read_curve(curve, span)
    if rows and not weights.is_file():
        raise garic_weights.WeightsError(
            f'{curve} has {len(rows)} trials but there is no weights file {weights}; '
            'pass --fresh to start over')
    if not fresh and weights.is_file():
        garic_weights.load(learner.garic, weights)
        progress(f'resuming from {weights} after {len(rows)} trials')
    if fresh and curve.exists():
        curve.unlink()
    start = len(rows)
    builds = [scenarios.build(scenario, seed=seed_base + k, deviation_max_deg=deviation_max_deg,
                              slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1])
              for k in range(start, start + trials)]
    walk_in = None
    if builds and span == 'deviation_on':
        walk_in = SharedWalkIn('garic', builds[0], slope, comp.from_config(
            config, params, seed=seed_base, learning=False))
    try:
        for k, sc in zip(range(start, start + trials), builds):
            t0 = time.monotonic()
            res = (study.train_trial(learner, sc, slope, seed_base + k) if walk_in is None
                   else walk_in.trial(sc, seed_base + k, learner=learner.garic))
            rows.append(record(res, k, sc, span, weights, curve, learner))
            progress(f'trial {k + 1}/{start + trials}: RMS ZMP error x '
                     f'{100 * res.rms_zmp_m[0]:.2f} cm, y {100 * res.rms_zmp_m[1]:.2f} cm, '
                     f"{'fell at %.2f s' % res.fell_at_s if res.fell else 'no fall'}, "
                     f'mean r_hat {float(rows[-1]["mean_internal_reinforcement"]):+.4f} '
                     f'({time.monotonic() - t0:.1f} s)')
    finally:
        if walk_in is not None:
            walk_in.close()
    if rows:
        plot_curve(rows, out / 'learning_curve.png')
    return rows


def record(res: study.TrialResult, k: int, sc: scenarios.Scenario, span: str, weights: Path,
           curve: Path, learner: comp.ZmpCompensator) -> dict:
    """Save the weights after trial `k`, append its row to the curve; return the row.

    The mean internal reinforcement and the failures are those of the trial's window (a
    half-step: from the deviation on, where the learner learns).
    """
    log = res.learning[column(res.learning, 't_s') >= sc.window_s[0] - 1e-9]
    r_hat = column(log, 'internal_reinforcement') if len(log) else np.zeros(1)
    row = {'trial': k, 'seed': res.seed, 'span': span, 'rms_zmp_x_m': res.rms_zmp_m[0],
           'rms_zmp_y_m': res.rms_zmp_m[1], 'max_zmp_m': res.max_zmp_m,
           'fell_at_s': '' if res.fell_at_s is None else res.fell_at_s,
           'mean_internal_reinforcement': float(np.mean(r_hat)),
           'failures': int(column(log, 'failure').sum())}
    garic_weights.save(learner.garic, weights)
    new_file = not curve.is_file()
    with open(curve, 'a', newline='', encoding='utf-8') as f:
        w = csv.DictWriter(f, CURVE_COLUMNS)
        if new_file:
            w.writeheader()
        w.writerow(row)
    return {c: str(row[c]) for c in CURVE_COLUMNS}
