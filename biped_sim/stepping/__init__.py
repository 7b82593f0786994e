"""The simulator's stepping policy: command checks and realtime pacing (no ROS)."""
