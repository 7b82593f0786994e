"""The one `main()` every node of the package shares: init, spin, shut down."""

import sys
from typing import Callable

from biped_sim.params import ParameterError
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


def run_node(make_node: Callable[[], Node], name: str, args=None) -> int:
    """Spin the node `make_node()` until shutdown; a bad parameter exits with code 2."""
    rclpy.init(args=args)
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except ParameterError as err:
        print(f'{name}: {err}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
