"""Endpoints and timers of the graph's nodes: no default QoS-event handlers, quiet at shutdown.

rclpy gives every publisher and subscription default event handlers (incompatible QoS, matched
events) that the executor adds to its wait set on every spin; with ~40 endpoints per process they
cost about a third of the closed loop's time (bench/RESULTS.md). Our endpoints use fixed, matching
QoS, so the nodes go without them, except where a user's own publisher may meet them (the
command inputs of the simulator and the mux): there a QoS mismatch, which would otherwise leave
the two unmatched in silence, is logged once per endpoint.

Callbacks of subscriptions and timers are also guarded against shutdown: SIGINT/SIGTERM can
invalidate the context while a callback runs, and its next publish then raises; that is an
ordinary end, not an error. So is a callback of a node that was destroyed: rclpy's
EventsExecutor still runs the events it queued for a node before its removal (`GraphHarness.remove`
drains them; this is the fallback). An endpoint destroyed while its node lives is an error.
"""

from typing import Any, Callable, Optional

from biped_sim.ros import wire
from biped_sim.ros.topics import in_namespace
from rclpy.clock import Clock
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import InvalidHandle
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def latched_qos() -> QoSProfile:
    """Return the QoS of the graph's latched topics: reliable, transient local, depth 1."""
    return QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                      reliability=ReliabilityPolicy.RELIABLE)


def make_publisher(node: Node, msg_type: Any, topic: str, qos: Any = 10):
    """Create a publisher on `node` without default event handlers (`topic` namespaced)."""
    return node.create_publisher(
        msg_type, in_namespace(topic), qos,
        event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def quiet_at_shutdown(node: Node, callback: Callable) -> Callable:
    """Return `callback` wrapped to end silently once `node`'s context or the node is gone."""
    def guarded(*args):
        try:
            return callback(*args)
        except InvalidHandle:
            if node.context.ok() and not destroyed(node):
                raise
            return None
        except Exception:
            if node.context.ok():
                raise
            return None
    return guarded


def destroyed(node: Node) -> bool:
    """Return whether `node` was destroyed: its handle is no longer usable."""
    try:
        with node.handle:
            return False
    except InvalidHandle:
        return True


def make_timer(node: Node, period_s: float, callback: Callable, clock: Optional[Clock] = None):
    """Create a timer on `node` (on `clock`, default the node's) with its callback guarded."""
    return node.create_timer(period_s, quiet_at_shutdown(node, callback), clock=clock)


def make_subscription(node: Node, msg_type: Any, topic: str, callback: Callable, qos: Any = 10,
                      report_incompatible_qos: bool = False, view: bool = False):
    """Create a subscription on `node` without default event handlers (callback guarded).

    `topic` is a root-namespace name of `biped_sim.ros.topics`; the subscription takes it
    relative to the node's namespace (`in_namespace`).

    With `view`, a type `wire` reads arrives as its read-only view (the message's field names;
    rclpy's message where the fast reader does not apply), from a raw subscription; a message
    that cannot be read at all is logged and dropped.

    With `report_incompatible_qos`, a publisher whose QoS cannot match (e.g. a best-effort
    ``ros2 topic pub`` to a reliable subscription) is logged as a warning.
    """
    events = SubscriptionEventCallbacks(use_default_callbacks=False)
    if report_incompatible_qos:
        said = []

        def incompatible(event):
            if not said:
                said.append(True)
                policy = getattr(event.last_policy_kind, 'name', event.last_policy_kind)
                node.get_logger().warning(
                    f'a publisher of {topic} offers a QoS this subscription cannot match '
                    f'({policy}; this subscription is reliable, volatile, depth 10): its '
                    'messages never arrive')
        events.incompatible_qos = incompatible
    raw = view and wire.FAST and msg_type in wire.READERS
    if view and not wire.FAST and not _SAID_SLOW:
        _SAID_SLOW.append(True)
        node.get_logger().warning('this middleware does not read and write plain CDR as '
                                  "biped_sim.ros.wire does: messages go through rclpy's "
                                  'message objects (slower, the same content)')
    if raw:
        callback = _decoding(node, msg_type, topic, callback)
    return node.create_subscription(msg_type, in_namespace(topic),
                                    quiet_at_shutdown(node, callback), qos,
                                    event_callbacks=events, raw=raw)


#: Whether this process said that `wire`'s fast path is off.
_SAID_SLOW: list = []


def _decoding(node: Node, msg_type: Any, topic: str, callback: Callable) -> Callable:
    """Return `callback` taking serialized bytes, decoded by `wire.decode`."""
    def on_bytes(data: bytes):
        try:
            msg = wire.decode(msg_type, data)
        except Exception as err:        # rclpy's reader refused it too
            node.get_logger().error(f'dropped a {topic} message that cannot be read: {err}',
                                    throttle_duration_sec=1.0)
            return None
        return callback(msg)
    return on_bytes
