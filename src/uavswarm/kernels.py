"""Numba kernels for the hot path at scale (issue 6): cell-list pair search, pair forces with any
:class:`~uavswarm.fields.PiecewiseAffine` schedule, neighbour statistics, exact minimum distance,
an O(N)-memory pair-distance sum, and fused clustering-stage controller / unicycle RK4 kernels.

Every kernel takes batched positions ``(B, N, dim)`` (``dim`` 2 or 3) and runs in parallel with
``numba.prange`` over cells of all batch members at once.

Cell list (no box assumption, no fixed per-cell capacity)
    Each batch member is binned on its own grid, anchored at the bounding box of its *current*
    positions, with cell side ``h ≥ r`` for a search radius ``r``.  Cell ``(c_0, .., c_{dim-1})``
    has the linear key ``Σ c_k Π_{l>k} n_l``; particles are sorted by key (a counting sort when
    the grid has at most ``2N + 1024`` cells, else a stable merge sort of the keys), so every
    cell is a contiguous run of the sorted particles (CSR), of any length.  The neighbour cells of
    a cell that differ only in the last coordinate are consecutive keys, so the ``3^dim`` stencil
    is ``3^{dim-1}`` contiguous ranges, each found by binary search in the sorted keys: no dense
    grid array is needed, however large the extent.  The grid has at most ``2^28`` (2-D) or
    ``2^20`` (3-D) cells per axis; beyond that ``h`` grows (still correct, coarser).  ``h`` carries
    a relative margin of ``1e-6`` over ``r`` so floating-point rounding of the binning can never
    place a pair with ``d ≤ r`` two cells apart.

Pair predicate, identical to the all-pairs backend
    ``d_ij = sqrt(Σ_k (p_ik - p_jk)²)`` (summed in axis order, as NumPy does) and
    ``d_ij ≤ d_0``; ``η`` by the same segment rule as ``np.searchsorted(edges, d, "left")``; the
    weight ``η(d) f(d) / d`` with ``f = (1/d - 1/d_0)/d²`` in the same operation order.  Pair
    sets are therefore bit-identical; net forces agree to summation-order rounding.  A batch
    member holding a non-finite position is binned into one cell (nothing is lost or out of
    bounds) and gets NaN forces on every UAV and a NaN minimum distance, as in every backend.
"""

from __future__ import annotations

import math
import os

# libgomp's default active wait makes every parallel region cost tens of ms as soon as the cores
# are shared (measured: 60 ms per call on a loaded 2-core machine, 0.1 ms passive).  Must be set
# before numba starts its OpenMP pool; a user's own setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np
from numba import njit, prange

from uavswarm.fields import pair_weight

Array = np.ndarray

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy"}
_pair_law = njit(inline="always", **_OPTS)(pair_weight)
"""The pair law :func:`uavswarm.fields.pair_weight`, compiled into every pair kernel."""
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
@njit(**_OPTS)
def _bin_member(p, r, limit, keys_out, order_out, ps_out, ncell_out):
    """Bin one member ``p (N, dim)`` with search radius ``r``: fills sorted keys, the sorting
    permutation, the sorted positions and cells per axis; returns the number of occupied cells
    and the largest occupancy."""
    n, dim = p.shape
    lo = np.empty(dim)
    hi = np.empty(dim)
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
    n_occ = 0
    run = 0
    max_occ = 0
    prev = np.int64(-1)
    for s in range(n):
        i = order_out[s]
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


@njit(parallel=True, **_OPTS)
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


@njit(inline="always", **_OPTS)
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


@njit(**_OPTS)
def _stencil(keys_b, ncell_b, key, reach, ranges):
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


@njit(inline="always", **_OPTS)
def _eta(d, edges, a, b, lut, inv_bw):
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
    """Look-up table of :func:`_eta`: ``lut[t] = #{edges < t·w}`` on a grid of step ``w`` no
    wider than the narrowest segment (capped at ``max_size`` entries; the walk stays exact)."""
    edges = np.asarray(edges, np.float64)
    widths = np.diff(np.concatenate([[0.0], edges]))
    w = max(float(widths.min()), float(edges[-1]) / max_size)
    grid = np.arange(int(edges[-1] / w) + 2) * w
    return np.searchsorted(edges, grid, side="left").astype(np.int64), 1.0 / w


# ============================================================================== pair kernels
@njit(parallel=True, **_OPTS)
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
            m = _stencil(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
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
                            w = _pair_law(_eta(d, edges, a, b, lut, inv_bw), inv, inv_d0)
                            ax += w * dx
                            ay += w * dy
                            az += w * dz
                out_sorted[bm, i, 0] = ax
                out_sorted[bm, i, 1] = ay
                out_sorted[bm, i, 2] = az


@njit(parallel=True, **_OPTS)
def _repulsion_newton_2d(keys, ps, ncell, reach, edges, a, b, lut, inv_bw, d0, out_sorted):
    """2-D repulsion with each pair visited once (Newton's third law, ``F_ji = -F_ij``).

    The rows (leading cell coordinate) of every member are cut into bands of ``reach`` rows; a
    band's pairs ``(i, j > i)`` write only to its own rows and the ``reach`` rows after it, so the
    even bands of all members run in parallel, then the odd ones: no races, and every sum is
    accumulated in a fixed order (bit-reproducible whatever the thread count)."""
    b_n = ps.shape[0]
    pre = d0 * d0 * (1.0 + 1e-9)
    inv_d0 = 1.0 / d0
    n_band = np.empty(b_n, dtype=np.int64)
    for bm in range(b_n):
        n_band[bm] = (ncell[bm, 0] + reach - 1) // reach
    out_sorted[:] = 0.0
    for phase in range(2):
        cnt = 0
        for bm in range(b_n):
            cnt += (n_band[bm] + 1 - phase) // 2
        item_b = np.empty(cnt, dtype=np.int64)
        item_r = np.empty(cnt, dtype=np.int64)
        t = 0
        for bm in range(b_n):
            for band in range(phase, n_band[bm], 2):
                item_b[t] = bm
                item_r[t] = band * reach
                t += 1
        for it in prange(cnt):
            bm = item_b[it]
            r0 = item_r[it]
            r1 = min(r0 + reach, ncell[bm, 0])
            kb = keys[bm]
            pb = ps[bm]
            ob = out_sorted[bm]
            row = ncell[bm, 1]
            s_lo = _lower_bound(kb, r0 * row)
            s_hi = _lower_bound(kb, r1 * row)
            ranges = np.empty((2 * reach + 1, 2), dtype=np.int64)
            cur = np.int64(-1)
            m = 0
            for i in range(s_lo, s_hi):
                if kb[i] != cur:
                    cur = kb[i]
                    m = _stencil(kb, ncell[bm], cur, reach, ranges)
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
                            w = _pair_law(_eta(d, edges, a, b, lut, inv_bw), inv, inv_d0)
                            fx = w * dx
                            fy = w * dy
                            ax += fx
                            ay += fy
                            ob[j, 0] -= fx
                            ob[j, 1] -= fy
                ob[i, 0] += ax
                ob[i, 1] += ay


@njit(parallel=True, **_OPTS)
def _stats_cells(keys, ps, ncell, cell_b, cell_lo, cell_hi, reach, d0, count_sorted, sum_sorted):
    dim = ps.shape[2]
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = _stencil(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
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


@njit(parallel=True, **_OPTS)
def _min_cells(keys, ps, ncell, cell_b, cell_lo, cell_hi, reach, cell_min):
    dim = ps.shape[2]
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = _stencil(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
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


@njit(parallel=True, **_OPTS)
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


@njit(**_OPTS)
def _member_min(cell_b, cell_min, out):
    for c in range(cell_b.size):
        v = cell_min[c]
        if v < out[cell_b[c]] or v != v:
            out[cell_b[c]] = v


@njit(parallel=True, **_OPTS)
def _count_pairs_cells(keys, ps, ncell, cell_b, cell_lo, cell_hi, reach, r, counts):
    dim = ps.shape[2]
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = _stencil(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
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


@njit(parallel=True, **_OPTS)
def _fill_pairs_cells(keys, order, ps, ncell, cell_b, cell_lo, cell_hi, reach, r, offsets, out):
    dim = ps.shape[2]
    n_chunk = min(cell_b.size, CHUNKS)
    for ch in prange(n_chunk):
        ranges = np.empty(((2 * reach + 1) ** (dim - 1), 2), dtype=np.int64)
        c_lo, c_hi = ch * cell_b.size // n_chunk, (ch + 1) * cell_b.size // n_chunk
        for c in range(c_lo, c_hi):
            bm = cell_b[c]
            m = _stencil(keys[bm], ncell[bm], keys[bm, cell_lo[c]], reach, ranges)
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


@njit(parallel=True, **_OPTS)
def _unsort_vec(order, sorted_vals, out):
    b_n, n, dim = sorted_vals.shape
    for b in prange(b_n):
        for s in range(n):
            i = order[b, s]
            for k in range(dim):
                out[b, i, k] = sorted_vals[b, s, k]


@njit(parallel=True, **_OPTS)
def _unsort_scalar(order, sorted_vals, out):
    b_n, n = sorted_vals.shape
    for b in prange(b_n):
        for s in range(n):
            out[b, order[b, s]] = sorted_vals[b, s]


# ============================================================================== Python drivers
def _as_batch_view(p: Array) -> tuple[Array, tuple[int, ...]]:
    """``p`` as ``(B, N, dim)`` without copying where a view will do (the all-pairs kernels
    take strided arrays, so ``x[..., :2]`` is read in place)."""
    p = np.asarray(p, dtype=np.float64)
    lead = p.shape[:-2]
    return p.reshape((int(np.prod(lead)), *p.shape[-2:])), lead


def _as_batch(p: Array) -> tuple[Array, tuple[int, ...]]:
    """``p`` as a C-contiguous ``(B, N, dim)`` array (the cell-list kernels)."""
    pb, lead = _as_batch_view(p)
    return np.ascontiguousarray(pb), lead


def repulsion_celllist(p: Array, edges: Array, a: Array, b: Array) -> Array:
    """Net repulsion ``Σ_{j: d_ij ≤ d_0} η(d_ij) f(d_ij) (p_i - p_j)/d_ij`` on every UAV,
    ``(..., N, dim)``, for the schedule table ``(edges, a, b)`` (``d_0 = edges[-1]``)."""
    pb, _lead = _as_batch(p)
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
            _repulsion_newton_2d(keys, ps, ncell, REACH, *tab)
        else:
            _repulsion_cells_3d(keys, ps, ncell, cb, clo, chi, REACH, *tab)
        _unsort_vec(order, out_s, out)
    finite = np.empty(bn, dtype=np.bool_)
    _extent(pb, finite, np.empty(bn))
    out[~finite] = np.nan
    return out.reshape(p.shape)


def neighbour_stats_celllist(p: Array, d0: float) -> tuple[Array, Array]:
    """``(|R_i|, c_i)``: number and centroid of the UAVs within ``d_0`` of each UAV
    (``c_i = p_i`` when ``R_i`` is empty)."""
    pb, lead = _as_batch(p)
    bn, n, _dim = pb.shape
    count = np.zeros((bn, n), dtype=np.int64)
    s = np.zeros_like(pb)
    if n >= 2:
        keys, order, ps, ncell, cb, clo, chi, _ = build_cells(pb, np.full(bn, d0 / REACH))
        cnt_s = np.empty((bn, n), dtype=np.int64)
        sum_s = np.empty_like(pb)
        _stats_cells(keys, ps, ncell, cb, clo, chi, REACH, float(d0), cnt_s, sum_s)
        _unsort_scalar(order, cnt_s, count)
        _unsort_vec(order, sum_s, s)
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
    pb, lead = _as_batch(p)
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
    pb, _ = _as_batch(p)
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


# ============================================================================== fused stage kernels
@njit(inline="always", **_OPTS)
def _wrap(a):
    """Wrap an angle to ``(-π, π]`` (as ``uavswarm.control.cruise.wrap``)."""
    return math.pi - (math.pi - a) % (2.0 * math.pi)


@njit(parallel=True, **_OPTS)
def cluster_step_p(f_rep, p, p_o, k_a, theta, theta_r_prev, valid_prev, k, k_omega, v_max,
                   omega_max, v_nonneg, deadband, tc, force_out, vw_out, theta_r_out, alpha_out,
                   active_out):
    """Clustering-stage controller, form P with ``θ̇_r`` from the previous sample, fused
    (SPEC §4; same math as ``ClusterController.step``): the net force
    ``F = k_a (p_O - p) + F_rep`` (Eq. 3 plus the repulsion ``f_rep``), ``v = k F·h``,
    ``θ_r = atan2(F_y, F_x)``, ``α_r = wrap(θ_r - θ)``, ``ω = k_ω α_r + θ̇_r`` outside the
    dead-band ``||F|| < F_db`` (``ω = 0`` inside), then the input limits.

    ``f_rep, p, force_out (B, N, 2)``, ``vw_out (B, N, 2)`` receives ``(v, ω)``; the other
    arrays are ``(B, N)``.  Inputs may be strided views (e.g. ``x[..., :2]``, ``x[..., 2]``)."""
    b_n, n = theta.shape
    lo = 0.0 if v_nonneg else -v_max
    pox = p_o[0]
    poy = p_o[1]
    for b in prange(b_n):
        for i in range(n):
            fx = k_a * (pox - p[b, i, 0]) + f_rep[b, i, 0]
            fy = k_a * (poy - p[b, i, 1]) + f_rep[b, i, 1]
            th = theta[b, i]
            fn = math.sqrt(fx * fx + fy * fy)
            act = fn >= deadband
            thr = math.atan2(fy, fx)
            al = _wrap(thr - th)
            v = k * (fx * math.cos(th) + fy * math.sin(th))
            thd = _wrap(thr - theta_r_prev[b, i]) / tc if valid_prev[b, i] else 0.0
            w = k_omega * al + thd if act else 0.0
            force_out[b, i, 0] = fx
            force_out[b, i, 1] = fy
            vw_out[b, i, 0] = min(max(v, lo), v_max)
            vw_out[b, i, 1] = min(max(w, -omega_max), omega_max)
            theta_r_out[b, i] = thr
            alpha_out[b, i] = al
            active_out[b, i] = act


@njit(**_OPTS)
def _unicycle_rk4_one(px, py, th, v, w, dx, dy, h, n_sub):  # pragma: no cover - compiled
    """One UAV of :func:`unicycle_rk4`: ``n_sub`` RK4 steps, the stage headings by rotation."""
    c1 = math.cos(th)
    s1 = math.sin(th)
    ch = math.cos(0.5 * h * w)
    sh = math.sin(0.5 * h * w)
    cf = (ch - sh) * (ch + sh)
    sf = 2.0 * sh * ch
    for _ in range(n_sub):
        c2 = c1 * ch - s1 * sh
        s2 = s1 * ch + c1 * sh
        c4 = c1 * cf - s1 * sf
        s4 = s1 * cf + c1 * sf
        px = px + (h / 6.0) * (v * (c1 + 4.0 * c2 + c4) + 6.0 * dx)
        py = py + (h / 6.0) * (v * (s1 + 4.0 * s2 + s4) + 6.0 * dy)
        th = th + (h / 6.0) * (w + 2.0 * w + 2.0 * w + w)
        c1 = c4
        s1 = s4
    return px, py, th


@njit(parallel=True, **_OPTS)
def unicycle_rk4(x, vw, dist, h, n_sub, out):
    """``n_sub`` classical RK4 steps of the unicycle ``ẋ = v cos θ + d_x``, ``ẏ = v sin θ + d_y``,
    ``θ̇ = ω`` with ``(v, ω)`` and the drift ``d`` held; ``x (B, N, 3)``, ``vw, dist (B, N, 2)``.
    The same stages as :func:`uavswarm.models.rk4_step` on :func:`unicycle_rhs`, per UAV.

    Since ``ω`` is held, the stage headings are ``θ``, ``θ + hω/2`` (twice) and ``θ + hω``: their
    cosines and sines come from those of ``θ`` by rotation (angle addition), with one
    ``sin``/``cos`` of ``θ`` and one of ``hω/2`` per control period (``hω`` by the double-angle
    formulas); equal to the NumPy stages to rounding (tested to 1e-12)."""
    b_n, n, _ = x.shape
    for b in prange(b_n):
        for i in range(n):
            out[b, i, 0], out[b, i, 1], out[b, i, 2] = _unicycle_rk4_one(
                x[b, i, 0], x[b, i, 1], x[b, i, 2], vw[b, i, 0], vw[b, i, 1], dist[b, i, 0],
                dist[b, i, 1], h, n_sub)


@njit(**_OPTS)
def _di_rk4(x, acc, b, i, dim, h, n_sub, out):  # pragma: no cover - compiled
    """``n_sub`` RK4 steps of ``ṗ = v``, ``v̇ = acc`` for UAV ``(b, i)``: the stages of
    :func:`uavswarm.models.rk4_step` (``k1 = (v, acc)``, ``k2 = k3 = (v + h acc/2, acc)``,
    ``k4 = (v + h acc, acc)``), exact for this polynomial motion."""
    for a in range(dim):
        p = x[b, i, a]
        v = x[b, i, dim + a]
        ac = acc[b, i, a]
        for _ in range(n_sub):
            vh = v + (0.5 * h) * ac
            p = p + (h / 6.0) * (v + 2.0 * vh + 2.0 * vh + (v + h * ac))
            v = v + (h / 6.0) * (ac + 2.0 * ac + 2.0 * ac + ac)
        out[b, i, a] = p
        out[b, i, dim + a] = v


@njit(parallel=True, **_OPTS)
def double_integrator_rk4(x, acc, h, n_sub, out):
    """``n_sub`` classical RK4 steps of the double integrator ``ṗ = v``, ``v̇ = a + d`` with the
    total acceleration ``acc = a + d (B, N, dim)`` held; ``x (B, N, 2 dim)``.  The stages of
    :func:`uavswarm.models.rk4_step` on :func:`double_integrator_rhs`, per UAV (to rounding)."""
    b_n, n, dim = acc.shape
    for b in prange(b_n):
        for i in range(n):
            _di_rk4(x, acc, b, i, dim, h, n_sub, out)


@njit(parallel=True, **_OPTS)
def mission_rk4(x, acc, vw, drift, cruise, h, n_sub, out):
    """``n_sub`` RK4 steps of the hybrid mission plant ``[x, y, v_x, v_y, θ]``, ``x (B, N, 5)``:
    members with ``cruise[b]`` move as the double integrator under ``acc (B, N, 2)`` (``θ``
    held), the others as the unicycle under ``vw (B, N, 2)`` and ``drift (B, N, 2)`` (velocity
    states held): :class:`uavswarm.mission.MissionPlant`'s ``rhs`` in RK4, to rounding."""
    b_n, n, _ = x.shape
    for b in prange(b_n):
        for i in range(n):
            if cruise[b]:
                _di_rk4(x, acc, b, i, 2, h, n_sub, out)
                out[b, i, 4] = x[b, i, 4]
                continue
            out[b, i, 0], out[b, i, 1], out[b, i, 4] = _unicycle_rk4_one(
                x[b, i, 0], x[b, i, 1], x[b, i, 4], vw[b, i, 0], vw[b, i, 1], drift[b, i, 0],
                drift[b, i, 1], h, n_sub)
            out[b, i, 2] = x[b, i, 2]
            out[b, i, 3] = x[b, i, 3]


# reassoc/contract let the inner reduction vectorise; no 'nnan', so NaN still propagates
_PDS_OPTS = {"cache": True, "nogil": True, "fastmath": {"reassoc", "contract"}}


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
free, so the pair loop vectorises); longer tables use the look-up table of :func:`_eta`."""


@njit(inline="always", **_OPTS)
def _eta_count(d, edges, a, b):
    """``η(d)`` for ``d ≤ d_0`` with the segment ``k = #{edges < d}`` (which is
    ``np.searchsorted(edges, d, "left")``), by counting: for short tables."""
    k = 0
    for e in range(edges.size):
        k += edges[e] < d
    k = min(k, edges.size - 1)  # only for d > d_0, whose weight is discarded
    return a[k] + b[k] * d


@njit(inline="always", **_OPTS)
def _pair_weight(d, edges, a, b, lut, inv_bw, short, d0):
    """``w = η(d) f(d) / d = η(d) (1/d - 1/d_0) / d³`` for ``d ≤ d_0``, else 0 (NaN stays NaN:
    the NumPy backend's arithmetic, in its operation order)."""
    inv = 1.0 / d
    eta = _eta_count(d, edges, a, b) if short else _eta(d, edges, a, b, lut, inv_bw)
    w = _pair_law(eta, inv, 1.0 / d0)
    return 0.0 if d > d0 else w


@njit(parallel=True, **_OPTS)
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


@njit(parallel=True, **_OPTS)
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


@njit(parallel=True, **_OPTS)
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


@njit(parallel=True, **_OPTS)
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
    pb, _lead = _as_batch_view(p)
    out = np.empty(pb.shape)
    lut, inv_bw = schedule_lut(edges)
    kernel = _repulsion_allpairs_2d if pb.shape[-1] == 2 else _repulsion_allpairs
    kernel(pb, np.asarray(edges, np.float64), np.asarray(a, np.float64),
           np.asarray(b, np.float64), lut, inv_bw, float(edges[-1]), out)
    return out.reshape(p.shape)


def neighbour_stats_allpairs(p: Array, d0: float) -> tuple[Array, Array]:
    """``(|R_i|, c_i)`` by all pairs per member, compiled (``c_i = p_i`` if ``R_i`` is empty)."""
    pb, lead = _as_batch(p)
    bn, n, _dim = pb.shape
    count = np.empty((bn, n), dtype=np.int64)
    total = np.empty_like(pb)
    _stats_allpairs(pb, float(d0), count, total)
    centroid = np.where(count[..., None] > 0, total / np.maximum(count, 1)[..., None], pb)
    return count.reshape((*lead, n)), centroid.reshape(p.shape)


def min_distance_allpairs(p: Array) -> Array:
    """Exact ``min_{i<j} d_ij`` per member by all pairs, compiled (``inf`` if ``N < 2``)."""
    pb, lead = _as_batch_view(p)
    if pb.shape[1] < 2:
        return np.full(lead, np.inf)
    out = np.empty(pb.shape[0])
    _min_allpairs(pb, out)
    return out.reshape(lead)


@njit(**_OPTS)
def too_close_later(p, r, out):
    """``out[j] = True`` where some ``i < j`` has ``||p_i - p_j|| <= r`` (the spacing check of
    seeded starts, :func:`uavswarm.mission.spaced_uniform`); ``p (N, dim)``."""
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
