"""The study's jobs on Ray (the ``ray`` package): a pool for `parallel.map_ordered`.

``biped_experiment --ray`` runs the main job's trials on it: on an instance of its own on this
machine's loopback, or on a running cluster whose machines have this package installed and see
the report directory under the same absolute path (the workers write the bags; the figures are
drawn from them where the job was started).
"""

from contextlib import contextmanager
import os
import socket
import sys
from typing import Callable, Iterator, Optional, Sequence, TypeVar

from biped_control.study.parallel import check_workers, default_workers

J = TypeVar('J')
R = TypeVar('R')

#: `ray_pool`'s address for a Ray instance of its own on this machine.
LOCAL_RAY = 'local'
#: Ray puts an instance of its own on the machine's routable address unless told that it will
#: not be part of a cluster (read when ray is imported): then on loopback.
RAY_LOOPBACK_ENV = {'RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER': '0'}
#: How long a HOST:PORT address gets to answer before Ray is asked to join it [s].
CONNECT_TIMEOUT_S = 5.0


class RayPoolError(RuntimeError):
    """Ray is not installed, or no pool of its workers could be had."""


class RayPool:
    """Ray's multiprocessing pool with the order-keeping, incremental `map` of `map_ordered`."""

    name = 'Ray pool'

    def __init__(self, pool):
        """Wrap a `ray.util.multiprocessing.Pool`."""
        self.pool = pool

    # The name `map_ordered` calls: an executor's.
    def map(self, fn: Callable[[J], R], jobs: Sequence[J]) -> Iterator[R]:  # noqa: A003
        """Yield `fn(job)` in the order of `jobs`, each as soon as it and those before it are.

        Raises:
            Exception: what a job raised (Ray's pool hands it back as a result).
        """
        from ray.util.multiprocessing.pool import PoolTaskError
        for result in self.pool.imap(fn, jobs):
            if isinstance(result, PoolTaskError):
                raise result.underlying
            if isinstance(result, Exception):
                raise result
            yield result


def _check_reachable(address: str) -> None:
    """Raise RayPoolError if a HOST:PORT address does not accept a connection (Ray would wait)."""
    host, sep, port = address.rpartition(':')
    if not sep or not port.isdigit():
        return                                  # 'auto', or a form Ray resolves itself
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as err:
        raise RayPoolError(f'no Ray cluster answers at {address}: {err}') from err


def _start(ray, address: str, workers: int) -> None:
    """Initialise Ray: an instance of its own on loopback, or the cluster at `address`."""
    try:
        if address == LOCAL_RAY:
            from ray._private import ray_constants
            if getattr(ray_constants, 'ENABLE_RAY_CLUSTER', False):
                raise RayPoolError('ray was imported before ray_pool without '
                                   f'{RAY_LOOPBACK_ENV}: its instance would not be on loopback')
            ray.init(address='local', num_cpus=workers, include_dashboard=False,
                     log_to_driver=False)
        else:
            _check_reachable(address)
            ray.init(address=address, log_to_driver=False)
    except RayPoolError:
        raise
    except Exception as err:            # Ray's own errors: ConnectionError, ValueError, ...
        raise RayPoolError(f'no Ray cluster at {address!r}: {err}') from err


@contextmanager
def ray_pool(address: str = LOCAL_RAY, workers: Optional[int] = None) -> Iterator[RayPool]:
    """Yield a pool of Ray workers for `parallel.map_ordered`'s `executor`.

    Args:
        address: a running Ray cluster to join (``auto``, or the head's ``HOST:PORT`` that
            ``ray start --head`` prints), or `LOCAL_RAY` for an instance of its own on this
            machine's loopback with `workers` CPUs, shut down on leaving. A Ray already
            initialised in this process is used as it is (on loopback, for `LOCAL_RAY`).
        workers: the local instance's CPUs (default: the number of cores).

    Yields:
        The pool, a `RayPool`.

    Raises:
        RayPoolError: if Ray is not installed, the cluster cannot be joined, or the local
            instance would not be on loopback.
    """
    workers = check_workers(default_workers() if workers is None else workers)
    if address == LOCAL_RAY and 'ray' not in sys.modules:
        os.environ.update(RAY_LOOPBACK_ENV)
    try:
        import ray
        from ray.util.multiprocessing import Pool
    except ImportError as err:
        raise RayPoolError('a Ray pool needs the ray package: pip install ray') from err
    started = not ray.is_initialized()
    if started:
        _start(ray, address, workers)
    pool = None
    try:
        if address == LOCAL_RAY and ray.util.get_node_ip_address() != '127.0.0.1':
            raise RayPoolError('the Ray instance of this process is not on loopback')
        try:
            pool = Pool()
        except Exception as err:
            raise RayPoolError(f'no pool of Ray workers: {err}') from err
        yield RayPool(pool)
    finally:
        if pool is not None:
            pool.terminate()
        if started:
            ray.shutdown()
