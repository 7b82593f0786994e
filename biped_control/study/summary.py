"""summary.md from the experiment's summary.json content: the tables a reader looks at first."""

from typing import Optional

from biped_control.study.cases import ASTRAY_DEG

CASE_NAMES = {'tracking': '(i) tracking only',
              'fuzzy_posture': '(ii-a) fuzzy, no learning, posture',
              'garic_posture': '(ii-b) trained GARIC, posture',
              'fuzzy_additive': '(ii-a) fuzzy, no learning, additive',
              'garic_additive': '(ii-b) trained GARIC, additive'}


def _cm(v: Optional[float]) -> str:
    return '-' if v is None else f'{100 * v:.2f}'


def _m(v: Optional[float]) -> str:
    return '-' if v is None else f'{v:.2f}'


def _weights(w) -> str:
    return '; '.join(f'{k}: {v}' for k, v in w.items()) if isinstance(w, dict) else str(w)


def _workers(n) -> str:
    """Return where the jobs ran: n worker processes, or the name of the pool given."""
    if isinstance(n, str):
        return f' on a {n}'
    return f' with {n} worker processes' if n > 1 else ''


def _machine(machine: Optional[dict]) -> str:
    """Return ' on <cpu> (OpenBLAS <core> kernels, numpy <version>)', or '' if unrecorded."""
    if not machine:
        return ''
    return (f" on {machine.get('cpu') or machine.get('machine')} (OpenBLAS "
            f"{machine.get('openblas_core') or 'unknown'} kernels, numpy {machine.get('numpy')})")


def markdown(summary: dict) -> str:
    """Return the report's summary.md text."""
    s = summary['settings']
    lines = ['# Experiment summary', '',
             f"Held-out `paper_half_step`: seeds 0-{s['eval_seeds'] - 1}, slope "
             f"{s['slope_deg'][0]:g} deg sagittal / {s['slope_deg'][1]:g} deg frontal, initial "
             f"deviations uniform in +/- {s['deviation_max_deg']:g} deg on every joint. "
             f"Walks: {s['walk_steps']} steps. GARIC: {_weights(summary['weights'])}. "
             f"Run time {summary['elapsed_s']:.0f} s"
             f"{_workers(summary.get('workers', 1))}{_machine(summary.get('machine'))}.", '',
             '| case | mean RMS ZMP error x [cm] | y [cm] | max [cm] | least margin [cm] '
             '| mean least margin [cm] | falls / trials | ended astray | walk flat [m] '
             '| walk slope [m] | walk 5 deg frontal [m] | walk 5 deg sagittal [m] |',
             '| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |']
    for case, c in summary['cases'].items():
        lines.append(f"| {CASE_NAMES.get(case, case)} | {_cm(c['rms_zmp_x_m'])} | "
                     f"{_cm(c['rms_zmp_y_m'])} | {_cm(c['max_zmp_m'])} | "
                     f"{_cm(c.get('min_margin_m'))} | {_cm(c.get('mean_min_margin_m'))} | "
                     f"{c['falls']} / {c['trials']} | {c.get('ended_astray', '-')} | "
                     f"{_m(c.get('walk_distance_flat_m'))} | "
                     f"{_m(c.get('walk_distance_slope_m'))} | "
                     f"{_m(c.get('walk_distance_frontal_5deg_m'))} | "
                     f"{_m(c.get('walk_distance_sagittal_5deg_m'))} |")
    lines += ['', "RMS over each trial's evaluated window up to a fall, averaged over the trials "
              'that have ZMP samples in it; max over all trials (the error to a time-indexed '
              'nominal: a late or early touchdown makes it large while the ZMP stays inside the '
              'feet). Least margin: the smallest distance of the measured ZMP inside the support '
              "polygon (the loaded soles' convex hull; negative outside) over the window, the "
              "least over all trials and the mean of each trial's least. 'Ended astray': did "
              f'not fall but ended the window with a joint more than {ASTRAY_DEG:g} deg from its '
              'reference. Walk distances: base travel along x (about 3.8 m for 10 steps; '
              'less: a fall).', '']
    for run, by_case in summary['extra'].items():
        seeds = next(iter(by_case.values()), {}).get('seeds')
        lines += [f'## {run}', '']
        if seeds is not None:
            lines += [f"{len(seeds)} seeds: {', '.join(map(str, seeds)) or 'none'}", '']
        lines += ['| case | RMS ZMP error x [cm] | y [cm] | max [cm] | least margin [cm] '
                  '| falls / trials | distance [m] '
                  '| RMS errors to the nominal of the 6 compensation joints [deg] |',
                  '| --- | --- | --- | --- | --- | --- | --- | --- |']
        for case, c in by_case.items():
            joints = c.get('rms_joint_error_deg')
            lines.append(f"| {CASE_NAMES.get(case, case)} | {_cm(c['rms_zmp_x_m'])} | "
                         f"{_cm(c['rms_zmp_y_m'])} | {_cm(c['max_zmp_m'])} | "
                         f"{_cm(c.get('min_margin_m'))} | "
                         f"{c['falls']} / {c['trials']} | {_m(c.get('distance_m'))} | "
                         f"{', '.join(f'{v:.2f}' for v in joints) if joints else '-'} |")
        lines.append('')
    return '\n'.join(lines)
