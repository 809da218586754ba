"""Simulation of pulsar observations: waterfalls, per-channel arrival times, noise, a real data set's grid
(``simulate.realgrid``); DESIGN §5."""
