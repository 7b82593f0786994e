"""The simulator and the controllers on two "hosts": network namespaces joined by a veth pair.

The test makes both namespaces and the link itself (root and iproute2; skipped with the reason
where that is not permitted), limits DDS to that link (UDP only, discovery on the subnet) and
removes everything afterwards. The lockstep walk crosses the link; with the link cut for 3 s
the simulator waits for the command of its current state (sim time stands still, nothing
falls), and when the link comes back the walk goes on.
"""

import os
import subprocess
import sys
import time

from biped_sim.ros.harness import stop_processes
import pytest

pytestmark = pytest.mark.integration

PREFIX = f'bg{os.getpid() % 10000}'
SIM_NS, CTL_NS = f'{PREFIX}_sim', f'{PREFIX}_ctl'
SIM_IF, CTL_IF = f'{PREFIX}s', f'{PREFIX}c'
ADDRESS = {SIM_NS: '10.231.7.1/24', CTL_NS: '10.231.7.2/24'}
# Prints the simulator's sim time, fallen flag and waiting flag from /diagnostics, one line each.
OBSERVER = """
import rclpy
from biped_sim.nodes.sim_node import DIAGNOSTIC_NAME
from biped_sim.ros.messages import diagnostic_values
from diagnostic_msgs.msg import DiagnosticArray
rclpy.init()
node = rclpy.create_node('across_hosts_observer')
def on(msg):
    v = diagnostic_values(msg, DIAGNOSTIC_NAME)
    if v:
        print(v['sim_time_s'], v['fallen'], v.get('waiting', ''), flush=True)
node.create_subscription(DiagnosticArray, '/diagnostics', on, 10)
rclpy.spin(node)
"""


def ip(*args, ns=None, check=True):
    """Run `ip ARGS` (in namespace `ns`)."""
    cmd = (['ip', 'netns', 'exec', ns, 'ip'] if ns else ['ip']) + list(args)
    return subprocess.run(cmd, capture_output=True, text=True, check=check)


@pytest.fixture
def two_hosts():
    try:
        ip('netns', 'add', SIM_NS)
    except (OSError, subprocess.CalledProcessError) as err:
        pytest.skip(f'network namespaces are not permitted here: {err}')
    try:
        ip('netns', 'add', CTL_NS)
        ip('link', 'add', SIM_IF, 'type', 'veth', 'peer', 'name', CTL_IF)
        for ns, dev in ((SIM_NS, SIM_IF), (CTL_NS, CTL_IF)):
            ip('link', 'set', dev, 'netns', ns)
            ip('addr', 'add', ADDRESS[ns], 'dev', dev, ns=ns)
            ip('link', 'set', dev, 'up', ns=ns)
            ip('link', 'set', 'lo', 'up', ns=ns)
        yield
    finally:
        for ns in (SIM_NS, CTL_NS):
            ip('netns', 'delete', ns, check=False)     # takes its end of the veth pair along


def start(ns, argv, **kw):
    """Start `argv` in namespace `ns` with DDS limited to the link (UDP, subnet discovery)."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET',
               FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
    return subprocess.Popen(['ip', 'netns', 'exec', ns] + argv, env=env, text=True, **kw)


def test_the_walk_crosses_the_link_waits_while_it_is_cut_and_goes_on(two_hosts):
    exe = os.path.dirname(sys.executable)
    args = ['--ros-args', '-p', 'diagnostics_period_s:=0.2']
    procs = [start(CTL_NS, [os.path.join(exe, n)] + args, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
             for n in ('zmp_estimator', 'tracking_controller', 'torque_mux')]
    procs.append(start(SIM_NS, [os.path.join(exe, 'biped_sim')] + args,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    observer = start(SIM_NS, [sys.executable, '-c', OBSERVER], stdout=subprocess.PIPE,
                     stderr=subprocess.DEVNULL)
    procs.append(observer)

    def sim_time_after(wall_s, until=None):
        """Read the observer for `wall_s` (or until sim time >= `until`); return the last line."""
        end, last = time.monotonic() + wall_s, None
        while time.monotonic() < end:
            line = observer.stdout.readline()
            if not line:
                break
            t, fallen, waiting = (line.split() + [''])[:3]
            last = (float(t), fallen == 'true', waiting)
            if until is not None and last[0] >= until:
                break
        return last

    try:
        walked = sim_time_after(240, until=2.0)
        assert walked and walked[0] >= 2.0 and not walked[1], walked
        ip('link', 'set', SIM_IF, 'down', ns=SIM_NS)          # cut
        cut_at = sim_time_after(0.5)[0]
        during = sim_time_after(3.0)
        assert not during[1] and during[0] - cut_at < 0.05, (cut_at, during)
        ip('link', 'set', SIM_IF, 'up', ns=SIM_NS)            # restore
        after = sim_time_after(240, until=during[0] + 2.0)
        assert after[0] >= during[0] + 2.0 and not after[1], (during, after)
    finally:
        stop_processes(procs)
