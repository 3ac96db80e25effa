"""The simulation: the sampled-data engine, a scenario's run, the per-seed summary."""
