"""Vectorised cell-list pair kernels (issue 17): structure-of-arrays positions, the schedule as
compile-time tuples, a branch-free pair loop the compiler turns into SIMD code, and the minimum
distance of the same pass.

Layout
    The cell list of :func:`uavswarm.kernels.cells.build_cells` (UAVs sorted by cell key) with
    the sorted coordinates split into one contiguous array per axis (``xs``, ``ys``) and the
    forces accumulated into per-axis arrays (``ox``, ``oy``): the candidates ``j`` of a UAV are
    contiguous runs, so the pair loop reads and writes unit-stride vectors.

Branch-free pair loop (one square root and one division per candidate)
    For every candidate ``j`` the loop computes ``d = sqrt(dx² + dy²)``, ``η(d)`` by a select
    chain over the (at most :data:`TUPLE_TABLE`) segment edges -- ``k = #{edges < d}``, exactly
    ``np.searchsorted(edges, d, "left")`` -- then ``w = η (1/d - 1/d_0)/d³`` (the pair law,
    :func:`uavswarm.fields.pair_weight`) and keeps it where ``d ≤ d_0``, else 0.  No branch
    depends on the data, so LLVM vectorises the loop (AVX-512 / AVX2: 8 or 4 doubles, 16 or 8
    floats per instruction; ``benchmarks/inspect_simd.py`` prints what it emits).  The table
    enters as tuples, so numba compiles one specialisation per table length and the select
    chain is unrolled with its constants hoisted out of the loop.

Reproducibility
    The reductions are vectorised (``fastmath={"reassoc"}`` on these kernels only), so the sums
    are taken in a different -- but fixed -- order than the scalar kernels: results depend only
    on the positions, never on the thread count; the pair set and each pair's distance are
    bit-identical to the reference (no fused multiply-add, ``contract`` off).

Precision
    The same kernels compile for float32 arrays (``precision = "float32"``): the coordinates are
    rounded to float32 *relative to the member's bounding-box corner*, and the pair arithmetic
    runs in float32 (twice the SIMD width); the caller gets float64 forces.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit, prange

from uavswarm.kernels.cells import band_items, band_slots, stencil_ranges
from uavswarm.kernels.common import pair_law

Array = np.ndarray

VEC_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy",
                            "fastmath": {"reassoc"}}
"""Compile options of the vectorised kernels: :data:`uavswarm.kernels.common.OPTS` plus
``fastmath={"reassoc"}`` (reductions reassociated into SIMD lanes; no ``contract``, so no
fused multiply-add changes a pair's distance)."""

TUPLE_TABLE = 16
"""Schedules with at most this many edges take the vectorised kernels (the paper's segmented
schedule has 8, fixed and continuous 1); longer tables fall back to the scalar kernels."""


@njit(inline="always", **VEC_OPTS)
def eta_select(d, e, a, b):
    """``η(d) = a_k + b_k d`` with ``k = #{e < d}`` (for ``d ≤ d_0``), branch free: a chain of
    selects over the tuple table (unrolled at compile time).  ``b = None`` stands for a
    piecewise-constant table (every ``b_k = 0``, as the paper's segmented schedule): numba
    compiles that case without the ``b`` chain, and ``η = a_k`` is bit-identical to ``a_k +
    0·d`` wherever the pair counts (``d ≤ d_0``)."""
    ea = a[0]
    if b is None:
        for q in range(1, len(e)):
            ea = a[q] if d > e[q - 1] else ea
        return ea
    eb = b[0]
    for q in range(1, len(e)):
        c = d > e[q - 1]
        ea = a[q] if c else ea
        eb = b[q] if c else eb
    return ea + eb * d


SENTINEL = 1e18
"""Coordinate of the padding slots of a candidate buffer: farther than any cutoff, finite in
float32 (its square does not overflow)."""

CHUNKS_SMALL = 64
"""The all-pairs kernel processes the members in this many contiguous chunks."""

LANES = 16
"""Candidate buffers are padded to a multiple of this (the widest float32 vector of AVX-512),
so the pair loop has no scalar remainder."""


@njit(inline="always", **VEC_OPTS)
def pairs_buffer(xi, yi, ti, nt, bx, by, bfx, bfy, bmn, e, a, b, d0, inv_d0, one, zero):
    """Forces of UAV ``(xi, yi)`` with the candidates of a buffer (``bx, by``, padded with far
    slots): slots ``ti < t < nt`` count (the buffer starts at the UAV's own cell, so ``t ≤ ti``
    are the UAV itself and the ones before it, each pair once; ``t ≥ nt`` is padding).
    Returns ``(Σ F_x, Σ F_y)`` on the UAV, subtracts each ``F`` from ``bfx, bfy`` (Newton's
    third law) and lowers ``bmn[t]`` to ``d²``; one square root and one division per slot, no
    data-dependent branch."""
    ax = zero
    ay = zero
    for t in range(bx.size):
        dx = xi - bx[t]
        dy = yi - by[t]
        d2 = dx * dx + dy * dy
        d = np.sqrt(d2)  # keeps float32 (math.sqrt would promote to float64)
        inv = one / d
        w = pair_law(eta_select(d, e, a, b), inv, inv_d0)
        live = (t > ti) & (t < nt)
        w = w if (d <= d0) & live else zero
        fx = w * dx
        fy = w * dy
        ax += fx
        ay += fy
        bfx[t] -= fx
        bfy[t] -= fy
        bmn[t] = d2 if (d2 < bmn[t]) & live else bmn[t]
    return ax, ay


@njit(cache=True, nogil=True)
def cell_starts(keys, ncell, off, starts):
    """CSR row pointers of every member whose grid is small enough for a dense table:
    ``starts[off[b] + c]`` is the first sorted slot of cell ``c`` (``off[b] = -1`` marks a
    member left to binary search).  ``off`` and ``starts`` come from :func:`dense_offsets`."""
    b_n, n = keys.shape
    for bm in range(b_n):
        o = off[bm]
        if o < 0:
            continue
        total = 1
        for k in range(ncell.shape[1]):
            total *= ncell[bm, k]
        s = 0
        for c in range(total + 1):
            while s < n and keys[bm, s] < c:
                s += 1
            starts[o + c] = s


def dense_offsets(ncell: Array, n: int, slack: int = 1024) -> tuple[Array, int]:
    """Offsets of each member's row pointers in one flat array (``-1``: grid too large for a
    dense table, more than ``2N + slack`` cells) and the array's length."""
    total = np.prod(ncell.astype(np.float64), axis=1)
    dense = total <= 2.0 * n + slack
    size = np.where(dense, total + 1, 0).astype(np.int64)
    off = np.concatenate([[0], np.cumsum(size)[:-1]]).astype(np.int64)
    return np.where(dense, off, -1), int(size.sum())


@njit(inline="always", **VEC_OPTS)
def _stencil_rows(kb, starts, o, ncell_b, key, reach, ranges):
    """The stencil ranges of cell ``key`` (2-D): from the row pointers where the member has
    them (``o ≥ 0``), else by binary search (:func:`uavswarm.kernels.cells.stencil_ranges`)."""
    if o < 0:
        return stencil_ranges(kb, ncell_b, key, reach, ranges)
    nl = ncell_b[1]
    cl = key % nl
    rest = key // nl
    lo_l = max(cl - reach, 0)
    hi_l = min(cl + reach, nl - 1)
    m = 0
    for a0 in range(max(rest - reach, 0), min(rest + reach, ncell_b[0] - 1) + 1):
        base = a0 * nl
        ranges[m, 0] = starts[o + base + lo_l]
        ranges[m, 1] = starts[o + base + hi_l + 1]
        m += 1
    return m


@njit(inline="always", **VEC_OPTS)
def _buffers(cap, like):
    """Candidate buffers of ``cap`` slots: coordinates, forces and minima of ``like``'s dtype,
    and the sorted slot of each candidate."""
    t = like.dtype
    return (np.empty(cap, dtype=t), np.empty(cap, dtype=t), np.empty(cap, dtype=t),
            np.empty(cap, dtype=t), np.empty(cap, dtype=t), np.empty(cap, dtype=np.int64))


@njit(parallel=True, **VEC_OPTS)
def repulsion_soa_2d(keys, xs, ys, ncell, starts, off, reach, e, a, b, d0, ox, oy, mn):
    """2-D repulsion over the cell list, each pair once (Newton's third law), SoA and branch
    free.  ``keys (B, N)`` sorted cell keys, ``xs, ys (B, N)`` sorted coordinates (float64 or
    float32), ``e, a, b`` the schedule as tuples of the same dtype, ``d0`` of that dtype;
    writes ``ox, oy (B, N)`` (sorted order) and ``mn (B, N)``: for UAV ``j`` the smallest ``d²``
    to a UAV before it among its candidates (every pair within ``d_0`` is a candidate, so
    ``min mn`` is the exact minimum squared distance whenever it is ``≤ d_0²``).

    Per cell, the candidates of its UAVs (the rest of its own row of the stencil from the cell
    on, then the ``reach`` rows after it) are copied into one contiguous buffer padded to a
    multiple of :data:`LANES`; every UAV of the cell runs the branch-free loop over the whole
    buffer, and the buffer's forces and minima are added back once per cell.

    Rows of cells are cut into bands of ``reach`` rows: the even bands of all members run in
    parallel, then the odd ones (a band writes only to its rows and the next ``reach``), so
    there are no races and every sum is taken in a fixed order at any thread count."""
    zero = d0 - d0
    one = d0 / d0  # of d0's dtype (zero + 1 would be float64)
    inv_d0 = one / d0
    far = zero + SENTINEL
    ox[:] = zero
    oy[:] = zero
    mn[:] = np.inf
    for phase in range(2):
        item_b, item_r = band_items(keys, ncell, reach, phase)
        for it in prange(item_b.size):
            bm = item_b[it]
            kb = keys[bm]
            s_lo, s_hi = band_slots(kb, ncell[bm], item_r[it], reach)
            xb = xs[bm]
            yb = ys[bm]
            oxb = ox[bm]
            oyb = oy[bm]
            mnb = mn[bm]
            ranges = np.empty((2 * reach + 1, 2), dtype=np.int64)
            cap = 4 * LANES
            bx, by, bfx, bfy, bmn, bj = _buffers(cap, xs)
            c_lo = s_lo
            while c_lo < s_hi:
                key = kb[c_lo]
                c_hi = c_lo + 1
                while c_hi < s_hi and kb[c_hi] == key:
                    c_hi += 1
                m = _stencil_rows(kb, starts, off[bm], ncell[bm], key, reach, ranges)
                total = 0
                for q in range(m):
                    total += max(ranges[q, 1] - max(ranges[q, 0], c_lo), 0)
                size = (total + LANES - 1) // LANES * LANES
                if size > cap:
                    cap = 2 * size
                    bx, by, bfx, bfy, bmn, bj = _buffers(cap, xs)
                _fill_buffer(xb, yb, ranges, m, c_lo, total, size, far, zero, bx, by, bfx, bfy,
                             bmn, bj)
                vx = bx[:size]
                vy = by[:size]
                vfx = bfx[:size]
                vfy = bfy[:size]
                vmn = bmn[:size]
                for i in range(c_lo, c_hi):
                    fx, fy = pairs_buffer(xb[i], yb[i], i - c_lo, total, vx, vy, vfx, vfy,
                                          vmn, e, a, b, d0, inv_d0, one, zero)
                    oxb[i] += fx
                    oyb[i] += fy
                _add_back(bj, bfx, bfy, bmn, total, oxb, oyb, mnb)
                c_lo = c_hi


@njit(inline="always", **VEC_OPTS)
def _fill_buffer(xb, yb, ranges, m, c_lo, total, size, far, zero, bx, by, bfx, bfy, bmn, bj):
    """The candidates of a cell into the buffer: slots ``j ≥ c_lo`` of the ``m`` stencil
    ranges (``total`` of them; coordinates into ``bx, by``, sorted slot into ``bj``), then up to
    ``size`` the far padding; forces zero and minima ``+inf`` in all ``size`` slots."""
    u = 0
    for q in range(m):
        for j in range(max(ranges[q, 0], c_lo), ranges[q, 1]):
            bx[u] = xb[j]
            by[u] = yb[j]
            bj[u] = j
            u += 1
    for t in range(size):
        if t >= total:
            bx[t] = far
            by[t] = far
        bfx[t] = zero
        bfy[t] = zero
        bmn[t] = np.inf


@njit(inline="always", **VEC_OPTS)
def _add_back(bj, bfx, bfy, bmn, total, oxb, oyb, mnb):
    """The buffer's forces and minima back to the candidates' sorted slots, once per cell:
    ``o[bj_t] += bf_t``, ``mn[bj_t] = min(mn[bj_t], bmn_t)`` for ``t < total``."""
    for t in range(total):
        j = bj[t]
        oxb[j] += bfx[t]
        oyb[j] += bfy[t]
        if bmn[t] < mnb[j]:
            mnb[j] = bmn[t]


@njit(cache=True, nogil=True)
def unsort_soa(order, ox, oy, out):
    """``out[b, order[b, s]] = (ox[b, s], oy[b, s])`` as float64."""
    b_n, n = ox.shape
    for bm in range(b_n):  # serial: a memory-bound copy, not worth waking the threads
        for s in range(n):
            i = order[bm, s]
            out[bm, i, 0] = ox[bm, s]
            out[bm, i, 1] = oy[bm, s]


def vector_table_ok(edges: Array, dim: int) -> bool:
    """True where :func:`field_2d` serves the schedule (2-D, at most :data:`TUPLE_TABLE` edges)."""
    return dim == 2 and np.asarray(edges).size <= TUPLE_TABLE


def field_2d(pb: Array, edges: Array, a: Array, b: Array, dtype: type = np.float64,
             cells: tuple | None = None) -> tuple[Array, Array, tuple]:
    """Net repulsion ``(B, N, 2)`` (float64) and the squared minimum distance among the
    candidate pairs ``(B,)`` of C-contiguous positions ``pb (B, N, 2)``, by
    :func:`repulsion_soa_2d` in ``dtype`` (float64 or float32); also returns the cell list
    ``(keys, order, ps, ncell)`` so other queries of the same positions reuse it.  ``cells``: a
    cell list of these positions built with radius ``d_0/REACH`` (else built here)."""
    from uavswarm.kernels.cells import REACH, build_cells

    bn, n, _ = pb.shape
    d0 = float(edges[-1])
    if cells is None:
        keys, order, ps, ncell, *_ = build_cells(pb, np.full(bn, d0 / REACH))
        cells = (keys, order, ps, ncell)
    keys, order, ps, ncell = cells
    if dtype == np.float32:  # relative to the member's corner: float32 keeps ~7 digits of it
        lo = ps.min(axis=1, keepdims=True)
        xs = (ps[..., 0] - lo[..., 0]).astype(np.float32)
        ys = (ps[..., 1] - lo[..., 1]).astype(np.float32)
    else:
        xs = np.ascontiguousarray(ps[..., 0])
        ys = np.ascontiguousarray(ps[..., 1])
    off, size = dense_offsets(ncell, n)
    starts = np.empty(size, dtype=np.int64)
    cell_starts(keys, ncell, off, starts)
    t = dtype
    e_t = tuple(t(v) for v in edges)
    a_t = tuple(t(v) for v in a)
    b_t = tuple(t(v) for v in b)
    ox = np.empty_like(xs)
    oy = np.empty_like(xs)
    mn = np.empty_like(xs)
    repulsion_soa_2d(keys, xs, ys, ncell, starts, off, REACH, e_t, a_t, b_t, t(d0), ox, oy, mn)
    out = np.empty(pb.shape)
    unsort_soa(order, ox, oy, out)
    return out, mn.min(axis=1).astype(np.float64), cells


@njit(parallel=True, **VEC_OPTS)
def allpairs_soa_2d(p, lo, e, a, b, d0, out, dmin2):
    """Batches of small 2-D swarms (Monte-Carlo), all pairs: per member the coordinates
    ``p[m] - lo[m]`` go to SoA buffers of the kernel's dtype (that of ``d0``) padded to a
    multiple of 8, and every UAV runs the branch-free loop of
    :func:`pairs_buffer` over the UAVs after it (each pair once); ``out (B, N, 2)`` float64
    gets the repulsion, ``dmin2 (B,)`` the exact minimum squared distance.  ``p`` may be a
    strided view (``x[..., :2]``); parallel over the members."""
    b_n, n, _ = p.shape
    zero = d0 - d0
    one = d0 / d0  # of d0's dtype (zero + 1 would be float64)
    inv_d0 = one / d0
    far = zero + SENTINEL
    size = (n + 7) // 8 * 8  # 8 lanes: small swarms waste less padding than with LANES
    n_chunk = min(b_n, CHUNKS_SMALL)
    for ch in prange(n_chunk):  # buffers allocated once per chunk of members
        bx, by, bfx, bfy, bmn, _ = _buffers(size, lo)
        for m in range(ch * b_n // n_chunk, (ch + 1) * b_n // n_chunk):
            for t in range(size):
                if t < n:
                    bx[t] = p[m, t, 0] - lo[m, 0]
                    by[t] = p[m, t, 1] - lo[m, 1]
                else:
                    bx[t] = far
                    by[t] = far
                bfx[t] = zero
                bfy[t] = zero
                bmn[t] = np.inf
            for i in range(n):
                fx, fy = pairs_buffer(bx[i], by[i], i, n, bx, by, bfx, bfy, bmn, e, a, b, d0,
                                      inv_d0, one, zero)
                bfx[i] += fx
                bfy[i] += fy
            best = np.inf
            for t in range(n):
                out[m, t, 0] = bfx[t]
                out[m, t, 1] = bfy[t]
                best = min(best, bmn[t])
            dmin2[m] = best
