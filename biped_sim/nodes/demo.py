"""Simulator demo, headless: the robot stands on the 3/2 deg slope, then its controller dies.

``python -m biped_sim.nodes.demo`` (or ``make demo``). The simulator node and a joint-space PD test
controller run in-process in lockstep; the demo prints what the sole sensors measure and what the
safety fallback does. It exercises the foundation only: the walking controllers come later.
"""

import argparse
import sys
import time
from typing import List, Optional

from biped_sim.nodes.sim_node import SimNode
from biped_sim.physics.plant import GRAVITY_M_S2
from biped_sim.physics.sole_wrench import measured_zmp_world_m
from biped_sim.ros.harness import GraphHarness, PDHoldNode
import numpy as np


def main(argv: Optional[List[str]] = None) -> int:
    """Run the demo and print a short report."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--stand-s', type=float, default=3.0, help='sim seconds under PD')
    ap.add_argument('--slope', type=float, nargs=2, default=(3.0, 2.0),
                    metavar=('SAGITTAL_DEG', 'FRONTAL_DEG'))
    args = ap.parse_args(argv)
    with GraphHarness() as h:
        sim = h.add(SimNode, {'slope_sagittal_deg': args.slope[0],
                              'slope_frontal_deg': args.slope[1], 'command_timeout_s': 0.01,
                              'initial_state': 'standing'})
        pd = h.add(PDHoldNode)
        samples = []

        def sample_last_second() -> bool:
            if sim.t_ns >= (args.stand_s - 1.0) * 1e9:
                state = sim.physics.state()
                samples.append((sum(w.force_n[2] for w in state.sole_wrenches.values()),
                                measured_zmp_world_m(state), sim.physics.com_world_m()))
            return sim.t_ns >= args.stand_s * 1e9

        wall0 = time.monotonic()
        h.spin_until(sample_last_second, timeout_s=600)
        wall = time.monotonic() - wall0
        state = sim.physics.state()
        fz = np.mean([s[0] for s in samples])
        cop = np.mean([s[1] for s in samples], axis=0)
        com = np.mean([s[2] for s in samples], axis=0)
        print(f'standing {sim.t_ns * 1e-9:.2f} s on a {args.slope[0]:g}/{args.slope[1]:g} deg '
              f'slope in {wall:.2f} s wall ({sim.t_ns * 1e-9 / wall:.2f}x real time)')
        print('mean over the last second of standing:')
        physics = sim.physics
        weight_normal = physics.total_mass_kg * GRAVITY_M_S2 * physics.ground_rotation[2, 2]
        print(f'  sum of sole normal forces {fz:7.1f} N   '
              f'(m g cos(slope) = {weight_normal:.1f} N)')
        print(f'  CoP from sole wrenches  x {cop[0]:+.4f} m  y {cop[1]:+.4f} m')
        print(f'  CoM (ground truth)      x {com[0]:+.4f} m  y {com[1]:+.4f} m')
        print(f'  fallen: {state.fallen}')
        h.remove(pd)
        t_stop = sim.t_ns
        h.spin_for(0.3)
        c = sim.gate.counters
        print('controller removed; 0.3 s of wall time later (lockstep waits for its command):')
        print(f'  sim time {sim.t_ns * 1e-9:.3f} s (was {t_stop * 1e-9:.3f} s), missed '
              f"deadlines {c['missed_deadlines']}, fallback steps {c['fallback_steps']}, "
              f'fallen: {sim.physics.fallen}')
        h.executor.add_node(pd)
    return 0


if __name__ == '__main__':
    sys.exit(main())
