"""Cell-list construction: per-member binning (CSR, counting or merge sort of the cell keys)
and the stencil ranges of a cell; see :mod:`uavswarm.kernels`."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from uavswarm.kernels.common import OPTS

Array = np.ndarray

MARGIN = 1.0 + 1e-6
"""Relative margin of the cell side over the search radius."""
REACH = 2
"""Cells of side ``≥ d_0/REACH`` and a ``(2·REACH+1)^dim`` stencil for the cut-off searches
(measured: 2 scans ~30 % fewer candidates than 1)."""
CHUNKS = 512
"""Cells are processed in this many contiguous chunks (scratch allocated once per chunk)."""
DENSE_SLACK = 1024
"""Counting sort when the grid has at most ``2N + DENSE_SLACK`` cells."""


def max_cells_per_axis(dim: int) -> int:
    """Largest number of cells per axis (keys stay in int64 and binning error ≪ ``MARGIN``)."""
    return 2**28 if dim == 2 else 2**20



# ============================================================================== cell list build
@njit(**OPTS)
def _bounds(p, lo, hi):
    """Bounding box of one member ``p (N, dim)``: ``lo_k = min_i p_ik``, ``hi_k = max_i p_ik``
    into ``lo, hi``; returns whether every coordinate is finite."""
    n, dim = p.shape
    finite = True
    for k in range(dim):
        lo[k] = np.inf
        hi[k] = -np.inf
    for i in range(n):
        for k in range(dim):
            x = p[i, k]
            if not math.isfinite(x):
                finite = False
            if x < lo[k]:
                lo[k] = x
            if x > hi[k]:
                hi[k] = x
    return finite


@njit(**OPTS)
def _cell_keys(p, lo, hi, finite, r, limit, ncell_out):
    """Cell keys ``(N,)`` of one member and the number of grid cells: side ``h = r·MARGIN``,
    widened to ``(ext/limit)·MARGIN`` where the extent ``ext = max_k (hi_k - lo_k)`` would need
    more than ``limit`` cells per axis; ``n_k = ⌊(hi_k - lo_k)/h⌋ + 1`` cells per axis (into
    ``ncell_out``), ``c_k = min(⌊(p_ik - lo_k)/h⌋, n_k - 1)`` and key ``Σ_k c_k Π_{l>k} n_l``.
    Coincident or non-finite members get one cell (every key 0)."""
    n, dim = p.shape
    ext = 0.0
    if finite:
        for k in range(dim):
            e = hi[k] - lo[k]
            if e > ext:
                ext = e
    h = r * MARGIN
    if ext / limit > h:
        h = (ext / limit) * MARGIN
    keys = np.zeros(n, dtype=np.int64)
    total = 1.0
    if finite and h > 0.0 and math.isfinite(h):
        for k in range(dim):
            nc = np.int64((hi[k] - lo[k]) / h) + 1
            ncell_out[k] = nc
            total *= nc
        for i in range(n):
            key = np.int64(0)
            for k in range(dim):
                c = np.int64((p[i, k] - lo[k]) / h)
                if c >= ncell_out[k]:
                    c = ncell_out[k] - 1
                key = key * ncell_out[k] + c
            keys[i] = key
    else:  # everything in one cell: exact brute force (coincident or non-finite)
        for k in range(dim):
            ncell_out[k] = 1
    return keys, total


@njit(**OPTS)
def _sort_keys(keys, total, order_out):
    """The stable sorting permutation of ``keys`` into ``order_out`` (sorted slot -> agent): a
    counting sort over the ``total`` cells when ``total ≤ 2N + DENSE_SLACK``, else a merge sort."""
    n = keys.size
    if total <= 2.0 * n + DENSE_SLACK:
        nt = np.int64(total)
        counts = np.zeros(nt + 1, dtype=np.int64)
        for i in range(n):
            counts[keys[i] + 1] += 1
        for c in range(nt):
            counts[c + 1] += counts[c]
        for i in range(n):
            s = counts[keys[i]]
            counts[keys[i]] = s + 1
            order_out[s] = i
    else:
        order = np.argsort(keys, kind="mergesort")
        for s in range(n):
            order_out[s] = order[s]


@njit(**OPTS)
def _gather_sorted(p, keys, order, keys_out, ps_out):
    """Keys and positions in sorted order (``keys_out[s] = keys[order[s]]``, ``ps_out[s] =
    p[order[s]]``); returns the number of occupied cells (runs of equal keys) and the longest
    run (the largest occupancy)."""
    n, dim = p.shape
    n_occ = 0
    run = 0
    max_occ = 0
    prev = np.int64(-1)
    for s in range(n):
        i = order[s]
        kk = keys[i]
        keys_out[s] = kk
        for k in range(dim):
            ps_out[s, k] = p[i, k]
        if kk != prev:
            n_occ += 1
            run = 1
            prev = kk
        else:
            run += 1
        if run > max_occ:
            max_occ = run
    return n_occ, max_occ


@njit(**OPTS)
def _bin_member(p, r, limit, keys_out, order_out, ps_out, ncell_out):
    """Bin one member ``p (N, dim)`` with search radius ``r``: fills sorted keys, the sorting
    permutation, the sorted positions and cells per axis; returns the number of occupied cells
    and the largest occupancy (bounding box, cell keys, sort, gather)."""
    dim = p.shape[1]
    lo = np.empty(dim)
    hi = np.empty(dim)
    finite = _bounds(p, lo, hi)
    keys, total = _cell_keys(p, lo, hi, finite, r, limit, ncell_out)
    _sort_keys(keys, total, order_out)
    return _gather_sorted(p, keys, order_out, keys_out, ps_out)


@njit(parallel=True, **OPTS)
def build_cells(p, r):
    """Cell lists of every batch member; ``r`` is a per-member search radius ``(B,)``.

    Returns ``(keys, order, ps, ncell, cell_b, cell_lo, cell_hi, max_occ)``: sorted keys
    ``(B, N)``, permutation ``(B, N)`` (sorted slot -> agent), sorted positions ``(B, N, dim)``,
    cells per axis ``(B, dim)``, and for every occupied cell of every member its member and its
    run ``[lo, hi)`` of sorted slots; ``max_occ (B,)`` is the largest cell occupancy.
    """
    b_n, n, dim = p.shape
    limit = 2**28 if dim == 2 else 2**20
    keys = np.empty((b_n, n), dtype=np.int64)
    order = np.empty((b_n, n), dtype=np.int64)
    ps = np.empty((b_n, n, dim))
    ncell = np.empty((b_n, dim), dtype=np.int64)
    n_occ = np.empty(b_n, dtype=np.int64)
    max_occ = np.empty(b_n, dtype=np.int64)
    for b in prange(b_n):
        no, mo = _bin_member(p[b], r[b], limit, keys[b], order[b], ps[b], ncell[b])
        n_occ[b] = no
        max_occ[b] = mo
    off = np.zeros(b_n + 1, dtype=np.int64)
    for b in range(b_n):
        off[b + 1] = off[b] + n_occ[b]
    u = off[b_n]
    cell_b = np.empty(u, dtype=np.int64)
    cell_lo = np.empty(u, dtype=np.int64)
    cell_hi = np.empty(u, dtype=np.int64)
    for b in prange(b_n):
        c = off[b] - 1
        prev = np.int64(-1)
        for s in range(n):
            if s == 0 or keys[b, s] != prev:
                c += 1
                cell_b[c] = b
                cell_lo[c] = s
                prev = keys[b, s]
            cell_hi[c] = s + 1
    return keys, order, ps, ncell, cell_b, cell_lo, cell_hi, max_occ


@njit(**OPTS)
def band_items(keys, ncell, reach, phase):
    """The row bands of one phase of the 2-D Newton kernels: rows of every member are cut into
    bands of ``reach`` rows; phase 0 lists the even bands of all members, phase 1 the odd ones,
    as ``(member, first row)`` arrays (bands of one phase never write to the same rows).

    Only the bands that hold a UAV are listed (an empty band has nothing to do), found from the
    sorted keys ``(B, N)``: the work is O(N) per member, not O(rows) -- a member whose bounding
    box spans 10¹⁵ m has up to 2²⁸ rows, which took seconds to walk."""
    b_n, n = keys.shape
    cnt = 0
    for bm in range(b_n):
        per_band = ncell[bm, 1] * reach
        last = np.int64(-1)
        for s in range(n):
            band = keys[bm, s] // per_band
            if band != last:
                if band % 2 == phase:
                    cnt += 1
                last = band
    item_b = np.empty(cnt, dtype=np.int64)
    item_r = np.empty(cnt, dtype=np.int64)
    t = 0
    for bm in range(b_n):
        per_band = ncell[bm, 1] * reach
        last = np.int64(-1)
        for s in range(n):
            band = keys[bm, s] // per_band
            if band != last:
                if band % 2 == phase:
                    item_b[t] = bm
                    item_r[t] = band * reach
                    t += 1
                last = band
    return item_b, item_r


@njit(inline="always", **OPTS)
def band_slots(kb, ncell_b, r0, reach):
    """Sorted slots ``[lo, hi)`` of the band of ``reach`` rows starting at row ``r0``."""
    r1 = min(r0 + reach, ncell_b[0])
    return _lower_bound(kb, r0 * ncell_b[1]), _lower_bound(kb, r1 * ncell_b[1])


@njit(inline="always", **OPTS)
def _lower_bound(a, x):
    lo = 0
    hi = a.size
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(**OPTS)
def stencil_ranges(keys_b, ncell_b, key, reach, ranges):
    """Fill ``ranges`` with the sorted-slot ranges of the cells within ``reach`` cells (per axis)
    of cell ``key``: one contiguous range per row of the leading axes; returns how many."""
    dim = ncell_b.size
    nl = ncell_b[dim - 1]
    cl = key % nl
    rest = key // nl
    lo_l = max(cl - reach, 0)
    hi_l = min(cl + reach, nl - 1)
    m = 0
    if dim == 2:
        for a0 in range(max(rest - reach, 0), min(rest + reach, ncell_b[0] - 1) + 1):
            base = a0 * nl
            ranges[m, 0] = _lower_bound(keys_b, base + lo_l)
            ranges[m, 1] = _lower_bound(keys_b, base + hi_l + 1)
            m += 1
    else:
        c1 = rest % ncell_b[1]
        c0 = rest // ncell_b[1]
        for a0 in range(max(c0 - reach, 0), min(c0 + reach, ncell_b[0] - 1) + 1):
            for a1 in range(max(c1 - reach, 0), min(c1 + reach, ncell_b[1] - 1) + 1):
                base = (a0 * ncell_b[1] + a1) * nl
                ranges[m, 0] = _lower_bound(keys_b, base + lo_l)
                ranges[m, 1] = _lower_bound(keys_b, base + hi_l + 1)
                m += 1
    return m



@njit(parallel=True, **OPTS)
def unsort_vec(order, sorted_vals, out):
    """Back to UAV order: ``out[b, order[b, s], k] = sorted_vals[b, s, k]`` for sorted slot
    ``s`` of member ``b`` (``order`` from :func:`build_cells`), parallel over the members."""
    b_n, n, dim = sorted_vals.shape
    for b in prange(b_n):
        for s in range(n):
            i = order[b, s]
            for k in range(dim):
                out[b, i, k] = sorted_vals[b, s, k]


@njit(parallel=True, **OPTS)
def unsort_scalar(order, sorted_vals, out):
    """Back to UAV order: ``out[b, order[b, s]] = sorted_vals[b, s]`` (one value per UAV), as
    :func:`unsort_vec`."""
    b_n, n = sorted_vals.shape
    for b in prange(b_n):
        for s in range(n):
            out[b, order[b, s]] = sorted_vals[b, s]


