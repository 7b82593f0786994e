"""The nominal gait: balanced with margin, consistent derivatives, exact IK, cached, stored."""

from concurrent.futures import ThreadPoolExecutor

from biped_control.cli.gait import zmp_margins_m
from biped_control.dynamics import robot_model as dyn
from biped_control.gait import footsteps as fs
from biped_control.gait import nominal as gait_mod
from biped_control.gait.preview_control import preview_gains, track_zmp
from biped_control.study.playback import play_back
import numpy as np
import pytest


@pytest.fixture(scope='module')
def walk():
    return gait_mod.load_or_generate(fs.GaitParams())


def test_ten_steps_of_the_paper_half_step(walk):
    p = fs.GaitParams()
    steps = fs.plan_steps(p)
    assert len(steps) == 10 and all(s.x_to_m - s.x_from_m > 0 for s in steps)
    assert [s.x_to_m for s in steps] == pytest.approx([0.4 * (k + 1) for k in range(10)])
    assert steps[1].touchdown_s - steps[1].liftoff_s == pytest.approx(0.6)
    assert np.mean(walk.sole_left[-1, :1] + walk.sole_right[-1, :1]) / 2 >= 3.6


def test_full_model_zmp_keeps_two_cm_inside_the_support_polygon(walk):
    assert zmp_margins_m(walk).min() >= 0.02


def test_ik_puts_the_soles_and_com_where_planned(walk):
    rm = dyn.RobotModel()
    data = rm.new_data()
    for k in range(0, walk.t.size, 97):
        q = np.concatenate([walk.base_pose[k], walk.q[k]])
        assert np.linalg.norm(dyn.sole_placement(rm, data, q, 'left').translation
                              - walk.sole_left[k]) < 1e-3
        assert np.linalg.norm(dyn.sole_placement(rm, data, q, 'right').translation
                              - walk.sole_right[k]) < 1e-3
        assert np.linalg.norm(dyn.com_position(rm, data, q) - walk.com[k]) < 1e-3


def test_velocities_and_accelerations_match_finite_differences(walk):
    dt = walk.t[1] - walk.t[0]
    qd_fd = (walk.q[2:] - walk.q[:-2]) / (2 * dt)
    qdd_fd = (walk.q[2:] - 2 * walk.q[1:-1] + walk.q[:-2]) / dt**2
    assert np.abs(qd_fd - walk.qd[1:-1]).max() < 2e-3
    # Central differences at 2 ms are themselves O(dt^2): compare relative to the motion.
    assert np.abs(qdd_fd - walk.qdd[1:-1]).max() < 0.02 * np.abs(walk.qdd).max()
    assert np.abs(qd_fd - walk.qd[1:-1]).max() < 0.002 * np.abs(walk.qd).max()


def test_stance_codes_follow_the_schedule(walk):
    p = fs.GaitParams()
    st = fs.plan_steps(p)[0]
    k_swing = int((st.liftoff_s + 0.1) / p.dt_s)
    assert walk.stance[0] == fs.DSP
    assert walk.stance[k_swing] == fs.RIGHT          # the left foot swings first
    assert set(np.unique(walk.stance)) == {fs.DSP, fs.LEFT, fs.RIGHT}


def test_swing_trajectory_derivatives_and_soft_touchdown():
    p = fs.GaitParams(steps=2)
    t = fs.sample_times(p)
    steps = fs.plan_steps(p)
    pos, vel, acc = fs.sole_trajectories(t, steps, p)['left']
    assert np.abs(np.gradient(pos[:, 0], t) - vel[:, 0]).max() < 0.02
    assert np.abs(np.gradient(pos[:, 2], t) - vel[:, 2]).max() < 0.01
    assert np.abs(np.gradient(vel[:, 2], t) - acc[:, 2]).max() < 0.5
    td = int(round(steps[0].touchdown_s / p.dt_s))
    assert pos[:, 2].max() == pytest.approx(p.swing_clearance_m, rel=1e-3)
    assert np.abs(vel[td - 1]).max() < 1e-3 and pos[td, 2] == 0.0


def test_preview_servo_tracks_a_zmp_shift_and_settles():
    gains = preview_gains(0.005, 0.814)
    t = np.arange(1000) * 0.005
    ref = 0.1 * fs.smoothstep((t - 2.0) / 0.3)       # a 10 cm shift in 0.3 s at t = 2 s
    x = track_zmp(gains, ref, np.zeros(3))
    zmp = x @ gains.c
    assert np.abs(zmp - ref).max() < 0.005             # the preview anticipates the shift
    assert abs(x[-1, 0] - 0.1) < 1e-3 and abs(x[-1, 1]) < 1e-3
    assert abs(gains.g_p[-1]) < 0.05 * abs(gains.g_p[0])


def test_gait_file_round_trip_and_bad_files(walk, tmp_path):
    path = tmp_path / 'g.npz'
    walk.save(path)
    back = gait_mod.NominalGait.load(path)
    for name in gait_mod.FIELDS:
        assert np.array_equal(getattr(back, name), getattr(walk, name)), name
    assert back.params['step_length_m'] == 0.40
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files if k != 'qdd'}
    np.savez(tmp_path / 'missing.npz', **arrays)
    with pytest.raises(ValueError, match='missing'):
        gait_mod.NominalGait.load(tmp_path / 'missing.npz')
    arrays['qdd'] = walk.qdd
    arrays['joint_names'] = np.array(['a'] * 18)
    np.savez(tmp_path / 'names.npz', **arrays)
    with pytest.raises(ValueError, match='joints'):
        gait_mod.NominalGait.load(tmp_path / 'names.npz')


def test_cache_is_keyed_by_the_parameters(tmp_path, monkeypatch, capsys):
    p = fs.GaitParams(steps=1)
    assert gait_mod.cache_key(p) != gait_mod.cache_key(fs.GaitParams(steps=2))
    first = gait_mod.load_or_generate(p, tmp_path)
    files = list(tmp_path.glob('gait-*.npz'))
    assert len(files) == 1

    def no_generation(_):
        raise AssertionError('regenerated although cached')
    monkeypatch.setattr(gait_mod, 'generate', no_generation)
    again = gait_mod.load_or_generate(p, tmp_path)
    assert np.array_equal(again.q, first.q)
    files[0].write_bytes(b'not an npz file')
    monkeypatch.undo()
    regenerated = gait_mod.load_or_generate(p, tmp_path)
    assert np.array_equal(regenerated.q, first.q)
    assert 'regenerating' in capsys.readouterr().out


def test_processes_caching_the_same_gait_at_once_do_not_collide(tmp_path):
    # Parallel trials on an empty cache all write the same gait file at the same time.
    walk = gait_mod.load_or_generate(fs.GaitParams(steps=1), tmp_path)
    path = tmp_path / 'shared.npz'
    with ThreadPoolExecutor(max_workers=4) as pool:
        list(pool.map(lambda _: walk.save(path), range(8)))
    assert np.array_equal(gait_mod.NominalGait.load(path).q, walk.q)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [path.name, *(p.name for p in tmp_path.glob('gait-*.npz'))])     # no temporary left


def test_unreachable_gait_fails_loudly():
    with pytest.raises(ValueError, match='IK failed'):
        gait_mod.generate(fs.GaitParams(steps=1, com_height_m=0.95), corrections=0)


def test_support_margin_of_known_points():
    left, right = np.array([0.0, 0.09]), np.array([0.0, -0.09])
    assert fs.support_margin(left, fs.LEFT, left, right) == pytest.approx(0.06)
    assert fs.support_margin(left + [0.1, 0.0], fs.LEFT, left, right) == pytest.approx(0.01)
    assert fs.support_margin(left + [0.0, -0.1], fs.LEFT, left, right) == pytest.approx(-0.04)
    # Double support: the hull of both soles; its centre is 0.11 m from the front and back.
    assert fs.support_margin(np.zeros(2), fs.DSP, left, right) == pytest.approx(0.11)


@pytest.mark.slow
def test_position_servo_playback_walks_all_ten_steps(walk):
    # Issue 3's independent check of the nominal: Bullet's own position servo, no project
    # controller, soles with a rubber sole's compliance (playback.PLAYBACK_SOLE): all 10 steps
    # and the sole-wrench ZMP within 3 cm RMS of the nominal.
    res = play_back(walk)
    assert res.fell_at_s is None
    assert res.steps_completed == 10
    assert res.distance_m >= 3.6
    assert res.rms_zmp_error_m <= 0.03


def test_playback_reference_is_the_nominal_at_every_physics_step():
    from biped_control.study.playback import _sample
    t = np.array([0.0, 0.002, 0.004])
    values = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 7.0]])
    out = _sample(t, values, np.array([0.001, 0.002, 0.003]))
    assert np.allclose(out, [[1.0, 2.0], [2.0, 3.0], [3.0, 5.0]])


@pytest.mark.parametrize('args', [['--servo-gain', '0'], ['--servo-gain', '1.5'],
                                  ['--solver-iterations', '0'], ['--steps', '0'],
                                  ['--sole-stiffness', '-1'], ['--sole-damping', '-1']])
def test_gait_command_refuses_bad_arguments(args, capsys):
    from biped_control.cli.gait import main
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2 and 'must be' in capsys.readouterr().err
