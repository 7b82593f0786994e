"""Closed-loop real-time factor of the base graph (sim + ZMP estimator + tracking + mux).

    .venv/bin/python bench/bench_graph.py [--seconds 9.5]

In-process (one executor, lockstep) and as four separate processes over DDS on loopback, once
per executor (the shared `executor` parameter) and simulator stepping (`lockstep`, `realtime`).
For the separate processes it also prints each process's CPU time per 2 ms control period (from
/proc, Linux), whether the robot was still upright at the end (the 10-step walk), and, for
realtime stepping, how old the applied commands were (the simulator's diagnostics).
"""

import argparse
import os
import subprocess
import sys
import time
from typing import Dict, Tuple

from biped_control.nodes.mux_node import TorqueMuxNode
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.nodes.zmp_node import ZmpEstimatorNode
from biped_sim.nodes.sim_node import DIAGNOSTIC_NAME
from biped_sim.physics.plant import SimConfig
from biped_sim.ros import topics
from biped_sim.ros.harness import GraphHarness, keep_dds_local, stop_processes
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry

NODES = ('biped_sim', 'zmp_estimator', 'tracking_controller', 'torque_mux')
CONTROL_PERIOD_S = SimConfig().control_period_s    # the node's default, config/biped.yaml
DIAG_PERIOD_S = 0.2          # the simulator's diagnostics period during the bench [s, wall]
REALTIME_HOLD_S = 0.1         # realtime stepping: a command 50 periods old is stale [s]
AGES = ('0', '1', '2+')


def in_process(seconds: float) -> float:
    """Return the real-time factor of the graph spun in one executor."""
    with GraphHarness() as h:
        sim = h.add(ScenarioSimNode)
        for cls in (ZmpEstimatorNode, TrackingNode, TorqueMuxNode):
            h.add(cls)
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


def _cpu_s(pid: int) -> float:
    """Return the user + system CPU time of process `pid` [s]."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def separate_processes(seconds: float, executor: str, stepping: str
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
             for n in NODES]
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
            c0 = [_cpu_s(p.pid) for p in procs]
            h.spin_until(lambda: samples[-1][1] >= seconds, 600)
            w1, s1 = samples[-1]
            c1 = [_cpu_s(p.pid) for p in procs]
            periods = (s1 - s0) / CONTROL_PERIOD_S
            cpu = {n: (b - a) / periods * 1e3 for n, a, b in zip(NODES, c0, c1)}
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
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=9.5)
    args = ap.parse_args()
    print(f'in-process graph (4 nodes, one executor): {in_process(args.seconds):.2f}x real time')
    for stepping in ('lockstep', 'realtime'):
        for executor in ('single_threaded', 'events'):
            rtf, cpu, diag = separate_processes(args.seconds, executor, stepping)
            per = ', '.join(f'{n} {ms:.2f}' for n, ms in cpu.items())
            print(f'separate processes (4, DDS on loopback, {stepping} stepping, executor '
                  f'{executor}): {rtf:.2f}x real time; fallen: {diag.get("fallen", "?")}, '
                  f'x = {diag.get("x_m", "?")} m at {args.seconds:g} s; '
                  f'CPU ms per control period: {per}')
            if stepping == 'realtime':
                ages = [int(diag.get(f'applied_command_age_{a}_periods', 0)) for a in AGES]
                shares = ', '.join(f'{a}: {100 * n / max(1, sum(ages)):.0f} %'
                                   for a, n in zip(AGES, ages))
                print(f'    applied commands by age in control periods: {shares}; fallback '
                      f'steps {diag.get("fallback_steps", "?")}; periods dropped '
                      f'{diag.get("realtime_periods_dropped", "?")}')


if __name__ == '__main__':
    main()
