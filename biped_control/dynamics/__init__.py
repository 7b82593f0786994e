"""Rigid-body dynamics, ZMP geometry and the measured ZMP (Pinocchio, numpy)."""
