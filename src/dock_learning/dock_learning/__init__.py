"""Reinforcement learners for vision-based docking: LSPI+, LSPI and the paper's baselines."""
