"""Shared pieces of the kernels: compile options, the compiled pair law, the schedule look-up
of ``η(d)`` and batch reshaping."""

from __future__ import annotations

import os
from typing import Any

# libgomp's default active wait makes every parallel region cost tens of ms as soon as the cores
# are shared (measured: 60 ms per call on a loaded 2-core machine, 0.1 ms passive).  Must be set
# before numba starts its OpenMP pool; a user's own setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np
from numba import njit

from uavswarm.fields import pair_weight

Array = np.ndarray

OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}
"""Compile options of the scalar kernels: cached, GIL released, NumPy's error model (``x/0``
gives ``inf``/``NaN``, no exception), strict IEEE arithmetic (no fast-math)."""
pair_law = njit(inline="always", **OPTS)(pair_weight)
"""The pair law :func:`uavswarm.fields.pair_weight`, compiled into every pair kernel."""


@njit(inline="always", **OPTS)
def eta_lut(d, edges, a, b, lut, inv_bw):
    """``η(d)`` of a piecewise-affine schedule, segment ``k`` exactly as
    ``np.searchsorted(edges, d, "left")`` (``edges[k-1] < d ≤ edges[k]``): a look-up table on a
    grid finer than the narrowest segment gives the start, a short exact walk the answer."""
    m = edges.size
    u = d * inv_bw
    t = int(u) if u < lut.size else lut.size - 1  # NaN and inf land on the last entry
    k = lut[t]
    while k > 0 and edges[k - 1] >= d:
        k -= 1
    while k < m and edges[k] < d:
        k += 1
    if k == m:
        return 0.0
    return a[k] + b[k] * d


def schedule_lut(edges: Array, max_size: int = 4096) -> tuple[Array, float]:
    """Look-up table of :func:`eta_lut`: ``lut[t] = #{edges < t·w}`` on a grid of step ``w`` no
    wider than the narrowest segment (capped at ``max_size`` entries; the walk stays exact)."""
    edges = np.asarray(edges, np.float64)
    widths = np.diff(np.concatenate([[0.0], edges]))
    w = max(float(widths.min()), float(edges[-1]) / max_size)
    grid = np.arange(int(edges[-1] / w) + 2) * w
    return np.searchsorted(edges, grid, side="left").astype(np.int64), 1.0 / w


def as_batch_view(p: Array) -> tuple[Array, tuple[int, ...]]:
    """``p`` as ``(B, N, dim)`` without copying where a view will do (the all-pairs kernels
    take strided arrays, so ``x[..., :2]`` is read in place)."""
    p = np.asarray(p, dtype=np.float64)
    lead = p.shape[:-2]
    return p.reshape((int(np.prod(lead)), *p.shape[-2:])), lead


def as_batch(p: Array) -> tuple[Array, tuple[int, ...]]:
    """``p`` as a C-contiguous ``(B, N, dim)`` array (the cell-list kernels)."""
    pb, lead = as_batch_view(p)
    return np.ascontiguousarray(pb), lead


