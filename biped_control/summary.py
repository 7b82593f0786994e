"""summary.md from the experiment's summary.json content: the tables a reader looks at first."""

from typing import Optional

from biped_control.study import ASTRAY_DEG

CASE_NAMES = {'tracking': '(i) tracking only', 'fuzzy': '(ii-a) tracking + fuzzy, no learning',
              'garic': '(ii-b) tracking + trained GARIC'}


def _cm(v: Optional[float]) -> str:
    return '-' if v is None else f'{100 * v:.2f}'


def _m(v: Optional[float]) -> str:
    return '-' if v is None else f'{v:.2f}'


def markdown(summary: dict) -> str:
    """Return the report's summary.md text."""
    s = summary['settings']
    lines = ['# Experiment summary', '',
             f"Held-out `paper_half_step`: seeds 0-{s['eval_seeds'] - 1}, slope "
             f"{s['slope_deg'][0]:g} deg sagittal / {s['slope_deg'][1]:g} deg frontal, initial "
             f"deviations uniform in +/- {s['deviation_max_deg']:g} deg on every joint. "
             f"Walks: {s['walk_steps']} steps. GARIC: {summary['weights']}. "
             f"Run time {summary['elapsed_s']:.0f} s.", '',
             '| case | mean RMS ZMP error x [cm] | y [cm] | max [cm] | falls / trials '
             '| ended astray | walk flat [m] | walk slope [m] |',
             '| --- | --- | --- | --- | --- | --- | --- | --- |']
    for case, c in summary['cases'].items():
        lines.append(f"| {CASE_NAMES.get(case, case)} | {_cm(c['rms_zmp_x_m'])} | "
                     f"{_cm(c['rms_zmp_y_m'])} | {_cm(c['max_zmp_m'])} | "
                     f"{c['falls']} / {c['trials']} | {c.get('ended_astray', '-')} | "
                     f"{_m(c.get('walk_distance_flat_m'))} | "
                     f"{_m(c.get('walk_distance_slope_m'))} |")
    lines += ['', "RMS over each trial's evaluated window up to a fall, averaged over the trials "
              'that have ZMP samples in it; max over all trials. "Ended astray": did not fall but '
              f'ended the window with a joint more than {ASTRAY_DEG:g} deg from its '
              'reference.', '']
    for run, by_case in summary['extra'].items():
        seeds = next(iter(by_case.values()), {}).get('seeds')
        lines += [f'## {run}', '']
        if seeds is not None:
            lines += [f"{len(seeds)} seeds: {', '.join(map(str, seeds)) or 'none'}", '']
        lines += ['| case | RMS ZMP error x [cm] | y [cm] | max [cm] | falls / trials '
                  '| distance [m] | RMS joint errors of the 6 compensation joints [deg] |',
                  '| --- | --- | --- | --- | --- | --- | --- |']
        for case, c in by_case.items():
            joints = c.get('rms_joint_error_deg')
            lines.append(f"| {CASE_NAMES.get(case, case)} | {_cm(c['rms_zmp_x_m'])} | "
                         f"{_cm(c['rms_zmp_y_m'])} | {_cm(c['max_zmp_m'])} | "
                         f"{c['falls']} / {c['trials']} | {_m(c.get('distance_m'))} | "
                         f"{', '.join(f'{v:.2f}' for v in joints) if joints else '-'} |")
        lines.append('')
    return '\n'.join(lines)
