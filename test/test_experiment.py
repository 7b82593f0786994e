"""The main job end to end (`biped_experiment --quick`), and `biped_report` on its bags."""

import json

from biped_control.cli.experiment import main as experiment_main
from biped_control.cli.report import main as report_main
from biped_control.study import cases as study
from biped_control.study import report
from biped_control.study.experiment import Experiment, labels, MODES, Settings, WALKS
import numpy as np
import pytest

pytestmark = pytest.mark.slow

KEYS = {'rms_zmp_x_m', 'rms_zmp_y_m', 'max_zmp_m', 'falls', 'trials', 'min_margin_m',
        'mean_min_margin_m'} | {f'walk_distance_{w}_m' for w in WALKS}
LABELS = [label for label, _, _ in labels()]


@pytest.fixture(scope='module')
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp('report')
    assert experiment_main(['--quick', '--report', str(out), '--video']) == 0
    return out


def test_quick_run_writes_every_figure_and_the_summary(quick_report, capsys):
    for sub in ('', 'walk_slope'):
        for name in report.FIGURES:
            assert (quick_report / sub / name).stat().st_size > 5000, (sub, name)
    for mode in MODES:
        assert (quick_report / f'training_{mode}' / 'learning_curve.png').is_file()
    assert (quick_report / 'walk_slope.gif').stat().st_size > 10_000
    summary = json.loads((quick_report / 'summary.json').read_text())
    assert set(summary['cases']) == set(LABELS)
    for case in LABELS:
        assert KEYS <= set(summary['cases'][case])
        assert summary['cases'][case]['trials'] == Settings.quick().eval_seeds
        c = summary['cases'][case]
        assert 0 <= c['ended_astray'] <= c['trials'] - c['falls']
    md = (quick_report / 'summary.md').read_text()
    assert '(ii-b) trained GARIC, posture' in md and 'ended astray' in md
    assert 'least margin' in md and '## walk_frontal_5deg' in md


def test_a_trial_that_falls_is_not_astray_and_ten_degrees_is_the_line():
    assert study.ended_astray(None, np.radians(10.5))
    assert not study.ended_astray(None, np.radians(9.5))
    assert not study.ended_astray(1.2, np.radians(80.0))


def test_summary_numbers_match_the_bags(quick_report):
    summary = json.loads((quick_report / 'summary.json').read_text())
    for case in LABELS:
        s = report.from_bag(quick_report / 'bags' / f'walk_slope_{case}')
        lo, hi = s.window_s
        mask = (s.t_zmp_s >= lo - 1e-9) & (s.t_zmp_s <= hi + 1e-9)
        rms = np.sqrt(np.mean(s.zmp_error_m[mask] ** 2, axis=0))
        got = summary['extra']['walk_slope'][case]
        assert rms == pytest.approx([got['rms_zmp_x_m'], got['rms_zmp_y_m']], rel=1e-9)
        assert got['max_zmp_m'] == pytest.approx(np.max(np.abs(s.zmp_error_m[mask])))


def test_biped_report_redraws_the_figures_from_the_bags(quick_report, tmp_path):
    bags = [str(quick_report / 'bags' / f'half_step_no_deviation_{c}') for c in LABELS]
    assert report_main(bags + ['--out', str(tmp_path)]) == 0
    for name in report.FIGURES:
        assert (tmp_path / name).stat().st_size > 5000


def test_biped_report_refuses_what_is_not_a_bag(tmp_path):
    with pytest.raises(SystemExit):
        report_main([str(tmp_path)])


def test_a_second_run_reuses_the_weights_and_says_so(quick_report):
    for mode in MODES:
        path, how = Experiment(quick_report, Settings.quick()).weights(mode)
        assert path == quick_report / f'garic_weights_{mode}.npz' and how.startswith('reused')
