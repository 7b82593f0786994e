"""In-process, launch-free test harness: one rclpy context, one executor, the nodes you add.

Usable from pytest (see test/conftest.py) or any script::

    from biped_sim.ros.harness import GraphHarness, PDHoldNode
    from biped_sim.nodes.sim_node import SimNode

    with GraphHarness() as h:
        sim = h.add(SimNode, {'slope_sagittal_deg': 3.0, 'initial_state': 'standing'})
        h.add(PDHoldNode)
        h.spin_until(lambda: sim.t_ns >= 1_000_000_000, timeout_s=30)

Before rclpy starts it makes DDS discovery stay on this machine unless the caller chose otherwise.
The executor is the `executor` parameter's default (`param_specs.DEFAULT_EXECUTOR`, rclpy's
EventsExecutor); ``GraphHarness(executor='single_threaded')`` spins with rclpy's
SingleThreadedExecutor instead (a node's own `executor` override does not apply in-process). In
lockstep both give the same run (`test_lockstep_is_deterministic_with_either_executor`).
"""

from collections import defaultdict
import os
import subprocess
import time
from typing import Any, Callable, Dict, Iterable, List, Optional, Type

from biped_sim.model.description import JOINT_NAMES
from biped_sim.physics.pd_hold import pd_hold_torque
from biped_sim.ros import topics
from biped_sim.ros.node_main import make_executor
from biped_sim.ros.param_specs import DEFAULT_EXECUTOR, EXECUTORS
from biped_sim.ros.pubsub import make_publisher, make_subscription
import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState


def private_domain_id() -> str:
    """Return a domain for this process: 10-99, inside the range ROS 2 documents as safe.

    Fast DDS puts domain d on UDP ports 7400 + 250 d + offsets: above 101 they land in Linux's
    ephemeral range (32768 and up), where another graph's sockets may sit.
    """
    return str(10 + os.getpid() % 90)


def stop_processes(procs: Iterable[subprocess.Popen], timeout_s: float = 20.0) -> None:
    """Send SIGTERM to every process, then wait for each (SIGKILL after `timeout_s`)."""
    procs = list(procs)
    for p in procs:
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def keep_dds_local() -> None:
    """Keep ROS 2 discovery on localhost in a private domain, unless the caller chose."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.setdefault('ROS_DOMAIN_ID', private_domain_id())


class GraphHarness:
    """Context manager owning an rclpy context, one executor and its nodes."""

    def __init__(self, args: Optional[List[str]] = None,
                 executor: str = DEFAULT_EXECUTOR):
        """Prepare; `args` are command-line arguments for rclpy (e.g. ``--ros-args ...``).

        `executor` is one of `param_specs.EXECUTORS` (checked here, before rclpy starts).
        """
        self.args = args
        self.executor_kind = executor
        if executor not in EXECUTORS:
            raise ValueError(f'executor must be one of {EXECUTORS}, not {executor!r}')
        self.context: Optional[Context] = None
        self.executor: Optional[Executor] = None
        self.nodes: List[Node] = []

    def __enter__(self) -> 'GraphHarness':
        """Start rclpy in a fresh context."""
        keep_dds_local()
        self.context = Context()
        rclpy.init(args=self.args, context=self.context)
        self.executor = make_executor(self.executor_kind, self.context)
        return self

    def __exit__(self, *exc) -> None:
        """Stop the executor, destroy every node and shut the context down."""
        # The executor first: nothing it queued can then meet a destroyed endpoint.
        self.executor.shutdown()
        for node in reversed(self.nodes):
            node.destroy_node()
        self.nodes.clear()
        rclpy.shutdown(context=self.context)

    def add(self, node_cls: Type[Node], parameters: Optional[Dict[str, Any]] = None,
            **node_kwargs: Any) -> Node:
        """Create `node_cls(**node_kwargs)` in this context, with ROS parameter overrides.

        Args:
            node_cls: a Node subclass accepting `context` and `parameter_overrides`.
            parameters: ROS parameters, name -> value (as `-p name:=value` would set).
            node_kwargs: other constructor arguments.
        """
        overrides = [Parameter(k, value=v) for k, v in (parameters or {}).items()]
        node = node_cls(context=self.context, parameter_overrides=overrides, **node_kwargs)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def remove(self, node: Node, destroy: bool = False) -> None:
        """Take `node` out of the executor (a controller that dies); with `destroy`, destroy it.

        Returns once no callback of `node` can run any more: rclpy's EventsExecutor still runs
        the events it queued before a removal, so the queue is drained first (a task queued
        behind them). `executor.add_node(node)` brings a removed node back.
        """
        self.executor.remove_node(node)
        drained = self.executor.create_task(lambda: None)
        if not self.spin_until(drained.done, 10.0):
            raise RuntimeError(f'the executor did not drain after removing {node.get_name()}')
        if destroy:
            self.nodes.remove(node)
            node.destroy_node()

    def helper(self, name: str = 'harness_helper') -> Node:
        """Create a plain node for a test's own publishers and subscriptions."""
        node = Node(name, context=self.context)
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, done: Callable[[], bool], timeout_s: float = 10.0) -> bool:
        """Spin until `done()` is true or `timeout_s` of wall time passed; return `done()`."""
        end = time.monotonic() + timeout_s
        while not done() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
        return done()

    def spin_for(self, seconds: float) -> None:
        """Spin for `seconds` of wall time."""
        self.spin_until(lambda: False, seconds)


class TopicLog:
    """Subscribe to topics on a helper node and keep every message received."""

    def __init__(self, node: Node, subscriptions: Dict[str, type], depth: int = 100):
        """Subscribe to each topic name -> message type."""
        self.messages: Dict[str, List[Any]] = defaultdict(list)
        self._subs = [make_subscription(node, t, name, self._keep(name), depth)
                      for name, t in subscriptions.items()]

    def _keep(self, name: str) -> Callable[[Any], None]:
        return lambda msg: self.messages[name].append(msg)


class PDHoldNode(Node):
    """Test controller: answers each /joint_states with `pd_hold_torque` about a pose."""

    def __init__(self, q_ref: Optional[np.ndarray] = None, **kwargs):
        """Hold `q_ref` [rad]; by default the joint positions of the first state received."""
        super().__init__('pd_hold', **kwargs)
        self.q_ref = None if q_ref is None else np.asarray(q_ref, dtype=float)
        self.pub = make_publisher(self, JointState, topics.JOINT_TORQUE_CMD, 10)
        make_subscription(self, JointState, topics.JOINT_STATES, self._on_state, 10)
        self.answered = 0

    def _on_state(self, msg: JointState) -> None:
        q = np.asarray(msg.position)
        qd = np.asarray(msg.velocity)
        if self.q_ref is None:
            self.q_ref = q.copy()
        cmd = JointState()
        cmd.header.stamp = msg.header.stamp
        cmd.name = list(JOINT_NAMES)
        cmd.effort = pd_hold_torque(self.q_ref, q, qd).tolist()
        self.pub.publish(cmd)
        self.answered += 1
