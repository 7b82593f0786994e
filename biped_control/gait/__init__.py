"""The nominal gait: footsteps, preview control, whole-body IK, scenarios."""
