"""Closed-loop real-time factor of the graph, four nodes and five (with garic_compensator).

    .venv/bin/python bench/bench_graph.py [--seconds 9.5]

The four: sim, ZMP estimator, tracking, mux. In-process (one executor, lockstep) and as
separate processes over DDS on loopback, per executor (the shared `executor` parameter) and
simulator stepping (`lockstep`, `realtime`).
Before each configuration the sim-only rate is measured (`bench_sim.bench_core`, 3 s): the
physical limit of that minute of the machine. For the separate processes it also gives each
process's CPU time per 2 ms control period (from /proc, Linux), whether the robot was upright
at the end (the 10-step walk), and, for realtime stepping, how old the applied commands were
(the simulator's diagnostics). Prints a Markdown table.
"""

import argparse
import os
import subprocess
import sys
import time
from typing import Dict, Tuple

from bench_sim import bench_core
from biped_control.nodes.garic_node import GaricNode
from biped_control.nodes.mux_node import TorqueMuxNode
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.nodes.zmp_node import ZmpEstimatorNode
from biped_sim.nodes.sim_node import DIAGNOSTIC_NAME
from biped_sim.physics.sim_config import SimConfig
from biped_sim.ros import topics
from biped_sim.ros.harness import GraphHarness, keep_dds_local, stop_processes
from biped_sim.ros.param_specs import DEFAULT_EXECUTOR, EXECUTORS
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry

NODES = ('biped_sim', 'zmp_estimator', 'tracking_controller', 'torque_mux')
WITH_GARIC = NODES + ('garic_compensator',)
SHORT = {'biped_sim': 'sim', 'zmp_estimator': 'zmp', 'tracking_controller': 'tracking',
         'torque_mux': 'mux', 'garic_compensator': 'garic'}
CONTROL_PERIOD_S = SimConfig().control_period_s    # the node's default, config/biped.yaml
DIAG_PERIOD_S = 0.2          # the simulator's diagnostics period during the bench [s, wall]
REALTIME_HOLD_S = 0.1         # realtime stepping: a command 50 periods old is stale [s]
AGES = ('0', '1', '2+')


def in_process(seconds: float, garic: bool, executor: str = DEFAULT_EXECUTOR) -> float:
    """Return the real-time factor of the graph spun in one executor of kind `executor`."""
    with GraphHarness(executor=executor) as h:
        for cls in (ZmpEstimatorNode, TrackingNode, TorqueMuxNode) + ((GaricNode,) if garic
                                                                      else ()):
            h.add(cls)
        sim = h.add(ScenarioSimNode)
        h.spin_until(lambda: sim.t_ns > 0, 60)
        t0, s0 = time.perf_counter(), sim.t_ns
        h.spin_until(lambda: sim.t_ns >= seconds * 1e9, 600)
        return (sim.t_ns - s0) * 1e-9 / (time.perf_counter() - t0)


def _keep_sim_status(msg: DiagnosticArray, into: Dict[str, str]) -> bool:
    """Copy the simulator's key-values into `into`; return whether `msg` had them."""
    found = False
    for status in msg.status:
        if status.name == DIAGNOSTIC_NAME:
            into.update({kv.key: kv.value for kv in status.values})
            found = True
    return found


def cpu_s(pid: int) -> float:
    """Return the user + system CPU time of process `pid` [s]."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def separate_processes(seconds: float, executor: str, stepping: str, nodes=NODES
                       ) -> Tuple[float, Dict[str, float], Dict[str, str]]:
    """Return the real-time factor, each process's CPU ms per period, the sim's diagnostics."""
    keep_dds_local()
    exe = os.path.dirname(sys.executable)
    # The observer listens to the simulator's diagnostics only (5 Hz here): a 500 Hz
    # subscription of its own would take CPU from the graph it measures.
    sim_args = ['-p', f'stepping:={stepping}', '-p', f'diagnostics_period_s:={DIAG_PERIOD_S}']
    if stepping == 'realtime':
        sim_args += ['-p', f'realtime_hold_s:={REALTIME_HOLD_S}']
    # The tracking's default gains tolerate late commands (bench/command_delay.py).
    node_args = {'biped_sim': sim_args}
    procs = [subprocess.Popen([os.path.join(exe, n), '--ros-args', '-p',
                               f'executor:={executor}'] + node_args.get(n, []),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for n in nodes[1:]]
    # The simulator last: its first state finds the controllers (and GARIC known to the mux).
    time.sleep(3.0)
    procs.append(subprocess.Popen([os.path.join(exe, nodes[0]), '--ros-args', '-p',
                                   f'executor:={executor}'] + node_args[nodes[0]],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    order = list(nodes[1:]) + [nodes[0]]
    try:
        with GraphHarness() as h:
            samples, diag = [], {}

            def on_diagnostics(msg: DiagnosticArray) -> None:
                if _keep_sim_status(msg, diag):
                    samples.append((time.perf_counter(), float(diag['sim_time_s'])))

            h.helper('bench_observer').create_subscription(
                DiagnosticArray, topics.DIAGNOSTICS, on_diagnostics, 10)
            h.spin_until(lambda: samples and samples[-1][1] > 0.5, 120)
            w0, s0 = samples[-1]
            c0 = [cpu_s(p.pid) for p in procs]
            h.spin_until(lambda: samples[-1][1] >= seconds, 600)
            w1, s1 = samples[-1]
            c1 = [cpu_s(p.pid) for p in procs]
            periods = (s1 - s0) / CONTROL_PERIOD_S
            cpu = {n: (b - a) / periods * 1e3 for n, a, b in zip(order, c0, c1)}
            # Where the robot is now: one ground-truth message, subscribed only after the run.
            odom = []
            h.helper('bench_odom').create_subscription(
                Odometry, topics.GROUND_TRUTH_ODOM, lambda m: odom.append(m.pose.pose.position),
                1)
            h.spin_until(lambda: odom, 10)
            diag['x_m'] = f'{odom[0].x:.2f}' if odom else '?'
            return (s1 - s0) / (w1 - w0), cpu, diag
    finally:
        stop_processes(procs)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=9.5)
    args = ap.parse_args()
    print('| graph | stepping, executor | real-time factor | sim-only just before | outcome '
          '| CPU ms per period | command age 0 / 1 / 2+ periods |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for garic in (False, True):
        for executor in EXECUTORS:
            limit = bench_core(3.0, quiet=True)
            rtf = in_process(args.seconds, garic, executor)
            print(f'| in-process, {5 if garic else 4} nodes | lockstep, {executor} | '
                  f'{rtf:.2f}x | {limit:.2f}x | | | |', flush=True)
    runs = [(NODES, 'lockstep', 'single_threaded'), (NODES, 'lockstep', 'events'),
            (NODES, 'realtime', 'single_threaded'), (NODES, 'realtime', 'events'),
            (WITH_GARIC, 'lockstep', 'single_threaded'), (WITH_GARIC, 'lockstep', 'events'),
            (WITH_GARIC, 'realtime', 'events')]
    for nodes, stepping, executor in runs:
        limit = bench_core(3.0, quiet=True)
        rtf, cpu, diag = separate_processes(args.seconds, executor, stepping, nodes)
        per = ' / '.join(f'{SHORT[n]} {cpu[n]:.2f}' for n in nodes)
        fallen = diag.get('fallen', '?')
        outcome = f"{'fell' if fallen == 'true' else 'walked'}, x = {diag.get('x_m', '?')} m"
        ages = ''
        if stepping == 'realtime':
            n = [int(diag.get(f'applied_command_age_{a}_periods', 0)) for a in AGES]
            ages = ' / '.join(f'{100 * k / max(1, sum(n)):.0f} %' for k in n)
            ages += f"; {diag.get('realtime_periods_dropped', '?')} periods dropped"
        print(f'| {len(nodes)} processes | {stepping}, {executor} | {rtf:.2f}x | {limit:.2f}x '
              f'| {outcome} | {per} | {ages} |', flush=True)


if __name__ == '__main__':
    main()
