"""The one `main()` every node of the package shares: init, spin, shut down."""

import signal
import sys
from typing import Callable, Optional

from biped_sim.ros.param_specs import EXECUTORS, ParameterError
import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node


def run_node(make_node: Callable[[], Node], name: str, args=None) -> int:
    """Spin the node `make_node()` until shutdown; a bad parameter exits with code 2.

    The node's `executor` parameter (shared, config/biped.yaml) picks the executor.
    SIGINT/SIGTERM end it through rclpy's own handler (it shuts the context down); Python's
    KeyboardInterrupt is kept out (`quiet_ctrl_c`).
    """
    quiet_ctrl_c()
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        # A node without the key (the bag recorder) keeps rclpy's own executor.
        kind = (node.get_parameter('executor').value if node.has_parameter('executor')
                else 'single_threaded')
        if kind == 'events':
            node.get_logger().info("spinning with rclpy's experimental EventsExecutor")
        spin_until_shutdown(node, make_executor(kind))
    except ParameterError as err:
        print(f'{name}: {err}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok():
            raise
        # SIGINT/SIGTERM while the node was being built or spun: the context is gone, and
        # whatever rcl call came next failed; that is an ordinary end.
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def quiet_ctrl_c() -> None:
    """Make Python's own SIGINT handler a no-op (before rclpy.init, which chains to it).

    rclpy's handler shuts the context down, which ends the spin. Python's default handler also
    raises KeyboardInterrupt at the next line of Python, which may be the first line of a
    callback inside rclpy's EventsExecutor: it logs that as a fatal error (seen in CI,
    test_signals). A handler set by the caller is left alone.
    """
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, lambda signum, frame: None)


def info_at_exit(node: Node, text: str) -> None:
    """Log `text` as info, also once the context is shut down (then to stderr, not /rosout)."""
    if node.context.ok():
        node.get_logger().info(text)
    else:
        print(f'[INFO] [{node.get_name()}]: {text}', file=sys.stderr)


def spin_until_shutdown(node: Node, executor) -> None:
    """Spin `node` on `executor` until the context shuts down."""
    executor.add_node(node)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.1)


def make_executor(kind: str, context: Optional[Context] = None) -> Executor:
    """Return a new executor of `kind` (`param_specs.EXECUTORS`) for `context`.

    'events' is rclpy's experimental C++ EventsExecutor, with less overhead per message than
    the SingleThreadedExecutor, which rebuilds its wait set at every wait (bench/dds_cost.py).
    Spin it in short `spin_once` calls, as `spin_until_shutdown` and the harness do: with
    rclpy 7.1.6 its `spin()` starved the simulator's steady-clock timers (one state published,
    then nothing) and ignored SIGTERM.
    """
    if kind not in EXECUTORS:
        raise ValueError(f'executor must be one of {EXECUTORS}, not {kind!r}')
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)
