"""The controllers: dynamics, gait, tracking, ZMP estimation, GARIC and the torque mux."""
