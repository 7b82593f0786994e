"""The controllers: dynamics, gait, tracking, ZMP estimation, GARIC and the torque mux."""

# First: it pins the math kernels before numpy loads (biped_sim.runtime.cpu_kernels).
import biped_sim  # noqa: F401
