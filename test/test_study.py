"""The in-process study: cases, the compensator in the trial loop, and `biped_train`."""

import csv

from biped_control.cli.train import main as train_main
from biped_control.gait import scenarios
from biped_control.garic import weights as garic_weights
from biped_control.study import cases as study
from biped_control.study import training
from biped_control.study.garic_trials import LOG_COLUMNS
import numpy as np
import pytest

SLOPE = (3.0, 2.0)


@pytest.fixture(scope='module')
def half_step():
    return scenarios.build('paper_half_step', slope_sagittal_deg=SLOPE[0],
                           slope_frontal_deg=SLOPE[1])


@pytest.mark.slow
def test_the_fuzzy_compensator_lowers_the_frontal_zmp_error_on_the_slope(half_step):
    rules = study.load_rules()
    tracking = study.run('tracking', half_step, SLOPE, 0, None)
    fuzzy = study.run('fuzzy', half_step, SLOPE, 0, study.make_compensator('fuzzy', rules, 0))
    assert not tracking.fell and not fuzzy.fell
    print(f'RMS ZMP error, tracking {100 * tracking.rms_zmp_m} cm, fuzzy {100 * fuzzy.rms_zmp_m}')
    assert fuzzy.rms_zmp_m[1] < tracking.rms_zmp_m[1]
    assert fuzzy.rms_zmp_m[0] < 1.05 * tracking.rms_zmp_m[0]
    # The learning signals cover the trial, one row per control period with a loaded sole.
    assert fuzzy.learning.shape[1] == len(LOG_COLUMNS) and len(fuzzy.learning) > 1000
    assert len(tracking.learning) == 0
    assert fuzzy.joint_error_rad.shape == (len(fuzzy.t_s), 6)
    assert fuzzy.compensation_joints[0] == f'{half_step.stance_at_perturbation()[0]}_ankle_roll'


def test_cases_are_checked():
    with pytest.raises(ValueError, match='case'):
        study.make_compensator('pid', study.load_rules(), 0)
    with pytest.raises(ValueError, match='weights'):
        study.make_compensator('garic', study.load_rules(), 0)


@pytest.mark.slow
def test_biped_train_writes_weights_and_a_curve_and_resumes(tmp_path, capsys):
    weights, out = tmp_path / 'w.npz', tmp_path / 'train'
    args = ['--weights', str(weights), '--out', str(out), '--deviation-max-deg', '2']
    assert train_main(['--trials', '2'] + args) == 0
    assert weights.is_file() and (out / 'learning_curve.png').is_file()
    assert train_main(['--trials', '1'] + args) == 0
    assert 'resuming' in capsys.readouterr().out
    with open(out / 'learning_curve.csv', encoding='utf-8') as f:
        rows = list(csv.DictReader(f))
    assert [int(r['trial']) for r in rows] == [0, 1, 2]
    assert [int(r['seed']) for r in rows] == [1000, 1001, 1002]
    assert all(np.isfinite(float(r['rms_zmp_x_m'])) for r in rows)
    # The trained weights load into the evaluation's 'garic' case.
    assert study.make_compensator('garic', study.load_rules(), 0, weights) is not None


def test_biped_train_refuses_a_curve_without_its_weights(tmp_path, capsys):
    out = tmp_path / 'train'
    out.mkdir()
    header = ','.join(training.CURVE_COLUMNS)
    (out / 'learning_curve.csv').write_text(
        f'{header}\n0,1000,deviation_on,0.1,0.05,0.3,,0.0,0\n', encoding='utf-8')
    assert train_main(['--trials', '1', '--weights', str(tmp_path / 'none.npz'),
                       '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert 'no weights file' in err and '--fresh' in err
    (tmp_path / 'bad.npz').write_bytes(b'garbage')
    with pytest.raises(garic_weights.WeightsError):
        study.make_compensator('garic', study.load_rules(), 0, tmp_path / 'bad.npz')


def test_biped_train_will_not_continue_a_curve_of_other_trials_or_a_corrupt_one(tmp_path, capsys):
    out = tmp_path / 'train'
    out.mkdir()
    curve = out / 'learning_curve.csv'
    header = ','.join(training.CURVE_COLUMNS)
    args = ['--trials', '1', '--weights', str(tmp_path / 'w.npz'), '--out', str(out)]
    for text, says in (
            (f'{header}\n0,1000,whole,0.1,0.05,0.3,,0.0,0\n', "span ['whole']"),
            ('trial,seed\n0,1000\n', 'not a learning curve'),
            (f'{header}\n0,1000,deviation_on,lots,0.05,0.3,,0.0,0\n', 'not a number')):
        curve.write_text(text, encoding='utf-8')
        assert train_main(args) == 2
        err = capsys.readouterr().err
        assert says in err and '--fresh' in err, err
        assert curve.read_text(encoding='utf-8') == text           # left as it was
