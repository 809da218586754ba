"""Simulation of pulsar observations: waterfalls, per-channel arrival times, noise (DESIGN §5)."""
