"""Multi-drone RL stage."""
