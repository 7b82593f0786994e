"""The bag recorder node: writes the graph's topics to a rosbag2 bag with MCAP storage.

``ros2 run biped_garic bag_recorder --ros-args -p output:=bags/run1 [-p topics:="['/zmp']"]``.
Subscribes to each topic serialized (no deserialization on the way) and writes the bytes with
`biped_sim.ros.bag.BagWriter`, received at the node's clock (sim time with ``use_sim_time``). With
the default `topics`, `['all']`, it records every topic of the graph
(`topics.GRAPH_TOPIC_TYPES`);
named topics of other types are recorded once their type shows up in the graph. The bag is
closed (metadata written) on shutdown, Ctrl-C and SIGTERM included, so a stopped recording is
a complete bag. Every `flush_period_s` the messages received so far are written to the file as a
complete MCAP chunk, so a recorder killed outright (SIGKILL, power loss) loses at most that much:
``biped_report --repair BAG`` (`biped_sim.ros.bag_repair`) makes a closed bag of what it wrote.
"""

import importlib
from pathlib import Path
import sys
import time
from typing import Dict

from biped_sim.ros import topics
from biped_sim.ros.bag import BagWriter, TopicQos
from biped_sim.ros.declare import declare_validated
from biped_sim.ros.node_main import info_at_exit, run_node
from biped_sim.ros.param_specs import ParamSpec
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

#: The `topics` entry that stands for every topic of the graph (the default).
ALL_TOPICS = 'all'

RECORDER_PARAMS = (
    ParamSpec('output', '', 'str', "Bag directory to create ('' = bags/biped_<date-time>)."),
    ParamSpec('topics', [ALL_TOPICS], 'str_list',
              f"Topics to record ('{ALL_TOPICS}': every topic of the graph)."),
    ParamSpec('discovery_period_s', 0.5, 'float',
              'How often to look for the types of topics not seen yet [s].', 0.05, 60.0),
    ParamSpec('flush_period_s', 0.1, 'float',
              'How often the messages received are written to the file (what a killed '
              'recorder can lose at most) [s, wall time].', 0.01, 60.0),
)


def message_class(type_name: str):
    """Return the Python class of a ROS type name such as 'sensor_msgs/msg/JointState'."""
    pkg, kind, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


class BagRecorderNode(Node):
    """Thin ROS wrapper around `BagWriter`."""

    def __init__(self, **kwargs):
        """Declare parameters, open the bag and subscribe to what is known already."""
        super().__init__('bag_recorder', **kwargs)
        self.p = declare_validated(self, RECORDER_PARAMS)
        out = self.p['output'] or f"bags/biped_{time.strftime('%Y%m%d_%H%M%S')}"
        self.writer = BagWriter(Path(out))
        # The graph's topics as this node's namespace resolves them (bags hold full names).
        self.known_types = {self.resolve_topic_name(topics.in_namespace(n)): kind
                            for n, kind in topics.GRAPH_TOPIC_TYPES.items()}
        named = [self.resolve_topic_name(t) for t in self.p['topics'] if t != ALL_TOPICS]
        every = list(self.known_types) if ALL_TOPICS in self.p['topics'] else []
        self.wanted = every + [t for t in named if t not in every]
        self.received: Dict[str, int] = {}
        self._subs = {}
        self._discover()
        self.create_timer(self.p['discovery_period_s'], self._discover)
        self.create_timer(self.p['flush_period_s'], self.writer.flush)
        self.get_logger().info(f'recording {len(self.wanted)} topics into {out}')

    def _discover(self) -> None:
        graph = dict(self.get_topic_names_and_types())
        for name in self.wanted:
            if name in self._subs:
                continue
            kind = self.known_types.get(name) or (graph.get(name) or [None])[0]
            if kind is None:
                continue
            qos = self._offered_qos(name)
            self.writer.add_topic(name, kind, qos)
            profile = QoSProfile(
                depth=max(qos.depth, 100),
                reliability=(ReliabilityPolicy.RELIABLE if qos.reliable
                             else ReliabilityPolicy.BEST_EFFORT),
                durability=(DurabilityPolicy.TRANSIENT_LOCAL if qos.transient_local
                            else DurabilityPolicy.VOLATILE))
            self._subs[name] = self.create_subscription(
                message_class(kind), name, lambda raw, n=name: self._on(n, raw), profile,
                raw=True)

    def _offered_qos(self, name: str) -> TopicQos:
        """Return the QoS a publisher of `name` offers (reliable, volatile if none is seen)."""
        for info in self.get_publishers_info_by_topic(name):
            q = info.qos_profile
            return TopicQos(q.reliability == ReliabilityPolicy.RELIABLE,
                            q.durability == DurabilityPolicy.TRANSIENT_LOCAL,
                            int(q.depth) or 10)
        return TopicQos(transient_local=any(
            name == self.resolve_topic_name(topics.in_namespace(t)) for t in topics.LATCHED))

    def _on(self, name: str, raw: bytes) -> None:
        if self.writer.closed:
            return
        self.writer.write(name, self.get_clock().now().nanoseconds, raw)
        self.received[name] = self.received.get(name, 0) + 1

    def destroy_node(self) -> None:
        """Close the bag (its metadata is written now) and go."""
        try:
            self.writer.close()
            info_at_exit(self, f'bag closed: {self.writer.path} '
                               f'({sum(self.writer.counts.values())} messages)')
        finally:
            super().destroy_node()


def main(args=None) -> int:
    """Entry point of ``ros2 run biped_garic bag_recorder``."""
    return run_node(BagRecorderNode, 'bag_recorder', args)


if __name__ == '__main__':
    sys.exit(main())
