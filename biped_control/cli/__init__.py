"""Console scripts (nothing imports them)."""
