"""Every executable exits 0, without a traceback, on SIGINT (Ctrl-C) and on SIGTERM."""

import os
import signal
import subprocess
import sys
import time

from biped_sim.ros.harness import GraphHarness
import pytest

EXECUTABLES = {'biped_sim': 'biped_sim', 'zmp_estimator': 'zmp_estimator',
               'tracking_controller': 'tracking_controller',
               'garic_compensator': 'garic_compensator', 'torque_mux': 'torque_mux',
               'bag_recorder': 'bag_recorder'}


@pytest.mark.integration
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
@pytest.mark.parametrize('executable', sorted(EXECUTABLES))
def test_the_executable_exits_cleanly_on_a_signal(executable, sig, tmp_path):
    args = ['--ros-args']
    if executable == 'bag_recorder':
        args += ['-p', f'output:={tmp_path / "bag"}']
    proc = subprocess.Popen([os.path.join(os.path.dirname(sys.executable), executable)] + args,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with GraphHarness() as h:
            observer = h.helper('signal_observer')
            up = h.spin_until(lambda: EXECUTABLES[executable] in observer.get_node_names(), 60)
        assert up, f'{executable} did not come up'
        time.sleep(1.0)     # let it run a moment: the simulator publishes, GARIC learns, ...
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    for bad in ('Traceback', 'Failed to publish log message', 'RCLError'):
        assert bad not in err + out, err


INTERRUPTED_NODE = """
import os
import signal
import sys
from biped_sim.ros.node_main import run_node
from biped_sim.ros.pubsub import make_timer
from rclpy.node import Node


class Interrupted(Node):
    def __init__(self):
        super().__init__('interrupted')
        self.declare_parameter('executor', sys.argv[1])
        make_timer(self, 0.05, self.tick)

    def tick(self):
        os.kill(os.getpid(), signal.SIGINT)     # Ctrl-C while a callback runs
        total = sum(range(100_000))             # Python code after it, as in any callback
        print('callback completed', total, flush=True)


sys.exit(run_node(Interrupted, 'interrupted'))
"""


@pytest.mark.parametrize('executor', ['events', 'single_threaded'])
def test_ctrl_c_inside_a_callback_ends_the_executable_quietly(executor):
    # The race CI met: SIGINT reached Python inside a timer callback; Python's KeyboardInterrupt
    # escaped it (at its first line, before any try) and the EventsExecutor logged it as fatal.
    proc = subprocess.run([sys.executable, '-c', INTERRUPTED_NODE, executor],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0, proc.stderr
    for bad in ('Traceback', 'FATAL', 'Exception in', 'KeyboardInterrupt'):
        assert bad not in proc.stderr + proc.stdout, proc.stderr
    # No KeyboardInterrupt cut the callback short: rclpy's handler alone ended the spin.
    assert 'callback completed' in proc.stdout, proc.stdout + proc.stderr
