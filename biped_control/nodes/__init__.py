"""The controller nodes: thin ROS wrappers around the cores (nothing imports them)."""
