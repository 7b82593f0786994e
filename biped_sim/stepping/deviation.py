"""When a scenario's joint deviation is applied: one schedule for the simulator node and the study.

Pure Python. A `SimScenario` may displace the joints once, mid-walk (the paper's initial
deviation, given at the start of its half-step). The deviation is due at the first state whose
nominal time reaches `perturb_at_s`; it is applied to that state before anything answers it, so
the controllers never see the undisplaced state of that period.
"""

from typing import Optional

from biped_sim.physics.initial_state import SimScenario
import numpy as np

#: Time tolerance [s]: a period whose nominal time is within this of `perturb_at_s` is due.
TIME_TOL_S = 1e-9


class DeviationSchedule:
    """The pending deviation of one episode of a scenario (none without a scenario)."""

    def __init__(self, scenario: Optional[SimScenario]):
        """Start with the deviation pending if `scenario` schedules one."""
        self.scenario = scenario
        self.pending = False
        self.restart()

    def restart(self) -> None:
        """Make the deviation pending again (a new episode)."""
        self.pending = self.scenario is not None and self.scenario.perturb_at_s is not None

    def due(self, t_episode_s: float) -> bool:
        """Return True exactly once: at the first state at or after the deviation's time.

        Args:
            t_episode_s: the state's sim time since the episode started [s].
        """
        if not self.is_due(t_episode_s):
            return False
        self.pending = False
        return True

    def is_due(self, t_episode_s: float) -> bool:
        """Return whether the deviation is due at `t_episode_s` (as `due`, but it stays so)."""
        sc = self.scenario
        return self.pending and sc.t_start_s + t_episode_s >= sc.perturb_at_s - TIME_TOL_S

    def apply_if_due(self, physics, t_episode_s: float) -> Optional[np.ndarray]:
        """Displace `physics`' joints if the deviation is due; return what was applied [rad].

        Args:
            physics: the plant (`BipedPhysics` or anything with its `perturb_joints`).
            t_episode_s: the current state's sim time since the episode started [s].

        Returns:
            The deviation applied (18) [rad], or None when none was due.
        """
        if not self.due(t_episode_s):
            return None
        return physics.perturb_joints(self.scenario.deviation_rad, self.scenario.perturb_stance)
