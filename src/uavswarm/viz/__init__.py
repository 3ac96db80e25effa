"""Plots of trajectories and metrics."""
