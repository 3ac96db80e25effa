"""The registry of snapshot metrics, :data:`metric_functions`, with the built-ins registered.

A plugin adds its own with ``@metric_functions.register(name, of="p", summary=None)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavswarm.metrics.graph import algebraic_connectivity, deviation_energy, normalised_connectivity
from uavswarm.metrics.snapshot import (
    clustering_metric,
    clustering_metric_mean,
    cohesion_radius,
    mean_nearest_neighbour_distance,
    min_pairwise_distance,
    order_parameter,
    order_parameter_headings,
    pair_distance_sum,
    velocity_mismatch,
)
from uavswarm.registry import Registry

Array = np.ndarray


@dataclass(frozen=True)
class Metric:
    """A registered snapshot metric: ``fn(snapshot, **kw) -> (...)`` of the positions
    (``of = "p"``) or velocities (``of = "v"``) ``(..., N, dim)``.  With ``summary = "key"``,
    :func:`uavswarm.sim.summary.summarize` writes ``key`` = ``fn`` of each member's final snapshot
    (the built-ins are summarised by their own windowed entries and leave it ``None``)."""

    name: str
    fn: Callable[..., Array]
    of: str = "p"
    summary: str | None = None

    def __post_init__(self) -> None:
        if self.of not in ("p", "v"):
            raise ValueError(f"metric {self.name!r}: of = {self.of!r}, allowed 'p' or 'v'")

    def __call__(self, *args: Any, **kw: Any) -> Array:
        return self.fn(*args, **kw)


metric_functions: Registry[Metric] = Registry("metric", make=Metric)
"""Snapshot metrics by name: ``@metric_functions.register(name, of="p", summary=None)``."""


for _fn in (pair_distance_sum, clustering_metric, clustering_metric_mean, min_pairwise_distance,
            mean_nearest_neighbour_distance, cohesion_radius, velocity_mismatch,
            deviation_energy, algebraic_connectivity, normalised_connectivity, order_parameter,
            order_parameter_headings):
    metric_functions.register(_fn.__name__, _fn)
del _fn
