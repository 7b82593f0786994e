"""The simulator-side nodes: the simulator and the bag recorder (thin wrappers)."""
