"""The simulator side: robot description, PyBullet core and the simulator node."""
