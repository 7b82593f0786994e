"""Trials in worker processes give what a serial run gives, bit for bit, in the same order."""

from concurrent.futures import ThreadPoolExecutor
import importlib.util
import math
import socket

from biped_control.study import parallel, ray_pool
from biped_control.study.jobs import run_job, TrialJob
from biped_control.study.report import from_bag
import numpy as np
import pytest

SLOPE = {'slope_sagittal_deg': 3.0, 'slope_frontal_deg': 2.0}


def test_results_come_back_in_the_order_of_the_jobs():
    jobs = [9.0, 1.0, 4.0, 16.0, 0.25]
    assert list(parallel.map_ordered(math.sqrt, jobs, workers=2)) == [3.0, 1.0, 2.0, 4.0, 0.5]
    assert list(parallel.map_ordered(math.sqrt, jobs, workers=1)) == [3.0, 1.0, 2.0, 4.0, 0.5]


@pytest.mark.parametrize('bad', [0, -2, 1.5, True, '2'])
def test_a_bad_worker_count_is_refused(bad):
    with pytest.raises(ValueError, match='workers'):
        list(parallel.map_ordered(math.sqrt, [1.0, 4.0], workers=bad))


def test_any_executor_with_an_ordered_map_runs_the_jobs():
    with ThreadPoolExecutor(max_workers=3) as pool:
        assert list(parallel.map_ordered(math.sqrt, [4.0, 9.0], executor=pool)) == [2.0, 3.0]


def test_an_error_in_a_worker_reaches_the_caller():
    with pytest.raises(ValueError, match='math domain'):
        list(parallel.map_ordered(math.sqrt, [1.0, -1.0, 4.0], workers=2))


@pytest.mark.slow
def test_trials_in_two_workers_match_the_serial_run_bit_for_bit(tmp_path):
    def jobs(out):
        return [
            TrialJob(out, 'tracking', 'tracking', '', 'walk_flat', 'walk', {'steps': 1},
                     (0.0, 0.0), 0, None),
            TrialJob(out, 'fuzzy_posture', 'fuzzy', 'posture', 'half_step_seed3',
                     'paper_half_step', {'seed': 3, 'deviation_max_deg': 5.0, **SLOPE},
                     (3.0, 2.0), 3, None),
            TrialJob(out, 'fuzzy_additive', 'fuzzy', 'additive', 'walk_slope', 'walk',
                     {'steps': 1, **SLOPE}, (3.0, 2.0), 0, None)]
    serial_jobs, parallel_jobs = jobs(tmp_path / 'serial'), jobs(tmp_path / 'parallel')
    serial = list(parallel.map_ordered(run_job, serial_jobs, workers=1))
    two = list(parallel.map_ordered(run_job, parallel_jobs, workers=2))
    for a, b, ja, jb in zip(serial, two, serial_jobs, parallel_jobs):
        assert a.case == b.case and a.fell_at_s == b.fell_at_s
        for field in ('rms_zmp_m', 'zmp_error_m', 'joint_error_rad', 't_s', 'learning'):
            assert np.array_equal(getattr(a, field), getattr(b, field), equal_nan=True), field
        assert len(a.t_s) > 100 and (a.case == 'tracking' or len(a.learning) > 0)
        bag_a, bag_b = from_bag(ja.bag), from_bag(jb.bag)
        assert np.array_equal(bag_a.zmp_error_m, bag_b.zmp_error_m) and len(bag_a.t_zmp_s)


#: Loopback addresses as /proc/net/tcp and tcp6 write them.
LOOPBACK = {'0100007F', '00000000000000000000000001000000',
            '0000000000000000FFFF00000100007F'}


def listening_sockets() -> set:
    """Return the (address, port) of every listening TCP socket on this machine (hex)."""
    out = set()
    for table in ('/proc/net/tcp', '/proc/net/tcp6'):
        with open(table, encoding='ascii') as f:
            for line in f.readlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                if state == '0A':
                    out.add(tuple(local.split(':')))
    return out


@pytest.mark.slow
def test_a_trial_on_ray_matches_the_serial_run_bit_for_bit(tmp_path, monkeypatch):
    if importlib.util.find_spec('ray') is None:     # not imported: ray_pool imports it
        pytest.skip('ray is not installed')
    for key, value in ray_pool.RAY_LOOPBACK_ENV.items():
        monkeypatch.setenv(key, value)          # undone after the test (ray_pool sets it too)
    jobs = [TrialJob(tmp_path / where, 'fuzzy_posture', 'fuzzy', 'posture', 'walk_flat', 'walk',
                     {'steps': 1}, (0.0, 0.0), 0, None) for where in ('serial', 'ray')]
    (serial,) = parallel.map_ordered(run_job, jobs[:1], workers=1)
    before = listening_sockets()
    with ray_pool.ray_pool(ray_pool.LOCAL_RAY, workers=2) as pool:
        import ray
        # Loopback: the instance's node is 127.0.0.1, and so is every TCP server it listens on.
        assert {n['NodeManagerAddress'] for n in ray.nodes()} == {'127.0.0.1'}
        assert list(parallel.map_ordered(math.sqrt, [16.0, 1.0, 9.0], executor=pool)) == [
            4.0, 1.0, 3.0]
        with pytest.raises(ValueError, match='math domain'):
            list(parallel.map_ordered(math.sqrt, [1.0, -1.0, 4.0], executor=pool))
        (on_ray,) = parallel.map_ordered(run_job, jobs[1:], executor=pool)
        opened = listening_sockets() - before
        assert opened and all(host in LOOPBACK for host, _ in opened), opened
    assert len(serial.t_s) > 100 and len(serial.learning) > 0
    for field in ('rms_zmp_m', 'zmp_error_m', 'joint_error_rad', 't_s', 'learning'):
        assert np.array_equal(getattr(serial, field), getattr(on_ray, field), equal_nan=True)
    assert np.array_equal(from_bag(jobs[0].bag).zmp_error_m, from_bag(jobs[1].bag).zmp_error_m)


def test_a_cluster_that_does_not_answer_is_said_at_once(monkeypatch):
    if importlib.util.find_spec('ray') is None:
        pytest.skip('ray is not installed')
    for key, value in ray_pool.RAY_LOOPBACK_ENV.items():
        monkeypatch.setenv(key, value)          # ray imported here stays fit for a local pool
    with socket.socket() as s:              # a port nothing listens on
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    with pytest.raises(ray_pool.RayPoolError, match='no Ray cluster answers'):
        with ray_pool.ray_pool(f'127.0.0.1:{port}'):
            pass


def test_without_ray_the_ray_pool_says_how_to_get_it(monkeypatch):
    import builtins
    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == 'ray' or name.startswith('ray.'):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)
    monkeypatch.setattr(builtins, '__import__', no_ray)
    with pytest.raises(ray_pool.RayPoolError, match='pip install ray'):
        with ray_pool.ray_pool():
            pass
