"""The tracking law (P1, eq. 2) and the torque sum P = P1 + P2."""
