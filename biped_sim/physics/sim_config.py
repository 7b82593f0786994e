"""The simulation's physical settings (`SimConfig`): time steps, ground slope, contact, falls."""

from dataclasses import dataclass


@dataclass(frozen=True)
class SimConfig:
    """Physical settings of the simulation (validated by the node's parameter specs)."""

    physics_dt_s: float = 0.001
    control_period_s: float = 0.002
    slope_sagittal_deg: float = 0.0   # ground rises along +x
    slope_frontal_deg: float = 0.0    # ground rises along +y
    friction: float = 1.0             # Coulomb coefficient, feet and ground
    fall_height_m: float = 0.55       # pelvis closer to the ground plane than this: fallen
    fall_tilt_deg: float = 45.0       # trunk tilted further from the plane normal: fallen
    settle_steps: int = 20            # physics steps that let a static start load its soles
    solver_iterations: int = 50       # Bullet's constraint-solver iterations (its default: 50)
    sole_stiffness_n_m: float = 0.0   # per sole contact point; 0: Bullet's rigid contact
    sole_damping_n_s_m: float = 0.0   # per sole contact point, with a stiffness

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return max(1, int(round(self.control_period_s / self.physics_dt_s)))

    @property
    def control_period_ns(self) -> int:
        """The control period as stepped (a whole number of physics steps) [ns of sim time]."""
        return int(round(self.substeps * self.physics_dt_s * 1e9))
