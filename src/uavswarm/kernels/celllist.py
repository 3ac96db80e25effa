"""Pair kernels over the cell list (repulsion, neighbour statistics, exact minimum distance,
pair lists) and their Python drivers: the ``celllist`` backend of :mod:`uavswarm.pairs`."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from uavswarm.kernels.cells import (
    CHUNKS,
    REACH,
    band_items,
    band_slots,
    build_cells,
    max_cells_per_axis,
    stencil_ranges,
    unsort_scalar,
    unsort_vec,
)
from uavswarm.kernels.common import OPTS, as_batch, eta_lut, pair_law, schedule_lut

Array = np.ndarray

# ============================================================================== pair kernels
@njit(parallel=True, **OPTS)
def _repulsion_cells_3d(keys, ps, ncell, cell_b, cell_lo, cell_hi, reach, edges, a, b, lut,
                        inv_bw, d0, out_sorted):
    dim = 3
    pre = d0 * d0 * (1.0 + 1e-9)
    inv_d0 = 1.0 / d0
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = stencil_ranges(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
            pb = ps[bm]
            for i in range(cell_lo[c], cell_hi[c]):
                xi = pb[i, 0]
                yi = pb[i, 1]
                zi = pb[i, 2]
                ax = 0.0
                ay = 0.0
                az = 0.0
                for q in range(m):
                    for j in range(ranges[q, 0], ranges[q, 1]):
                        dx = xi - pb[j, 0]
                        dy = yi - pb[j, 1]
                        dz = zi - pb[j, 2]
                        d2 = dx * dx + dy * dy + dz * dz
                        if d2 > pre or j == i:
                            continue
                        d = math.sqrt(d2)
                        if d <= d0:
                            inv = 1.0 / d
                            w = pair_law(eta_lut(d, edges, a, b, lut, inv_bw), inv, inv_d0)
                            ax += w * dx
                            ay += w * dy
                            az += w * dz
                out_sorted[bm, i, 0] = ax
                out_sorted[bm, i, 1] = ay
                out_sorted[bm, i, 2] = az


@njit(parallel=True, **OPTS)
def repulsion_newton_2d(keys, ps, ncell, reach, edges, a, b, lut, inv_bw, d0, out_sorted):
    """2-D repulsion with each pair visited once (Newton's third law, ``F_ji = -F_ij``).

    The rows (leading cell coordinate) of every member are cut into bands of ``reach`` rows; a
    band's pairs ``(i, j > i)`` write only to its own rows and the ``reach`` rows after it, so the
    even bands of all members run in parallel, then the odd ones: no races, and every sum is
    accumulated in a fixed order (bit-reproducible whatever the thread count)."""
    pre = d0 * d0 * (1.0 + 1e-9)
    inv_d0 = 1.0 / d0
    out_sorted[:] = 0.0
    for phase in range(2):
        item_b, item_r = band_items(keys, ncell, reach, phase)
        for it in prange(item_b.size):
            bm = item_b[it]
            kb = keys[bm]
            s_lo, s_hi = band_slots(kb, ncell[bm], item_r[it], reach)
            pb = ps[bm]
            ob = out_sorted[bm]
            ranges = np.empty((2 * reach + 1, 2), dtype=np.int64)
            cur = np.int64(-1)
            m = 0
            for i in range(s_lo, s_hi):
                if kb[i] != cur:
                    cur = kb[i]
                    m = stencil_ranges(kb, ncell[bm], cur, reach, ranges)
                xi = pb[i, 0]
                yi = pb[i, 1]
                ax = 0.0
                ay = 0.0
                for q in range(m):
                    for j in range(max(ranges[q, 0], i + 1), ranges[q, 1]):
                        dx = xi - pb[j, 0]
                        dy = yi - pb[j, 1]
                        d2 = dx * dx + dy * dy
                        if d2 > pre:
                            continue
                        d = math.sqrt(d2)
                        if d <= d0:
                            inv = 1.0 / d
                            w = pair_law(eta_lut(d, edges, a, b, lut, inv_bw), inv, inv_d0)
                            fx = w * dx
                            fy = w * dy
                            ax += fx
                            ay += fy
                            ob[j, 0] -= fx
                            ob[j, 1] -= fy
                ob[i, 0] += ax
                ob[i, 1] += ay


@njit(parallel=True, **OPTS)
def _stats_cells(keys, ps, ncell, cell_b, cell_lo, cell_hi, reach, d0, count_sorted, sum_sorted):
    dim = ps.shape[2]
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = stencil_ranges(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
            acc = np.empty(dim)
            for i in range(cell_lo[c], cell_hi[c]):
                cnt = 0
                for k in range(dim):
                    acc[k] = 0.0
                for q in range(m):
                    for j in range(ranges[q, 0], ranges[q, 1]):
                        if j == i:
                            continue
                        d2 = 0.0
                        for k in range(dim):
                            dk = ps[bm, i, k] - ps[bm, j, k]
                            d2 += dk * dk
                        if math.sqrt(d2) <= d0:
                            cnt += 1
                            for k in range(dim):
                                acc[k] += ps[bm, j, k]
                count_sorted[bm, i] = cnt
                for k in range(dim):
                    sum_sorted[bm, i, k] = acc[k]


@njit(parallel=True, **OPTS)
def _min_cells(keys, ps, ncell, cell_b, cell_lo, cell_hi, reach, cell_min):
    dim = ps.shape[2]
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = stencil_ranges(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
            best = np.inf
            for i in range(cell_lo[c], cell_hi[c]):
                for q in range(m):
                    for j in range(max(ranges[q, 0], i + 1), ranges[q, 1]):
                        d2 = 0.0
                        for k in range(dim):
                            dk = ps[bm, i, k] - ps[bm, j, k]
                            d2 += dk * dk
                        d = math.sqrt(d2)
                        if d < best or d != d:
                            best = d
            cell_min[c] = best


@njit(parallel=True, **OPTS)
def _extent(p, finite, ext):
    """Per member: are all coordinates finite, and the largest bounding-box side."""
    b_n, n, dim = p.shape
    for b in prange(b_n):
        ok = True
        e = 0.0
        for k in range(dim):
            lo = np.inf
            hi = -np.inf
            for i in range(n):
                x = p[b, i, k]
                if not math.isfinite(x):
                    ok = False
                lo = min(lo, x)
                hi = max(hi, x)
            e = max(e, hi - lo)
        finite[b] = ok
        ext[b] = e if ok else np.nan


@njit(**OPTS)
def _member_min(cell_b, cell_min, out):
    for c in range(cell_b.size):
        v = cell_min[c]
        if v < out[cell_b[c]] or v != v:
            out[cell_b[c]] = v


@njit(parallel=True, **OPTS)
def _count_pairs_cells(keys, ps, ncell, cell_b, cell_lo, cell_hi, reach, r, counts):
    dim = ps.shape[2]
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = stencil_ranges(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
            cnt = 0
            for i in range(cell_lo[c], cell_hi[c]):
                for q in range(m):
                    for j in range(ranges[q, 0], ranges[q, 1]):
                        if j == i:
                            continue
                        d2 = 0.0
                        for k in range(dim):
                            dk = ps[bm, i, k] - ps[bm, j, k]
                            d2 += dk * dk
                        if math.sqrt(d2) <= r:
                            cnt += 1
            counts[c] = cnt


@njit(parallel=True, **OPTS)
def _fill_pairs_cells(keys, order, ps, ncell, cell_b, cell_lo, cell_hi, reach, r, offsets, out):
    dim = ps.shape[2]
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = stencil_ranges(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
            w = offsets[c]
            for i in range(cell_lo[c], cell_hi[c]):
                for q in range(m):
                    for j in range(ranges[q, 0], ranges[q, 1]):
                        if j == i:
                            continue
                        d2 = 0.0
                        for k in range(dim):
                            dk = ps[bm, i, k] - ps[bm, j, k]
                            d2 += dk * dk
                        if math.sqrt(d2) <= r:
                            out[w, 0] = bm
                            out[w, 1] = order[bm, i]
                            out[w, 2] = order[bm, j]
                            w += 1



def repulsion_celllist(p: Array, edges: Array, a: Array, b: Array) -> Array:
    """Net repulsion ``Σ_{j: d_ij ≤ d_0} η(d_ij) f(d_ij) (p_i - p_j)/d_ij`` on every UAV,
    ``(..., N, dim)``, for the schedule table ``(edges, a, b)`` (``d_0 = edges[-1]``)."""
    pb, _lead = as_batch(p)
    bn, n, dim = pb.shape
    out = np.zeros_like(pb)
    if n >= 2:
        d0 = float(edges[-1])
        keys, order, ps, ncell, cb, clo, chi, _ = build_cells(pb, np.full(bn, d0 / REACH))
        out_s = np.empty_like(pb)
        lut, inv_bw = schedule_lut(edges)
        tab = (np.asarray(edges, np.float64), np.asarray(a, np.float64),
               np.asarray(b, np.float64), lut, inv_bw, d0, out_s)
        if dim == 2:
            repulsion_newton_2d(keys, ps, ncell, REACH, *tab)
        else:
            _repulsion_cells_3d(keys, ps, ncell, cb, clo, chi, REACH, *tab)
        unsort_vec(order, out_s, out)
    finite = np.empty(bn, dtype=np.bool_)
    _extent(pb, finite, np.empty(bn))
    out[~finite] = np.nan
    return out.reshape(p.shape)


def neighbour_stats_celllist(p: Array, d0: float) -> tuple[Array, Array]:
    """``(|R_i|, c_i)``: number and centroid of the UAVs within ``d_0`` of each UAV
    (``c_i = p_i`` when ``R_i`` is empty)."""
    pb, lead = as_batch(p)
    bn, n, _dim = pb.shape
    count = np.zeros((bn, n), dtype=np.int64)
    s = np.zeros_like(pb)
    if n >= 2:
        keys, order, ps, ncell, cb, clo, chi, _ = build_cells(pb, np.full(bn, d0 / REACH))
        cnt_s = np.empty((bn, n), dtype=np.int64)
        sum_s = np.empty_like(pb)
        _stats_cells(keys, ps, ncell, cb, clo, chi, REACH, float(d0), cnt_s, sum_s)
        unsort_scalar(order, cnt_s, count)
        unsort_vec(order, sum_s, s)
    centroid = np.where(count[..., None] > 0, s / np.maximum(count, 1)[..., None], pb)
    return count.reshape((*lead, n)), centroid.reshape(p.shape)


MAX_OCCUPANCY = 32
"""The exact minimum-distance search shrinks its cells until no cell holds more UAVs than this."""


def min_distance_celllist(p: Array) -> Array:
    """Exact ``min_{i<j} d_ij`` per batch member (``inf`` if ``N < 2``, NaN for non-finite
    positions), for any positions, in O(N log N) time and O(N) memory.

    Search radius ``r`` per member, starting at the mean spacing ``L / N^{1/dim}`` (``L`` the
    bounding-box extent): while some cell holds more than :data:`MAX_OCCUPANCY` UAVs, ``r`` is
    divided by 4 (pigeonhole: a crowded cell holds a close pair); then all pairs in adjacent
    cells are scanned, and if the closest of them is within ``r`` it is the exact minimum (every
    pair within ``r`` is in adjacent cells); otherwise ``r`` grows 4-fold (the cells then stay
    sparse, since all pairs are farther apart than ``r/4``).
    """
    pb, lead = as_batch(p)
    bn, n, dim = pb.shape
    if n < 2:
        return np.full(lead, np.inf)
    res = np.full(bn, np.inf)
    finite = np.empty(bn, dtype=np.bool_)
    ext_all = np.empty(bn)
    _extent(pb, finite, ext_all)
    res[~finite] = np.nan
    idx = np.flatnonzero(finite)
    if idx.size == 0:
        return res.reshape(lead)
    q = pb if idx.size == bn else pb[idx]
    ext = ext_all[idx]
    floor = ext / max_cells_per_axis(dim)
    r = np.maximum(2.0 * ext / n ** (1.0 / dim), floor)
    # phase 1: shrink crowded grids
    for _ in range(64):
        built = build_cells(q, r)
        crowded = (built[-1] > MAX_OCCUPANCY) & (r > floor * 4.0) & (r > 0)
        if not crowded.any():
            break
        r = np.where(crowded, r / 4.0, r)
    # phase 2: scan; grow until the closest candidate is within r
    todo = np.ones(idx.size, dtype=bool)
    out = np.full(idx.size, np.inf)
    while todo.any():
        sub = np.flatnonzero(todo)
        if sub.size < idx.size:
            built = build_cells(q[sub], r[sub])
        keys, _order, ps, ncell, cb, clo, chi, _ = built
        cmin = np.empty(cb.size)
        _min_cells(keys, ps, ncell, cb, clo, chi, 1, cmin)
        mins = np.full(sub.size, np.inf)
        _member_min(cb, cmin, mins)
        # exact once the closest candidate is within r, or the grid is at most 2 cells wide
        ok = (mins <= r[sub]) | (r[sub] >= ext[sub]) | np.isnan(mins)
        out[sub[ok]] = mins[ok]
        todo[sub[ok]] = False
        r[sub[~ok]] *= 4.0
        if todo.all():
            built = build_cells(q, r)
    res[idx] = out
    return res.reshape(lead)


def neighbour_pairs_celllist(p: Array, r: float) -> Array:
    """All ordered pairs ``(b, i, j)``, ``i ≠ j``, with ``d_ij ≤ r``; ``(n_pairs, 3)`` int64,
    sorted lexicographically."""
    pb, _ = as_batch(p)
    bn, n, _dim = pb.shape
    if n < 2:
        return np.empty((0, 3), dtype=np.int64)
    keys, order, ps, ncell, cb, clo, chi, _ = build_cells(pb, np.full(bn, r / REACH))
    counts = np.empty(cb.size, dtype=np.int64)
    _count_pairs_cells(keys, ps, ncell, cb, clo, chi, REACH, float(r), counts)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    out = np.empty((int(offsets[-1]), 3), dtype=np.int64)
    _fill_pairs_cells(keys, order, ps, ncell, cb, clo, chi, REACH, float(r), offsets[:-1], out)
    return out[np.lexsort((out[:, 2], out[:, 1], out[:, 0]))]


