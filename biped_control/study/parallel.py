"""Independent trials in worker processes, answered in submission order.

Every trial builds its own simulator and controllers from a picklable job, so a trial's result
does not depend on the process that runs it nor on the trials before it: `map_ordered` with N
workers returns what a serial loop returns, bit for bit (test/test_parallel.py). Any executor
with an order-keeping `map` can run the same jobs; `ray_pool.ray_pool` gives a Ray cluster's,
for sweeps larger than one machine.
"""

from concurrent.futures import Executor, ProcessPoolExecutor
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
