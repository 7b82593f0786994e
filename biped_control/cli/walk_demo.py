"""Walking demo, headless: the four-node graph walks 10 steps on P1 alone, flat and on the slope.

``python -m biped_control.cli.walk_demo`` (or ``make demo``). Spins biped_sim, zmp_estimator,
tracking_controller and torque_mux in one process, in lockstep, and prints what happened.
"""

import argparse
import sys
import time
from typing import List, Optional

from biped_control.nodes.mux_node import TorqueMuxNode
from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_control.nodes.tracking_node import TrackingNode
from biped_control.nodes.zmp_node import ZmpEstimatorNode
from biped_sim.ros import topics
from biped_sim.ros.harness import GraphHarness, TopicLog
from biped_sim.ros.messages import zmp_error_by_stamp
from geometry_msgs.msg import PointStamped
import numpy as np


def walk(slope, steps: int) -> str:
    """Run one walk through the graph; return a summary line."""
    shared = {'scenario': 'walk', 'steps': steps, 'slope_sagittal_deg': slope[0],
              'slope_frontal_deg': slope[1]}
    with GraphHarness() as h:
        sim = h.add(ScenarioSimNode, shared)
        log = TopicLog(h.helper(), {topics.ZMP: PointStamped, topics.ZMP_NOMINAL: PointStamped},
                       depth=100000)
        for cls in (ZmpEstimatorNode, TrackingNode, TorqueMuxNode):
            h.add(cls, shared)
        end_s = 1.0 + 0.75 * steps + 1.0
        x0 = sim.physics.state().base_position_world_m[0]
        wall0 = time.monotonic()
        h.spin_until(lambda: sim.t_ns >= end_s * 1e9 or sim.physics.fallen, 3600)
        wall = time.monotonic() - wall0
        h.spin_for(0.1)
        _, err = zmp_error_by_stamp(log.messages[topics.ZMP], log.messages[topics.ZMP_NOMINAL])
        rms = np.sqrt(np.mean(err**2, axis=0)) * 100
        dist = sim.physics.state().base_position_world_m[0] - x0
        outcome = f'FELL at t = {sim.t_ns * 1e-9:.2f} s' if sim.physics.fallen else 'no fall'
        return (f'{slope[0]:g}/{slope[1]:g} deg slope: {outcome}, pelvis moved {dist:.2f} m in '
                f'{sim.t_ns * 1e-9:.2f} s of sim time ({wall:.1f} s wall), RMS ZMP error vs '
                f'nominal x {rms[0]:.2f} cm, y {rms[1]:.2f} cm')


def main(argv: Optional[List[str]] = None) -> int:
    """Run the demo on flat ground and on the paper's slope."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=int, default=10)
    args = ap.parse_args(argv)
    print('computed-torque tracking (P1) alone, the nominal gait of 0.40 m steps in 0.75 s')
    for slope in ((0.0, 0.0), (3.0, 2.0)):
        print(walk(slope, args.steps), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
