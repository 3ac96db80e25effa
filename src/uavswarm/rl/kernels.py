"""Compiled neighbour sensing of the RL environment (numba, parallel over all agents of all
swarms): one pass over the pairs of each swarm gives each agent's ``K`` nearest neighbours
within the sensing range as observation rows, its nearest-neighbour distance and the swarm's
pair-distance sum.

The same arithmetic as the NumPy reference :func:`uavswarm.rl.observations.observe`:
``d_ij = sqrt(Σ_k (p_jk - p_ik)²)`` summed in axis order, neighbours ordered by distance then
index, ``dp = p_j - p_i``, ``dv = v_j - v_i``; the rows are bit-identical (tested).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, prange

from uavswarm import kernels as _core  # noqa: F401  (sets OMP_WAIT_POLICY before numba starts)

Array = np.ndarray

_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}


def _sense(p: Array, v: Array, r: float, k: int, rows: Array, nearest: Array,
          pair_sum: Array) -> None:
    """Fill ``rows (B, N, K, 2·dim + 1)`` with ``(p_j - p_i, v_j - v_i, 1)`` of the ``K``
    nearest ``j ≠ i`` within ``r`` (zeros past the last), ``nearest (B, N)`` with
    ``min_{j≠i} d_ij`` (``inf`` for one agent) and ``pair_sum (B, N)`` with ``Σ_{j≠i} d_ij``
    (the swarm's ``Σ_{i<j} d_ij`` is half its sum over ``i``)."""
    b_n, n, dim = p.shape
    for t in prange(b_n * n):
        b, i = t // n, t % n
        best_d = np.full(k, np.inf)
        best_j = np.full(k, -1, dtype=np.int64)
        near = np.inf
        total = 0.0
        for j in range(n):
            if j == i:
                continue
            s = 0.0
            for a in range(dim):
                diff = p[b, i, a] - p[b, j, a]
                s += diff * diff
            d = math.sqrt(s)
            total += d
            if d < near or (not d == d):
                near = d if d == d else np.nan
            if k > 0 and d <= r and d < best_d[k - 1]:
                m = k - 1  # insert, keeping equal distances in index order
                while m > 0 and best_d[m - 1] > d:
                    best_d[m] = best_d[m - 1]
                    best_j[m] = best_j[m - 1]
                    m -= 1
                best_d[m] = d
                best_j[m] = j
        nearest[b, i] = near
        pair_sum[b, i] = total
        for m in range(k):
            j = best_j[m]
            if j < 0:
                for c in range(2 * dim + 1):
                    rows[b, i, m, c] = 0.0
                continue
            for a in range(dim):
                rows[b, i, m, a] = p[b, j, a] - p[b, i, a]
                rows[b, i, m, dim + a] = v[b, j, a] - v[b, i, a]
            rows[b, i, m, 2 * dim] = 1.0


sense = njit(parallel=True, **_OPTS)(_sense)
sense_serial = njit(**_OPTS)(_sense)
"""The same kernel on one thread: no parallel region to wake (whose fixed cost dominates a
small batch on a loaded machine)."""

PARALLEL_SENSING_AGENTS = 4096
"""From this many agents in a batch (``B·N``) :func:`sense_auto` runs in parallel."""


def sense_auto(p: Array, v: Array, r: float, k: int, rows: Array, nearest: Array,
               pair_sum: Array) -> None:
    """:func:`sense` for large batches, :func:`sense_serial` below
    :data:`PARALLEL_SENSING_AGENTS` agents."""
    fn = sense if p.shape[0] * p.shape[1] >= PARALLEL_SENSING_AGENTS else sense_serial
    fn(p, v, r, k, rows, nearest, pair_sum)
