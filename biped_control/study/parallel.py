"""Independent trials in worker processes, answered in submission order.

Every trial builds its own simulator and controllers from a picklable job, so a trial's result
does not depend on the process that runs it nor on the trials before it: `map_ordered` with N
workers returns what a serial loop returns, bit for bit (test/test_parallel.py). Any executor
with the `concurrent.futures` interface can run the same jobs (a cluster's, for a large sweep).
`open_pool` gives the same choice as an executor, for a caller that submits jobs as their inputs
become known (the main job's trained weights) while other jobs run.
"""

from concurrent.futures import Executor, Future, ProcessPoolExecutor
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


class SerialExecutor(Executor):
    """An executor that runs each call when it is submitted, in this process."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        """Run `fn(*args, **kwargs)` now; return its (done) future."""
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as err:       # the caller sees it at `result()`, as from a pool
            future.set_exception(err)
        return future


def process_pool(workers: int) -> ProcessPoolExecutor:
    """Return a pool of `workers` processes that start clean."""
    # 'spawn': a worker starts clean (no PyBullet client or thread of the parent's inherited).
    return ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context('spawn'))


@contextmanager
def open_pool(workers: int = 1, executor: Optional[Executor] = None) -> Iterator[Executor]:
    """Yield `executor` if given, else `workers` processes (1: this process, serially).

    A pool made here is shut down on leaving, its queued calls cancelled if an error leaves
    (an error in a trial, Ctrl-C), without waiting for them.
    """
    if executor is not None:
        yield executor
        return
    if check_workers(workers) == 1:
        yield SerialExecutor()
        return
    pool = process_pool(workers)
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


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
    pool = process_pool(min(workers, len(jobs)))
    try:
        yield from pool.map(fn, jobs)
    finally:
        # A consumer that stops early (an error in a trial, Ctrl-C) does not wait for the rest.
        pool.shutdown(wait=True, cancel_futures=True)
