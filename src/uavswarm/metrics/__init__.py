"""Metrics of a recorded run (theory.md §11): pure array functions, no I/O, no state.

Conventions (all *ours* unless tagged otherwise):

* time ``t`` is ``(T,)`` seconds; positions, velocities, sliding variables and commands are
  ``(..., T, N, dim)`` with any leading batch dimensions; a *snapshot* is ``(..., N, dim)``.
* Windows are given by ``t_start``: the samples with ``t >= t_start`` are used.
* NaN marks a sample that does not belong to the stage being measured (the mission writes NaN
  for the other stage).  Snapshot metrics return NaN for a snapshot holding any non-finite
  value.  Windowed and convergence metrics use only the *valid* samples, i.e. the time samples
  whose whole ``(N, dim)`` snapshot is finite (per batch member); a batch member with too few
  valid samples gets NaN.

The metrics live by concept: :mod:`~uavswarm.metrics.snapshot` (compactness, separation,
alignment, :func:`over_time`), :mod:`~uavswarm.metrics.graph` (the r-disk proximity graph),
:mod:`~uavswarm.metrics.series` (safety, chattering, oscillation, convergence times) and
:mod:`~uavswarm.metrics.registry` (:data:`metric_functions`, the registered snapshot metrics).
This package re-exports their public names.
"""

from __future__ import annotations

from uavswarm.metrics.distances import DENSE_PAIRS_MAX_N
from uavswarm.metrics.graph import (
    DENSE_GRAPH_MAX_N,
    algebraic_connectivity,
    deviation_energy,
    normalised_connectivity,
)
from uavswarm.metrics.registry import Metric, metric_functions
from uavswarm.metrics.series import (
    detrended_rms,
    direction_reversal_rate,
    hf_power,
    net_displacement,
    position_peak_to_peak,
    position_rms,
    quasi_sliding_band,
    reaching_time,
    safety_violations,
    settling_time,
    time_to_cluster,
    total_variation_rate,
    velocity_rms,
    zero_crossing_rate,
)
from uavswarm.metrics.snapshot import (
    NUMBA_MIN_N,
    clustering_metric,
    clustering_metric_mean,
    clustering_metrics,
    cohesion_radius,
    mean_nearest_neighbour_distance,
    min_pairwise_distance,
    nearest_neighbour_distance,
    order_parameter,
    order_parameter_headings,
    over_time,
    pair_distance_sum,
    velocity_mismatch,
)

__all__ = [
    "DENSE_GRAPH_MAX_N",
    "DENSE_PAIRS_MAX_N",
    "NUMBA_MIN_N",
    "Metric",
    "algebraic_connectivity",
    "clustering_metric",
    "clustering_metric_mean",
    "clustering_metrics",
    "cohesion_radius",
    "detrended_rms",
    "deviation_energy",
    "direction_reversal_rate",
    "hf_power",
    "mean_nearest_neighbour_distance",
    "metric_functions",
    "min_pairwise_distance",
    "nearest_neighbour_distance",
    "net_displacement",
    "normalised_connectivity",
    "order_parameter",
    "order_parameter_headings",
    "over_time",
    "pair_distance_sum",
    "position_peak_to_peak",
    "position_rms",
    "quasi_sliding_band",
    "reaching_time",
    "safety_violations",
    "settling_time",
    "time_to_cluster",
    "total_variation_rate",
    "velocity_mismatch",
    "velocity_rms",
    "zero_crossing_rate",
]
