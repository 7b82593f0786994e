"""Why the posture law's damping falls with the command: flat, slope and steep walks per law.

    .venv/bin/python bench/posture_damping.py [--laws 400:inf 1000:3 ...] [--spectrum]

Runs tracking + the untrained fuzzy compensator in posture mode, in-process, for each damping
law `D:M_k` (D(M) = D / (1 + |M| / M_k); `inf` is the linear law of constant D) on the 10-step
walks (flat, 3/2 deg, 5 and 6 deg frontal, 5 deg sagittal) and prints a Markdown table of
RMS ZMP errors (or the fall time). With --spectrum it also splits the flat walk's lateral
error into frequency bands for tracking alone and for each law: the stride's fundamental
(1 / 1.5 s) is where the posture loop amplifies the gait's own error.
"""

import argparse
import math

from biped_control.gait import scenarios
from biped_control.garic import compensator as comp
from biped_control.garic.posture import PostureParams
from biped_control.study import cases as study
from biped_control.study import trials
from biped_control.study.cases import Recorder
from biped_control.study.garic_trials import CompensatorHook
import numpy as np

WALKS = (('flat', 0.0, 0.0), ('3/2 deg', 3.0, 2.0), ('5 deg frontal', 0.0, 5.0),
         ('6 deg frontal', 0.0, 6.0), ('5 deg sagittal', 5.0, 0.0))
BANDS_HZ = ((0.0, 0.1), (0.1, 0.5), (0.5, 0.8), (0.8, 1.6), (1.6, 3.0), (3.0, 10.0),
            (10.0, 250.0))


def compensator(law):
    """Return the untrained posture compensator for a (D, M_k) law, or None for tracking."""
    if law is None:
        return None
    d, knee = law
    params = comp.CompensatorParams(posture=PostureParams(damping_n_s=d, damping_knee_nm=knee))
    return comp.from_config(study.load_rules(compensation='posture'), params, learning=False)


def lateral_error_m(law):
    """Return (t [s], lateral ZMP error [m]) of the flat walk's window."""
    sc = scenarios.build('walk')
    c = compensator(law)
    rec = Recorder(None if c is None else CompensatorHook.for_trial(c, sc.gait), None)
    trials.run_trial(sc, slope=(0.0, 0.0), compensator=rec)
    t = np.array(rec.t_s)
    mask = (t >= sc.window_s[0]) & (t <= sc.window_s[1])
    err = np.array(rec.zmp_m).reshape(-1, 2) - np.array(rec.zmp_nominal_m).reshape(-1, 2)
    return t[mask], err[mask, 1]


def band_rms_cm(t, e):
    """Return the RMS [cm] of `e` in each of `BANDS_HZ` (one-sided spectrum, mean in band 0)."""
    amp = np.abs(np.fft.rfft(e)) / len(e) * 2.0
    f = np.fft.rfftfreq(len(e), t[1] - t[0])
    return [100 * math.sqrt(np.sum(amp[(f >= a) & (f < b)] ** 2) / 2.0) for a, b in BANDS_HZ]


def parse_law(text):
    """Return (D, M_k) from 'D:M_k'."""
    d, knee = text.split(':')
    return float(d), float(knee)


def main() -> None:
    """Print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--laws', nargs='+', default=['400:inf', '600:inf', '1000:3'])
    ap.add_argument('--spectrum', action='store_true')
    args = ap.parse_args()
    laws = [None] + [parse_law(x) for x in args.laws]
    names = ['tracking alone'] + [f'D = {d:g} N s, M_k = {k:g} N m' for d, k in laws[1:]]
    print('| law | ' + ' | '.join(w[0] for w in WALKS) + ' |')
    print('| --- |' + ' --- |' * len(WALKS))
    for name, law in zip(names, laws):
        cells = []
        for _, sag, front in WALKS:
            sc = scenarios.build('walk', slope_sagittal_deg=sag, slope_frontal_deg=front)
            res = study.run('tracking' if law is None else 'fuzzy', sc, (sag, front), 0,
                            compensator(law))
            rms = 100 * np.asarray(res.rms_zmp_m)
            cells.append(f'{rms[0]:.3f} / {rms[1]:.3f}' if res.fell_at_s is None
                         else f'falls at {res.fell_at_s:.2f} s')
        print(f'| {name} | ' + ' | '.join(cells) + ' |', flush=True)
    if args.spectrum:
        print('\nFlat walk, lateral ZMP error by band [cm RMS]:\n')
        print('| law | mean | ' + ' | '.join(f'{a:g}-{b:g} Hz' for a, b in BANDS_HZ) + ' |')
        print('| --- | --- |' + ' --- |' * len(BANDS_HZ))
        for name, law in zip(names, laws):
            t, e = lateral_error_m(law)
            cells = [f'{100 * e.mean():.3f}'] + [f'{x:.3f}' for x in band_rms_cm(t, e - e.mean())]
            print(f'| {name} | ' + ' | '.join(cells) + ' |', flush=True)


if __name__ == '__main__':
    main()
