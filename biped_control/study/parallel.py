"""Independent trials in worker processes, answered in submission order.

Every trial builds its own simulator and controllers from a picklable job, so a trial's result
does not depend on the process that runs it nor on the trials before it: `map_ordered` with N
workers returns what a serial loop returns, bit for bit (test/test_parallel.py). Any executor
with an order-keeping `map` can run the same jobs; `ray_pool` gives a Ray cluster's (the
optional ``ray`` package), for sweeps larger than one machine.
"""

from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager
import multiprocessing
import os
from typing import Callable, Iterator, Optional, Sequence, TypeVar

J = TypeVar('J')
R = TypeVar('R')


def default_workers() -> int:
    """Return the number of cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:          # not Linux
        return max(1, os.cpu_count() or 1)


def check_workers(workers: int) -> int:
    """Return `workers` if it is a positive integer, else raise ValueError."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f'workers must be an integer >= 1, got {workers!r}')
    return workers


def map_ordered(fn: Callable[[J], R], jobs: Sequence[J], workers: int = 1,
                executor: Optional[Executor] = None) -> Iterator[R]:
    """Yield `fn(job)` for every job, in the order of `jobs`.

    Args:
        fn: a module-level function (it is pickled by name for the workers).
        jobs: picklable arguments, one per call.
        workers: processes to run them in; 1 runs them here, one after the other.
        executor: an executor to use instead of a process pool of `workers`.

    Yields:
        The results, in the order of `jobs`, each as soon as it and those before it are done.
    """
    jobs = list(jobs)
    if executor is not None:
        yield from executor.map(fn, jobs)
        return
    if check_workers(workers) == 1 or len(jobs) <= 1:
        for job in jobs:
            yield fn(job)
        return
    # 'spawn': a worker starts clean (no PyBullet client or thread of the parent's inherited).
    ctx = multiprocessing.get_context('spawn')
    pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx)
    try:
        yield from pool.map(fn, jobs)
    finally:
        # A consumer that stops early (an error in a trial, Ctrl-C) does not wait for the rest.
        pool.shutdown(wait=True, cancel_futures=True)


#: `ray_pool`'s address for a Ray instance of its own on this machine.
LOCAL_RAY = 'local'


@contextmanager
def ray_pool(address: str = LOCAL_RAY, workers: Optional[int] = None):
    """Yield a pool of Ray workers with an order-keeping `map`, for `map_ordered`'s `executor`.

    Args:
        address: a running Ray cluster to join (``auto``, or the head's ``HOST:PORT`` that
            ``ray start --head`` prints), or `LOCAL_RAY` for an instance of its own on this
            machine's loopback with `workers` CPUs, shut down on leaving.
        workers: the local instance's CPUs (default: the number of cores).

    Raises:
        RuntimeError: if Ray is not installed (``pip install ray``).
    """
    try:
        import ray
        from ray.util.multiprocessing import Pool
    except ImportError as err:
        raise RuntimeError('a Ray pool needs the ray package: pip install ray') from err
    started = not ray.is_initialized()
    if started and address == LOCAL_RAY:
        # Loopback only: the instance serves this process and the workers it starts.
        ray.init(num_cpus=check_workers(workers or default_workers()),
                 _node_ip_address='127.0.0.1', include_dashboard=False, log_to_driver=False)
    elif started:
        ray.init(address=address, log_to_driver=False)
    pool = Pool()
    try:
        yield pool
    finally:
        pool.terminate()
        if started:
            ray.shutdown()
