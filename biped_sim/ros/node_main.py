"""The one `main()` every node of the package shares: init, spin, shut down."""

import sys
from typing import Callable

from biped_sim.ros.param_specs import ParameterError
from biped_sim.ros.pubsub import absorb_interrupts_in_callbacks, interrupted
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node


def run_node(make_node: Callable[[], Node], name: str, args=None) -> int:
    """Spin the node `make_node()` until shutdown; a bad parameter exits with code 2.

    The node's `executor` parameter (shared, config/biped.yaml) picks the executor. Ctrl-C
    ends the spin wherever it lands, in the executor's wait or in a callback
    (`pubsub.absorb_interrupts_in_callbacks`).
    """
    rclpy.init(args=args)
    absorb_interrupts_in_callbacks()
    node = None
    try:
        node = make_node()
        if node.has_parameter('executor') and node.get_parameter('executor').value == 'events':
            spin_with_events_executor(node)
        else:
            spin_until_shutdown(node, SingleThreadedExecutor())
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


def info_at_exit(node: Node, text: str) -> None:
    """Log `text` as info, also once the context is shut down (then to stderr, not /rosout)."""
    if node.context.ok():
        node.get_logger().info(text)
    else:
        print(f'[INFO] [{node.get_name()}]: {text}', file=sys.stderr)


def spin_until_shutdown(node: Node, executor) -> None:
    """Spin `node` on `executor` until the context shuts down or a callback saw Ctrl-C."""
    executor.add_node(node)
    while rclpy.ok() and not interrupted():
        executor.spin_once(timeout_sec=0.1)


def spin_with_events_executor(node: Node) -> None:
    """Spin `node` with rclpy's experimental EventsExecutor until the context shuts down."""
    from rclpy.experimental import EventsExecutor
    node.get_logger().info("spinning with rclpy's experimental EventsExecutor")
    # Not `executor.spin()`: with rclpy 7.1.6 it starved the simulator's steady-clock timers
    # (one state published, then nothing) and ignored SIGTERM; short spin_once calls do neither.
    spin_until_shutdown(node, EventsExecutor())
