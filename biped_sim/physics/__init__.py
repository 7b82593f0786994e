"""The PyBullet plant and its pure parts: contacts, sole wrenches, initial state."""
