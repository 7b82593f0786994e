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
import sys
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
#: Ray binds an instance of its own to the machine's routable address unless told it will not
#: be part of a cluster (this variable, read when ray is imported): loopback only.
RAY_LOOPBACK_ENV = {'RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER': '0'}


class RayPoolError(RuntimeError):
    """Ray is not installed, or no pool of its workers could be had."""


class RayPool:
    """Ray's multiprocessing pool with the order-keeping, incremental `map` of `map_ordered`."""

    name = 'Ray pool'

    def __init__(self, pool):
        """Wrap `ray.util.multiprocessing.Pool` `pool`."""
        self.pool = pool

    # The name `map_ordered` calls: an executor's.
    def map(self, fn: Callable[[J], R], jobs: Sequence[J]) -> Iterator[R]:  # noqa: A003
        """Yield `fn(job)` in the order of `jobs`, each as soon as it and those before it are."""
        return self.pool.imap(fn, jobs)


@contextmanager
def ray_pool(address: str = LOCAL_RAY, workers: Optional[int] = None) -> Iterator[RayPool]:
    """Yield a pool of Ray workers, for `map_ordered`'s `executor` (the ``ray`` package).

    Args:
        address: a running Ray cluster to join (``auto``, or the head's ``HOST:PORT`` that
            ``ray start --head`` prints), or `LOCAL_RAY` for an instance of its own on this
            machine's loopback with `workers` CPUs, shut down on leaving. A Ray already
            initialised in this process is used as it is.
        workers: the local instance's CPUs (default: the number of cores).

    Raises:
        RayPoolError: if Ray is not installed, the cluster cannot be joined, or the local
            instance would not be on loopback.
    """
    workers = check_workers(default_workers() if workers is None else workers)
    local = address == LOCAL_RAY
    if local and 'ray' not in sys.modules:
        for key, value in RAY_LOOPBACK_ENV.items():
            os.environ.setdefault(key, value)
    try:
        import ray
        from ray.util.multiprocessing import Pool
    except ImportError as err:
        raise RayPoolError('a Ray pool needs the ray package: pip install ray') from err
    started = not ray.is_initialized()
    if started:
        try:
            if local:
                ray.init(address='local', num_cpus=workers, include_dashboard=False,
                         log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
        except (ConnectionError, ValueError, RuntimeError) as err:
            raise RayPoolError(f'no Ray cluster at {address!r}: {err}') from err
    pool = None
    try:
        if started and local and ray.util.get_node_ip_address() != '127.0.0.1':
            raise RayPoolError('the local Ray instance is not on loopback (ray was imported '
                               f'before ray_pool, without {RAY_LOOPBACK_ENV})')
        pool = Pool()
        yield RayPool(pool)
    finally:
        if pool is not None:
            pool.terminate()
        if started:
            ray.shutdown()
