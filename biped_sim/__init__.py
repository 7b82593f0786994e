"""The simulator side: robot description, PyBullet core and the simulator node."""

from biped_sim.runtime import cpu_kernels

# Before numpy loads (every entry point imports this package first): `cpu_kernels` says why.
cpu_kernels.pin()
