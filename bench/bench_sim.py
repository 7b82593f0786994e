"""Simulator benchmarks: sim-only stepping rate and the in-process lockstep round trip.

    .venv/bin/python bench/bench_sim.py [--seconds 5]

Prints one line per figure; copy them into bench/RESULTS.md with the machine and the date.
"""

import argparse
import time

from biped_control.nodes.scenario_sim_node import ScenarioSimNode
from biped_sim.physics.pd_hold import pd_hold_torque
from biped_sim.physics.plant import BipedPhysics, standing_initial_state
from biped_sim.physics.sim_config import SimConfig
from biped_sim.ros.harness import GraphHarness, PDHoldNode


def bench_core(sim_seconds: float, quiet: bool = False) -> float:
    """Print physics steps per wall second, standing under a PD hold; return the RTF."""
    sim = BipedPhysics(SimConfig())
    q_ref = standing_initial_state(sim.config.slope_sagittal_deg).q_rad
    periods = int(sim_seconds / sim.config.control_period_s)
    contacts = 0
    t0 = time.perf_counter()
    for _ in range(periods):
        s = sim.state()
        contacts += all(w.force_n[2] > 50 for w in s.sole_wrenches.values())
        sim.step(pd_hold_torque(q_ref, s.q_rad, s.qd_rad_s))
    wall = time.perf_counter() - t0
    steps = periods * sim.config.substeps
    sim.close()
    if not quiet:
        print(f'sim-only (state read + 2 x 1 ms physics per 2 ms period, 18 joints, both feet '
              f'in contact {contacts / periods:.0%} of periods): {steps / wall:,.0f} physics '
              f'steps/s, {sim_seconds / wall:.2f}x real time')
    return sim_seconds / wall


def bench_lockstep(sim_seconds: float) -> None:
    """Wall time of one lockstep cycle: state out, PD command back, physics step."""
    with GraphHarness() as h:
        sim = h.add(ScenarioSimNode)
        h.add(PDHoldNode)
        h.spin_until(lambda: sim.t_ns > 0, 10)          # first command received
        t_start, n_start = time.perf_counter(), sim.t_ns
        h.spin_until(lambda: sim.t_ns >= n_start + sim_seconds * 1e9, 600)
        wall = time.perf_counter() - t_start
        cycles = (sim.t_ns - n_start) / sim.period_ns
    print(f'in-process lockstep through rclpy (sim node + PD node, one executor): '
          f'{wall / cycles * 1e3:.3f} ms per 2 ms cycle, {cycles / wall:,.0f} cycles/s, '
          f'{(sim.t_ns - n_start) * 1e-9 / wall:.2f}x real time')


def main() -> None:
    """Run both benchmarks."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seconds', type=float, default=5.0, help='sim seconds per benchmark')
    args = ap.parse_args()
    bench_core(args.seconds)
    bench_lockstep(args.seconds)


if __name__ == '__main__':
    main()
