"""All-pairs kernels for batches of small swarms (the ``compiled_allpairs`` backend), the
O(N)-memory pair-distance sum, and the spaced-start check."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, prange

from uavswarm.kernels.common import OPTS, as_batch, as_batch_view, eta_lut, pair_law, schedule_lut

Array = np.ndarray

_PDS_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "fastmath": {"reassoc", "contract"}}


@njit(**_PDS_OPTS)
def _pds_row(p, bi, i):  # pragma: no cover - compiled
    n, dim = p.shape[1], p.shape[2]
    s = 0.0
    for j in range(i + 1, n):
        d2 = 0.0
        for a in range(dim):
            x = p[bi, i, a] - p[bi, j, a]
            d2 += x * x
        s += math.sqrt(d2)
    return s


@njit(parallel=True, **_PDS_OPTS)
def pair_distance_sums(p):
    """``Σ_{i<j} d_ij`` of every member of ``p (B, N, dim)`` (:func:`uavswarm.metrics.
    pair_distance_sum`'s numba backend): O(N) memory, rows ``k`` and ``N-1-k`` together per
    parallel iteration (``N - 1`` pairs each, equal work)."""
    nb, n = p.shape[0], p.shape[1]
    out = np.zeros(nb)
    half = (n + 1) // 2
    for bi in range(nb):
        acc = np.zeros(half)
        for k in prange(half):
            s = _pds_row(p, bi, k)
            if n - 1 - k != k:
                s += _pds_row(p, bi, n - 1 - k)
            acc[k] = s
        out[bi] = acc.sum()
    return out


# ============================================================================== small swarms
# Batches of many small swarms (Monte-Carlo: B = 1000 seeds x N = 20): a cell grid per member
# costs more than it saves, so these kernels loop over all pairs of each member, in parallel
# over members, with the arithmetic of the NumPy all-pairs backend.
SMALL_TABLE = 32
"""Schedules with at most this many edges find the segment by counting ``edges < d`` (branch
free, so the pair loop vectorises); longer tables use the look-up table of :func:`eta_lut`."""


@njit(inline="always", **OPTS)
def _eta_count(d, edges, a, b):
    """``η(d)`` for ``d ≤ d_0`` with the segment ``k = #{edges < d}`` (which is
    ``np.searchsorted(edges, d, "left")``), by counting: for short tables."""
    k = 0
    for e in range(edges.size):
        k += edges[e] < d
    k = min(k, edges.size - 1)  # only for d > d_0, whose weight is discarded
    return a[k] + b[k] * d


@njit(inline="always", **OPTS)
def _pair_weight(d, edges, a, b, lut, inv_bw, short, d0):
    """``w = η(d) f(d) / d = η(d) (1/d - 1/d_0) / d³`` for ``d ≤ d_0``, else 0 (NaN stays NaN:
    the NumPy backend's arithmetic, in its operation order)."""
    inv = 1.0 / d
    eta = _eta_count(d, edges, a, b) if short else eta_lut(d, edges, a, b, lut, inv_bw)
    w = pair_law(eta, inv, 1.0 / d0)
    return 0.0 if d > d0 else w


@njit(parallel=True, **OPTS)
def _repulsion_allpairs(p, edges, a, b, lut, inv_bw, d0, out):
    """All pairs of each member, any ``dim``; per row ``i`` first the weights ``w_ij`` of every
    ``j > i`` (a branch-free loop), then ``±w_ij (p_i - p_j)`` into both UAVs (Newton's third
    law).  ``p`` may be a strided view."""
    bn, n, dim = p.shape
    short = edges.size <= SMALL_TABLE
    for m in prange(bn):
        q = np.empty((dim, n))
        f = np.zeros((dim, n))
        wd = np.empty(n)
        finite = True
        for i in range(n):
            for c in range(dim):
                q[c, i] = p[m, i, c]
                finite &= math.isfinite(q[c, i])
        if not finite:
            out[m] = np.nan
            continue
        for i in range(n):
            for j in range(i + 1, n):
                d2 = 0.0
                for c in range(dim):
                    dc = q[c, i] - q[c, j]
                    d2 += dc * dc
                wd[j] = _pair_weight(math.sqrt(d2), edges, a, b, lut, inv_bw, short, d0)
            for c in range(dim):
                qi = q[c, i]
                acc = 0.0
                for j in range(i + 1, n):
                    g = wd[j] * (qi - q[c, j])
                    acc += g
                    f[c, j] -= g
                f[c, i] += acc
        for i in range(n):
            for c in range(dim):
                out[m, i, c] = f[c, i]


@njit(parallel=True, **OPTS)
def _repulsion_allpairs_2d(p, edges, a, b, lut, inv_bw, d0, out):
    """:func:`_repulsion_allpairs` written out for ``dim = 2`` (the clustering stage; 25 %
    faster, measured on 1000 × 20 UAVs), the same sums in the same order."""
    bn, n, _ = p.shape
    short = edges.size <= SMALL_TABLE
    for m in prange(bn):
        px = np.empty(n)
        py = np.empty(n)
        fx = np.zeros(n)
        fy = np.zeros(n)
        wd = np.empty(n)
        finite = True
        for i in range(n):
            px[i] = p[m, i, 0]
            py[i] = p[m, i, 1]
            finite &= math.isfinite(px[i]) and math.isfinite(py[i])
        if not finite:
            out[m] = np.nan
            continue
        for i in range(n):
            xi = px[i]
            yi = py[i]
            for j in range(i + 1, n):
                dx = xi - px[j]
                dy = yi - py[j]
                wd[j] = _pair_weight(math.sqrt(dx * dx + dy * dy), edges, a, b, lut, inv_bw,
                                     short, d0)
            ax = 0.0
            ay = 0.0
            for j in range(i + 1, n):
                gx = wd[j] * (xi - px[j])
                gy = wd[j] * (yi - py[j])
                ax += gx
                ay += gy
                fx[j] -= gx
                fy[j] -= gy
            fx[i] += ax
            fy[i] += ay
        for i in range(n):
            out[m, i, 0] = fx[i]
            out[m, i, 1] = fy[i]


@njit(parallel=True, **OPTS)
def _stats_allpairs(p, d0, count, total):
    bn, n, dim = p.shape
    for m in prange(bn):
        for i in range(n):
            count[m, i] = 0
            for c in range(dim):
                total[m, i, c] = 0.0
        for i in range(n):
            for j in range(i + 1, n):
                d2 = 0.0
                for c in range(dim):
                    dc = p[m, i, c] - p[m, j, c]
                    d2 += dc * dc
                if math.sqrt(d2) <= d0:
                    count[m, i] += 1
                    count[m, j] += 1
                    for c in range(dim):
                        total[m, i, c] += p[m, j, c]
                        total[m, j, c] += p[m, i, c]


@njit(parallel=True, **OPTS)
def _min_allpairs(p, out):
    """``sqrt(min d²)`` per member, which is ``min d`` exactly (``sqrt`` is monotone and correctly
    rounded); NaN if any position is non-finite.  ``p`` may be a strided view."""
    bn, n, dim = p.shape
    for m in prange(bn):
        best = np.inf
        bad = False
        for i in range(n):
            for c in range(dim):
                bad |= not math.isfinite(p[m, i, c])
        for i in range(n):
            for j in range(i + 1, n):
                d2 = 0.0
                for c in range(dim):
                    dc = p[m, i, c] - p[m, j, c]
                    d2 += dc * dc
                best = min(best, d2)
        out[m] = np.nan if bad else math.sqrt(best)


def repulsion_allpairs(p: Array, edges: Array, a: Array, b: Array) -> Array:
    """Net repulsion of every UAV, all pairs per batch member, compiled (same sums as the NumPy
    ``allpairs`` backend up to rounding); for batches of small swarms."""
    pb, _lead = as_batch_view(p)
    out = np.empty(pb.shape)
    lut, inv_bw = schedule_lut(edges)
    kernel = _repulsion_allpairs_2d if pb.shape[-1] == 2 else _repulsion_allpairs
    kernel(pb, np.asarray(edges, np.float64), np.asarray(a, np.float64),
           np.asarray(b, np.float64), lut, inv_bw, float(edges[-1]), out)
    return out.reshape(p.shape)


def neighbour_stats_allpairs(p: Array, d0: float) -> tuple[Array, Array]:
    """``(|R_i|, c_i)`` by all pairs per member, compiled (``c_i = p_i`` if ``R_i`` is empty)."""
    pb, lead = as_batch(p)
    bn, n, _dim = pb.shape
    count = np.empty((bn, n), dtype=np.int64)
    total = np.empty_like(pb)
    _stats_allpairs(pb, float(d0), count, total)
    centroid = np.where(count[..., None] > 0, total / np.maximum(count, 1)[..., None], pb)
    return count.reshape((*lead, n)), centroid.reshape(p.shape)


def min_distance_allpairs(p: Array) -> Array:
    """Exact ``min_{i<j} d_ij`` per member by all pairs, compiled (``inf`` if ``N < 2``)."""
    pb, lead = as_batch_view(p)
    if pb.shape[1] < 2:
        return np.full(lead, np.inf)
    out = np.empty(pb.shape[0])
    _min_allpairs(pb, out)
    return out.reshape(lead)


@njit(**OPTS)
def too_close_later(p, r, out):
    """``out[j] = True`` where some ``i < j`` has ``||p_i - p_j|| <= r`` (the spacing check of
    seeded starts, :func:`uavswarm.sim.mission.spaced_uniform`); ``p (N, dim)``."""
    n, dim = p.shape
    for j in range(n):
        out[j] = False
        for i in range(j):
            d2 = 0.0
            for c in range(dim):
                dc = p[i, c] - p[j, c]
                d2 += dc * dc
            if math.sqrt(d2) <= r:
                out[j] = True
                break
