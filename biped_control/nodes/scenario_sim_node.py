"""The `biped_sim` executable: the simulator node with the controllers' scenarios.

``ros2 run biped_garic biped_sim`` (parameters: config/biped.yaml, its biped_sim keys). The
simulator (`biped_sim.nodes.sim_node.SimNode`) starts where the nominal gait of the shared
scenario keys starts and applies its scheduled deviation; the scenario comes from here, the
controllers' package, so that `biped_sim` never imports `biped_control`.
"""

import sys

from biped_control.gait.scenarios import simulator_scenario
from biped_sim.nodes.sim_node import SimNode
from biped_sim.ros.node_main import run_node


class ScenarioSimNode(SimNode):
    """`SimNode` whose `initial_state: scenario` is the shared scenario keys' nominal start."""

    def __init__(self, **kwargs):
        """Build the simulator node with `simulator_scenario` as its scenario source."""
        super().__init__(scenario_source=simulator_scenario, **kwargs)


def main(args=None) -> int:
    """Entry point of ``ros2 run biped_garic biped_sim``."""
    return run_node(ScenarioSimNode, 'biped_sim', args)


if __name__ == '__main__':
    sys.exit(main())
