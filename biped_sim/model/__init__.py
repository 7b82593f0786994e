"""The robot description: joint table, frames, URDF and its generator, transforms."""
