"""Studies built on Monte Carlo results: convergence, curves, wear projection, sweeps."""
