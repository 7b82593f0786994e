"""Soak: the graph as separate processes, repeated trials for minutes; memory and deadlines.

    .venv/bin/python bench/soak.py [--minutes 10] [--stepping realtime] [--trial-s 4] [--garic]
        [--executor events] [--realtime-hold-s S]

Starts the nodes as separate processes (the four of the base graph, and `garic_compensator`
with --garic), and resets the simulator every `--trial-s` seconds of sim time (a new trial:
the robot starts again, every node sees the new episode). Every 30 s of wall time it samples
each process's resident memory (VmRSS, /proc, Linux); at the end it prints the growth per
process between the first sample after one minute (warm) and the last, the trials run, and the
simulator's counters from /diagnostics: missed deadlines, fallback steps, realtime periods
dropped, command ages, rejected commands, falls. A bench, not a test: nothing here asserts.
"""

import argparse
import os
import subprocess
import sys
import time
from typing import Dict, List

from biped_sim.nodes.sim_node import DIAGNOSTIC_NAME
from biped_sim.ros import topics
from biped_sim.ros.harness import GraphHarness, keep_dds_local, stop_processes
from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import Trigger

BASE = ('biped_sim', 'zmp_estimator', 'tracking_controller', 'torque_mux')
SAMPLE_S = 30.0
WARM_S = 60.0


def rss_mib(pid: int) -> float:
    """Return a process's resident set size [MiB] (0 if it is gone)."""
    try:
        with open(f'/proc/{pid}/status', encoding='ascii') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def main() -> None:
    """Run the soak and print the report."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--minutes', type=float, default=10.0)
    ap.add_argument('--stepping', choices=('lockstep', 'realtime'), default='realtime')
    ap.add_argument('--trial-s', type=float, default=4.0)
    ap.add_argument('--garic', action='store_true')
    ap.add_argument('--executor', choices=('single_threaded', 'events'), default='events')
    ap.add_argument('--realtime-hold-s', type=float, default=None,
                    help="the simulator's realtime_hold_s (default: its own)")
    args = ap.parse_args()
    keep_dds_local()
    nodes = BASE + (('garic_compensator',) if args.garic else ())
    exe = os.path.dirname(sys.executable)
    extra = ([] if args.realtime_hold_s is None
             else ['-p', f'realtime_hold_s:={args.realtime_hold_s}'])
    args_of = ['--ros-args', '-p', 'diagnostics_period_s:=1.0', '-p',
               f'stepping:={args.stepping}', '-p', f'executor:={args.executor}'] + extra
    procs = {n: subprocess.Popen([os.path.join(exe, n)] + args_of, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.DEVNULL) for n in nodes}
    memory: Dict[str, List[float]] = {n: [] for n in nodes}
    diag: Dict[str, str] = {}
    trials, falls, fell_this_trial, reset_at_s = 0, 0, False, 0.0
    try:
        with GraphHarness() as h:
            helper = h.helper('soak_observer')

            def on_diagnostics(msg: DiagnosticArray) -> None:
                nonlocal falls, fell_this_trial
                for status in msg.status:
                    if status.name == DIAGNOSTIC_NAME:
                        diag.update({kv.key: kv.value for kv in status.values})
                        # A report from before the last reset is the last trial's.
                        if (diag.get('fallen') == 'true' and not fell_this_trial
                                and float(diag['sim_time_s']) > reset_at_s):
                            fell_this_trial, falls = True, falls + 1

            helper.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_diagnostics, 10)
            reset = helper.create_client(Trigger, '/biped_sim/reset')
            h.spin_until(lambda: reset.service_is_ready() and 'sim_time_s' in diag, 120)
            start = time.monotonic()
            next_sample, trial_start = start + WARM_S, float(diag['sim_time_s'])
            while time.monotonic() - start < args.minutes * 60.0:
                h.spin_for(0.2)
                if time.monotonic() >= next_sample:
                    next_sample += SAMPLE_S
                    for n, p in procs.items():
                        memory[n].append(rss_mib(p.pid))
                if float(diag['sim_time_s']) - trial_start >= args.trial_s:
                    future = reset.call_async(Trigger.Request())
                    h.spin_until(future.done, 30)
                    trials += 1
                    fell_this_trial = False
                    # 'reset to the initial state at t = X s'
                    reset_at_s = float(future.result().message.split('t = ')[1].split()[0])
                    h.spin_for(1.5)                  # a diagnostics period of the new trial
                    trial_start = float(diag['sim_time_s'])
            alive = {n: p.poll() is None for n, p in procs.items()}
    finally:
        stop_processes(procs.values())
    print(f'soak: {args.minutes:g} min, {args.stepping} stepping, executor {args.executor}, '
          f'{len(nodes)} processes, '
          f'{trials} trials of {args.trial_s:g} s sim time, falls seen {falls}')
    print('| process | alive at the end | RSS warm [MiB] | RSS end [MiB] | growth [MiB] |')
    print('| --- | --- | --- | --- | --- |')
    for n, series in memory.items():
        if series:
            print(f'| {n} | {alive[n]} | {series[0]:.1f} | {series[-1]:.1f} | '
                  f'{series[-1] - series[0]:+.1f} |')
    keys = ('sim_time_s', 'missed_deadlines', 'fallback_steps', 'realtime_periods_dropped',
            'applied_command_age_0_periods', 'applied_command_age_1_periods',
            'applied_command_age_2+_periods', 'accepted', 'stale', 'future')
    print('simulator: ' + ', '.join(f'{k} {diag.get(k, "-")}' for k in keys))


if __name__ == '__main__':
    main()
