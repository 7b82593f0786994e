"""Closed-loop real-time factor of the base graph (sim + ZMP estimator + tracking + mux).

    .venv/bin/python bench/bench_graph.py [--seconds 9.5]

In-process (one executor, lockstep) and as four separate processes over DDS on loopback.
"""

import argparse
import os
import subprocess
import sys
import time

from biped_control.mux_node import TorqueMuxNode
from biped_control.tracking_node import TrackingNode
from biped_control.zmp_node import ZmpEstimatorNode
from biped_sim import topics
from biped_sim.harness import GraphHarness, keep_dds_local
from biped_sim.ros_messages import stamp_ns
from biped_sim.sim_node import SimNode
from sensor_msgs.msg import JointState


def in_process(seconds: float) -> float:
    """Return the real-time factor of the graph spun in one executor."""
    with GraphHarness() as h:
        sim = h.add(SimNode)
        for cls in (ZmpEstimatorNode, TrackingNode, TorqueMuxNode):
            h.add(cls)
        h.spin_until(lambda: sim.t_ns > 0, 60)
        t0, s0 = time.perf_counter(), sim.t_ns
        h.spin_until(lambda: sim.t_ns >= seconds * 1e9, 600)
        return (sim.t_ns - s0) * 1e-9 / (time.perf_counter() - t0)


def separate_processes(seconds: float) -> float:
    """Return the real-time factor with each node in its own process."""
    keep_dds_local()
    exe = os.path.dirname(sys.executable)
    procs = [subprocess.Popen([os.path.join(exe, n)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)
             for n in ('biped_sim', 'zmp_estimator', 'tracking_controller', 'torque_mux')]
    try:
        with GraphHarness() as h:
            stamps = []
            h.helper('bench_observer').create_subscription(
                JointState, topics.JOINT_STATES,
                lambda m: stamps.append((time.perf_counter(), stamp_ns(m.header.stamp))), 100)
            h.spin_until(lambda: stamps and stamps[-1][1] > 0.5e9, 120)
            w0, s0 = stamps[-1]
            h.spin_until(lambda: stamps[-1][1] >= seconds * 1e9, 600)
            w1, s1 = stamps[-1]
            return (s1 - s0) * 1e-9 / (w1 - w0)
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=20)


def main() -> None:
    """Print both figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=9.5)
    args = ap.parse_args()
    print(f'in-process graph (4 nodes, one executor): {in_process(args.seconds):.2f}x real time')
    print(f'separate processes (4, DDS on loopback): {separate_processes(args.seconds):.2f}x '
          'real time')


if __name__ == '__main__':
    main()
