"""Endpoints and timers of the graph's nodes: no default QoS-event handlers, quiet at shutdown.

rclpy gives every publisher and subscription default event handlers (incompatible QoS, matched
events) that the executor adds to its wait set on every spin; with ~40 endpoints per process they
cost about a third of the closed loop's time (bench/RESULTS.md). Our endpoints use fixed, matching
QoS, so the nodes go without them.

Callbacks of subscriptions and timers are also guarded against shutdown: SIGINT/SIGTERM can
invalidate the context while a callback runs, and its next publish then raises; that is an
ordinary end, not an error.
"""

from typing import Any, Callable, Optional

from rclpy.clock import Clock
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node


def make_publisher(node: Node, msg_type: Any, topic: str, qos: Any = 10):
    """Create a publisher on `node` without default event handlers."""
    return node.create_publisher(
        msg_type, topic, qos, event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def quiet_at_shutdown(node: Node, callback: Callable) -> Callable:
    """Return `callback` wrapped so that it ends silently once `node`'s context has shut down."""
    def guarded(*args):
        try:
            return callback(*args)
        except Exception:
            if node.context.ok():
                raise
            return None
    return guarded


def make_timer(node: Node, period_s: float, callback: Callable, clock: Optional[Clock] = None):
    """Create a timer on `node` (on `clock`, default the node's) with its callback guarded."""
    return node.create_timer(period_s, quiet_at_shutdown(node, callback), clock=clock)


def make_subscription(node: Node, msg_type: Any, topic: str, callback: Callable, qos: Any = 10):
    """Create a subscription on `node` without default event handlers (callback guarded)."""
    return node.create_subscription(
        msg_type, topic, quiet_at_shutdown(node, callback), qos,
        event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
