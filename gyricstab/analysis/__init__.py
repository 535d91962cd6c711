"""What the package computes for a tethered system: equilibrium, linear model, state space,
simulation and confirmation, sweeps and their charts."""
