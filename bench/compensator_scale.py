"""How large the fuzzy compensator's output may be: the 10-step walk on the 3/2 deg slope.

    .venv/bin/python bench/compensator_scale.py [--scales 1 2 10] [--compensation additive]
        [--slope SAG FRONT]

Runs tracking + the fuzzy compensator (no learning; the mode's rule base, for the paper's
additive mode config/garic_biped.yaml) with every consequent label multiplied by each scale,
in-process, and prints a Markdown table (fall time, RMS ZMP error over the walk). Tracking
alone is the first row.
"""

import argparse

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.study import cases as study
import numpy as np

SLOPE = (3.0, 2.0)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--scales', type=float, nargs='+', default=[1.0, 2.0, 10.0])
    ap.add_argument('--compensation', choices=comp.COMPENSATIONS, default='additive')
    ap.add_argument('--slope', type=float, nargs=2, default=SLOPE)
    args = ap.parse_args()
    slope = tuple(args.slope)
    sc = scenarios.build('walk', slope_sagittal_deg=slope[0], slope_frontal_deg=slope[1])
    rules = study.load_rules(compensation=args.compensation)
    params = comp.CompensatorParams(compensation=args.compensation)
    print('| compensator | fell at [s] | RMS ZMP err x / y [cm] (until a fall) |')
    print('| --- | --- | --- |')
    for scale in [None] + list(args.scales):
        c = (None if scale is None
             else comp.from_config(rules, params, learning=False, output_scale=scale))
        res = study.run('tracking' if c is None else 'fuzzy', sc, slope, 0, c)
        rms = 100 * np.asarray(res.rms_zmp_m)
        name = 'none (tracking alone)' if scale is None else f'fuzzy, consequents x {scale:g}'
        fell = '-' if res.fell_at_s is None else f'{res.fell_at_s:.2f}'
        print(f'| {name} | {fell} | {rms[0]:.2f} / {rms[1]:.2f} |', flush=True)


if __name__ == '__main__':
    main()
