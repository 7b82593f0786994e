"""What one ROS 2 message costs here, and how many the graph moves per control period.

    .venv/bin/python bench/dds_cost.py [--messages 2000]

1. One process, one executor (as `GraphHarness`): a sensor_msgs/JointState of 18 joints
   published to 1 and 2 subscribing nodes, per executor (`param_specs.EXECUTORS`), the endpoints
   made as the graph's are (`pubsub`, no QoS-event handlers): the process's CPU time (all its
   threads) per delivery, from publish until every callback ran; as rclpy message objects and
   as the graph's nodes move it (`wire`: bytes published, a raw subscription read as a view).
2. Separate processes (rclpy + Fast DDS over loopback): the publisher's `publish()` time with
   0, 1 and 2 subscriber processes (EventsExecutor), the message every 2 ms.
3. Two processes, a JointState there and back (the other answers each with one of its own),
   message objects against `wire`: the round trip and each process's CPU per message.
4. The graph in-process: the subscriptions of its nodes to the topics its nodes publish once
   per control period (4 nodes; 5 with garic_compensator): deliveries per period.
"""

import argparse
import subprocess
import sys
import time
from typing import Tuple

from bench_graph import cpu_s
from biped_control.nodes.garic_node import GaricNode
from biped_control.nodes.mux_node import TorqueMuxNode
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.nodes.zmp_node import ZmpEstimatorNode
from biped_sim.model.description import JOINT_NAMES
from biped_sim.ros import topics, wire
from biped_sim.ros.harness import GraphHarness, keep_dds_local, stop_processes
from biped_sim.ros.param_specs import EXECUTORS
from biped_sim.ros.pubsub import make_publisher, make_subscription
import numpy as np
from sensor_msgs.msg import JointState

TOPIC = '/dds_cost/joint_states'
#: Topics published once per control period (the others: diagnostics, latched, events).
PER_PERIOD = (topics.JOINT_STATES, *topics.FOOT_WRENCH.values(), topics.IMU,
              topics.GROUND_TRUTH_ODOM, topics.CLOCK, topics.ZMP, topics.ZMP_STANCE,
              topics.TRACKING_TORQUE, topics.TRACKING_REFERENCE, topics.ZMP_NOMINAL,
              topics.GARIC_TORQUE, topics.GARIC_REINFORCEMENT, topics.GARIC_MOMENT,
              topics.GARIC_DELTA_M, topics.JOINT_TORQUE_CMD)


def joint_state() -> JointState:
    """Return a JointState as the simulator publishes it (18 names, three arrays)."""
    zeros = [0.0] * len(JOINT_NAMES)
    return JointState(name=list(JOINT_NAMES), position=zeros, velocity=zeros, effort=zeros)


def joint_state_bytes() -> bytes:
    """Return `joint_state()` as the simulator sends it (`wire`)."""
    zeros = [0.0] * len(JOINT_NAMES)
    return wire.joint_values(0, JOINT_NAMES, zeros, zeros, zeros)


def in_process_cost_us(executor: str, subscribers: int, messages: int,
                       as_bytes: bool = False) -> float:
    """Return the process's CPU [us] per delivery, publish to the subscribers' callbacks."""
    with GraphHarness(executor=executor) as h:
        got = [0]
        for k in range(subscribers):
            make_subscription(h.helper(f'dds_cost_sub{k}'), JointState, TOPIC,
                              lambda m: got.__setitem__(0, got[0] + 1), 10, view=as_bytes)
        pub = make_publisher(h.helper('dds_cost_pub'), JointState, TOPIC, 10)
        if not h.spin_until(lambda: pub.get_subscription_count() == subscribers, 10):
            raise RuntimeError('the subscriptions did not match')
        h.spin_for(0.2)
        msg = joint_state_bytes() if as_bytes else joint_state()
        cpu0 = time.process_time()
        for _ in range(messages):
            target = got[0] + subscribers
            pub.publish(msg)
            if not h.spin_until(lambda: got[0] >= target, 5):
                raise RuntimeError('a message was lost')
        return (time.process_time() - cpu0) / (messages * subscribers) * 1e6


def subscriber_process(answer: str = '') -> None:
    """Receive TOPIC until SIGTERM (a separate process, EventsExecutor).

    With `answer` ('message' or 'bytes') each message is answered on TOPIC + '_back'.
    """
    h = GraphHarness().__enter__()
    node = h.helper('dds_cost_remote')
    callback = (lambda m: None)
    if answer:
        back = make_publisher(node, JointState, TOPIC + '_back', 10)
        reply = joint_state_bytes() if answer == 'bytes' else joint_state()
        callback = (lambda m: back.publish(reply))
    make_subscription(node, JointState, TOPIC, callback, 10, view=answer == 'bytes')
    try:
        h.spin_until(lambda: not h.context.ok(), 3600)
    except Exception:           # rclpy's SIGTERM handler shut the context down mid-spin
        pass


def round_trip_us(as_bytes: bool, messages: int) -> Tuple[float, float, float]:
    """Return the round trip [us] of a JointState there and back, and each side's CPU [us]."""
    answer = 'bytes' if as_bytes else 'message'
    proc = subprocess.Popen([sys.executable, __file__, '--subscribe', answer])
    try:
        with GraphHarness() as h:
            node, got = h.helper('dds_cost_pub'), [0]
            pub = make_publisher(node, JointState, TOPIC, 10)
            make_subscription(node, JointState, TOPIC + '_back',
                              lambda m: got.__setitem__(0, got[0] + 1), 10, view=as_bytes)
            if not h.spin_until(lambda: pub.get_subscription_count() == 1
                                and node.count_publishers(TOPIC + '_back') == 1, 30):
                raise RuntimeError('the answering process did not match')
            time.sleep(1.0)
            msg = joint_state_bytes() if as_bytes else joint_state()
            wall0, cpu0, other0 = time.perf_counter(), time.process_time(), cpu_s(proc.pid)
            for _ in range(messages):
                target = got[0] + 1
                pub.publish(msg)
                if not h.spin_until(lambda: got[0] >= target, 5):
                    raise RuntimeError('an answer was lost')
            per = 1e6 / messages
            return ((time.perf_counter() - wall0) * per, (time.process_time() - cpu0) * per,
                    (cpu_s(proc.pid) - other0) * per)
    finally:
        stop_processes([proc])


def publish_cost_us(subscribers: int, messages: int) -> float:
    """Return the median publish() time [us] with `subscribers` subscriber processes."""
    procs = [subprocess.Popen([sys.executable, __file__, '--subscribe'])
             for _ in range(subscribers)]
    try:
        with GraphHarness() as h:
            pub = make_publisher(h.helper('dds_cost_pub'), JointState, TOPIC, 10)
            if not h.spin_until(lambda: pub.get_subscription_count() == subscribers, 30):
                raise RuntimeError('the subscriber processes did not match')
            time.sleep(1.0)
            msg, spent = joint_state(), []
            for _ in range(messages):
                t0 = time.perf_counter()
                pub.publish(msg)
                spent.append(time.perf_counter() - t0)
                time.sleep(0.002)
            return float(np.median(spent)) * 1e6
    finally:
        stop_processes(procs)


def deliveries_per_period(garic: bool) -> int:
    """Return how many of the graph's subscriptions receive a topic it publishes per period."""
    with GraphHarness() as h:
        nodes = [h.add(c) for c in (ZmpEstimatorNode, TrackingNode, TorqueMuxNode)
                 + ((GaricNode,) if garic else ())] + [h.add(ScenarioSimNode)]
        per_period = set(PER_PERIOD)           # the nodes are in the root namespace
        published = {p.topic_name for n in nodes for p in n.publishers} & per_period
        return sum(s.topic_name in published for n in nodes for s in n.subscriptions)


def main() -> None:
    """Print the four measurements."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--messages', type=int, default=2000)
    ap.add_argument('--subscribe', nargs='?', const='none', help=argparse.SUPPRESS)
    args = ap.parse_args()
    keep_dds_local()
    if args.subscribe:
        subscriber_process('' if args.subscribe == 'none' else args.subscribe)
        return
    for executor in EXECUTORS:
        for n in (1, 2):
            for as_bytes in (False, True):
                cost = in_process_cost_us(executor, n, args.messages, as_bytes)
                print(f'in one process, {executor} executor, {n} subscriber(s), '
                      f"{'wire' if as_bytes else 'messages'}: {cost:.0f} us CPU per delivery",
                      flush=True)
    for n in (0, 1, 2):
        print(f'separate processes, {n} subscriber process(es): publish() '
              f'{publish_cost_us(n, args.messages):.0f} us (median)', flush=True)
    for as_bytes in (False, True):
        wall, here, there = round_trip_us(as_bytes, args.messages)
        print(f"two processes, there and back, {'wire' if as_bytes else 'messages'}: "
              f'{wall:.0f} us, CPU {here:.0f} us here and {there:.0f} us there per round trip',
              flush=True)
    for garic in (False, True):
        nodes = 5 if garic else 4
        print(f'graph of {nodes} nodes: {deliveries_per_period(garic)} deliveries per control '
              'period', flush=True)


if __name__ == '__main__':
    main()
