"""Pair interactions behind one interface: a core module (the controllers import it); the
numba kernels of :mod:`uavswarm.kernels` are the leaf layer beneath it, and the pair law itself
is :func:`uavswarm.fields.pair_weight`, which every backend's loop is built from.

:class:`PairField` answers the three questions the controllers and the engine ask of a swarm:
the net repulsion on each UAV, the count and centroid of each UAV's repelling set
``R_i = {j ≠ i : d_ij ≤ d_0}``, and the minimum pairwise distance.  The ``allpairs`` backend is
exact NumPy over all pairs (O(N²) memory and time, best for small N).  The ``celllist`` backend
(:mod:`uavswarm.kernels`, numba, parallel) bins each batch member on a grid anchored at the
bounding box of its current positions and sorts the UAVs by cell (CSR, no per-cell capacity): O(N)
memory, O(N · neighbours) time, correct for any positions.  Both give bit-identical pair sets and
forces equal to summation-order rounding (property-tested in ``tests/test_neighbors.py``).  A batch
member holding a non-finite position gets NaN forces on every UAV and (if ``N ≥ 2``) a NaN minimum
distance, on every backend.  Other backends register in :data:`backends` and must do the same.
``backend="auto"`` (:func:`choose_backend`, in :mod:`uavswarm.backend_choice` and re-exported
here) picks by N, batch size and cutoff from a measured cost model; ``compiled_allpairs`` (numba,
all pairs, parallel over the batch) serves batches of small swarms.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uavswarm.backend_choice import (
    AUTO_NUMPY_WORK,
    COMPILED,
    COST_MODEL,
    DEFAULT_WINDOW_UAVS,
    WINDOW_CELLS,
    backend_cost_ms,
    choose_backend,
    window_fraction,
)
from uavswarm.fields import PiecewiseAffine, pair_geometry, repulsion
from uavswarm.registry import Registry

Array = np.ndarray


@dataclass(frozen=True)
class Sample:
    """What one pass over the pairs of positions ``p`` gives: the net repulsion ``force
    (B, N, dim)``, the minimum pairwise distance ``min_distance (B,)`` where that pass found it
    exactly (NaN where it could not: the caller asks the backend's ``min_distance``), and the
    backend's neighbour structure ``cells`` (reused by other queries of the same ``p``)."""

    force: Array
    min_distance: Array
    cells: object = None


@dataclass(frozen=True)
class Backend:
    """A neighbour-search backend: three batched functions of positions ``(B, N, dim)``, and
    optionally ``sample(p, schedule, precision) -> Sample | None`` (``None``: not served, use
    the three functions), one pass giving the repulsion and the minimum distance together."""

    repulsion: Callable[[Array, PiecewiseAffine], Array]
    neighbour_stats: Callable[[Array, float], tuple[Array, Array]]
    min_distance: Callable[[Array], Array]
    sample: Callable[[Array, PiecewiseAffine, str], Sample | None] | None = None


backends: Registry[Backend] = Registry("neighbour backend")


def non_finite_members(p: Array) -> Array:
    """``(B,)`` mask of the batch members of ``p (B, N, dim)`` that hold a non-finite position."""
    return ~np.isfinite(p).all(axis=(-1, -2))


def _allpairs_repulsion(p: Array, schedule: PiecewiseAffine) -> Array:
    return np.where(non_finite_members(p)[..., None, None], np.nan, repulsion(p, schedule))


def _allpairs_stats(p: Array, d0: float) -> tuple[Array, Array]:
    _, d = pair_geometry(p)
    m = d <= d0
    count = m.sum(axis=-1)
    s = np.einsum("...ij,...jk->...ik", m.astype(float), p)
    centroid = np.where(count[..., None] > 0, s / np.maximum(count, 1)[..., None], p)
    return count, centroid


def _allpairs_min_distance(p: Array) -> Array:
    if p.shape[-2] < 2:
        return np.full(p.shape[:-2], np.inf)
    _, d = pair_geometry(p)
    return np.where(non_finite_members(p), np.nan, d.min(axis=(-1, -2)))


backends.register("allpairs", Backend(_allpairs_repulsion, _allpairs_stats,
                                      _allpairs_min_distance))


def _celllist_repulsion(p: Array, schedule: PiecewiseAffine) -> Array:
    from uavswarm.kernels.celllist import repulsion_celllist

    return repulsion_celllist(p, schedule.edges, schedule.a, schedule.b)


def _celllist_stats(p: Array, d0: float) -> tuple[Array, Array]:
    from uavswarm.kernels.celllist import neighbour_stats_celllist

    return neighbour_stats_celllist(p, d0)


def _celllist_min_distance(p: Array) -> Array:
    from uavswarm.kernels.celllist import min_distance_celllist

    return min_distance_celllist(p)


def _celllist_sample(p: Array, schedule: PiecewiseAffine, precision: str) -> Sample | None:
    """2-D swarms and tables of up to ``kernels.TUPLE_TABLE`` edges: the vectorised kernel
    (:func:`uavswarm.kernels.field_2d`), whose pass also gives the exact minimum distance of
    every member that has a pair within ``d_0`` (any pair within ``d_0`` is a candidate)."""
    from uavswarm import kernels
    from uavswarm.kernels.common import as_batch

    if not kernels.vector_table_ok(schedule.edges, p.shape[-1]) or p.shape[-2] < 2:
        return None
    pb, _ = as_batch(p)
    dtype = np.float32 if precision == "float32" else np.float64
    force, dmin2, cells = kernels.field_2d(pb, schedule.edges, schedule.a, schedule.b, dtype)
    bad = non_finite_members(pb)
    force[bad] = np.nan
    dmin = np.sqrt(dmin2)
    dmin = np.where(bad, np.nan, np.where(dmin <= schedule.d0, dmin, np.nan))
    lead = p.shape[:-2]
    return Sample(force.reshape(p.shape), dmin.reshape(lead), cells)


backends.register("celllist", Backend(_celllist_repulsion, _celllist_stats,
                                      _celllist_min_distance, _celllist_sample))


def _compiled_allpairs_repulsion(p: Array, schedule: PiecewiseAffine) -> Array:
    from uavswarm.kernels.allpairs import repulsion_allpairs

    return repulsion_allpairs(p, schedule.edges, schedule.a, schedule.b)


def _compiled_allpairs_stats(p: Array, d0: float) -> tuple[Array, Array]:
    from uavswarm.kernels.allpairs import neighbour_stats_allpairs

    return neighbour_stats_allpairs(p, d0)


def _compiled_allpairs_min_distance(p: Array) -> Array:
    from uavswarm.kernels.allpairs import min_distance_allpairs

    return min_distance_allpairs(p)


def _compiled_allpairs_sample(p: Array, schedule: PiecewiseAffine, precision: str
                              ) -> Sample | None:
    """2-D batches and tables of up to ``kernels.TUPLE_TABLE`` edges: the vectorised all-pairs
    kernel (:func:`uavswarm.kernels.allpairs_soa_2d`), repulsion and exact minimum in one pass."""
    from uavswarm import kernels
    from uavswarm.kernels.common import as_batch_view

    if not kernels.vector_table_ok(schedule.edges, p.shape[-1]) or p.shape[-2] < 2:
        return None
    pb, lead = as_batch_view(p)
    t = np.float32 if precision == "float32" else np.float64
    bad = non_finite_members(pb)
    lo = np.where(bad[:, None], 0.0, pb.min(axis=1)).astype(t) if t == np.float32 else \
        np.zeros((pb.shape[0], 2))
    force = np.empty(pb.shape)
    dmin2 = np.empty(pb.shape[0], dtype=t)
    kernels.allpairs_soa_2d(pb, lo, tuple(t(v) for v in schedule.edges),
                            tuple(t(v) for v in schedule.a), tuple(t(v) for v in schedule.b),
                            t(schedule.d0), force, dmin2)
    force[bad] = np.nan
    dmin = np.where(bad, np.nan, np.sqrt(dmin2.astype(np.float64)))
    return Sample(force.reshape(p.shape), dmin.reshape(lead))


backends.register("compiled_allpairs", Backend(
    _compiled_allpairs_repulsion, _compiled_allpairs_stats, _compiled_allpairs_min_distance,
    _compiled_allpairs_sample))


def neighbour_pairs(p: Array, d0: float, backend: str = "celllist") -> Array:
    """Every ordered pair ``(b, i, j)``, ``i ≠ j``, with ``d_ij ≤ d_0`` (the repelling sets),
    ``(n_pairs, 3)`` int64 in lexicographic order; ``backend`` ``"allpairs"`` or ``"celllist"``."""
    p = np.asarray(p, dtype=float)
    pb = p.reshape((int(np.prod(p.shape[:-2])), *p.shape[-2:]))
    if backend == "allpairs":
        _, d = pair_geometry(pb)
        return np.argwhere(d <= d0).astype(np.int64)
    from uavswarm.kernels.celllist import neighbour_pairs_celllist

    return neighbour_pairs_celllist(pb, d0)


PRECISIONS = ("float64", "float32")
"""Arithmetic of the pair kernels: float64 (the default and the reference) or float32."""


class _LastSample:
    """The last :class:`Sample` a field computed, per thread, with a copy of its positions:
    every query of the same positions in one control sample (the controller's repulsion, the
    engine's minimum distance, neighbour statistics) reuses the one pass.  A hit needs equal
    contents (``np.array_equal``), so a changed array is never served stale."""

    def __init__(self) -> None:
        self._local = threading.local()

    def get(self, p: Array) -> Sample | None:
        hit = getattr(self._local, "hit", None)
        if hit is None:
            return None
        q, sample = hit
        if q.shape != p.shape:
            return None
        if p.ndim == 3 and p.dtype == np.float64:
            from uavswarm.kernels.cache import same_contents

            return sample if same_contents(q, p) else None  # no temporaries
        return sample if np.array_equal(q, p) else None

    def put(self, p: Array, sample: Sample) -> Sample:
        hit = getattr(self._local, "hit", None)
        if hit is not None and hit[0].shape == p.shape and hit[0].dtype == p.dtype:
            q = hit[0]  # private to this cache: refilled in place (no new pages to fault in)
            if p.ndim == 3 and p.dtype == np.float64:
                from uavswarm.kernels.cache import copy_into

                copy_into(q, p)
            else:
                np.copyto(q, p)
        else:
            q = np.array(p, copy=True)
        self._local.hit = (q, sample)
        return sample


def _lane_table(schedule: PiecewiseAffine, precision: str) -> tuple:
    """:meth:`PairField.lane_table` of a schedule (``b = None`` where every ``b_k = 0``)."""
    t = np.float32 if precision == "float32" else np.float64
    b = None if not np.any(schedule.b) else tuple(t(v) for v in schedule.b)
    return (tuple(t(v) for v in schedule.edges), tuple(t(v) for v in schedule.a), b,
            t(schedule.d0), np.empty(0, t) if t == np.float32 else None)


@dataclass(frozen=True)
class PairField:
    """The repulsive pair field of a swarm with coefficient schedule ``schedule``.

    ``precision``: ``"float64"`` (default, the reference arithmetic) or ``"float32"`` (the
    vectorised cell-list kernel in single precision, twice the SIMD width; the error it costs
    is measured in ``docs/performance.md``); other backends always compute in float64."""

    schedule: PiecewiseAffine
    backend: str = "auto"
    precision: str = "float64"
    _last: _LastSample = field(default_factory=_LastSample, init=False, compare=False,
                               repr=False)
    _tables: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {self.precision!r}")

    def sample(self, p: Array) -> Sample | None:
        """One pass over the pairs of ``p`` (repulsion and minimum distance together) where the
        backend has one, shared by every query of the same positions; else ``None``."""
        hit = self._last.get(p)
        if hit is not None:
            return hit
        be = self._backend(p)
        if be.sample is None:
            return None
        s = be.sample(p, self.schedule, self.precision)
        return None if s is None else self._last.put(p, s)

    def _backend(self, p: Array) -> Backend:
        return backends[self.backend_for(p)]

    def remember(self, p: Array, sample: Sample) -> Sample:
        """Keep ``sample``, computed by a caller's own pass over the pairs of ``p`` (a fused
        controller kernel), for the other queries of the same positions."""
        return self._last.put(p, sample)

    def lane_table(self, p: Array) -> tuple | None:
        """``(edges, a, b, d_0, proto32)`` in the field's precision (tuples and scalars of its
        dtype; ``proto32`` an empty float32 array for float32, ``None`` for float64) for the
        lane kernels of :mod:`uavswarm.kernels.lanes`, where they serve ``p``: 2-D batches
        ``(B, N, 2)`` with ``N ≥ 2`` on the ``compiled_allpairs`` backend and a table of at most
        ``kernels.TUPLE_TABLE`` edges; else ``None``.  ``b`` is ``None`` for a
        piecewise-constant table (the kernels then skip its select chain, bit-identical)."""
        if p.ndim != 3 or p.shape[-1] != 2 or p.shape[-2] < 2:
            return None
        if self.backend_for(p) != "compiled_allpairs":
            return None
        from uavswarm import kernels

        if not kernels.vector_table_ok(self.schedule.edges, 2):
            return None
        hit = self._tables.get(self.precision)
        if hit is None:
            hit = self._tables[self.precision] = _lane_table(self.schedule, self.precision)
        return hit

    def backend_for(self, p: Array) -> str:
        """The backend name the field uses for positions ``p (..., N, dim)``."""
        batch = int(np.prod(p.shape[:-2])) if p.ndim > 2 else 1
        return choose_backend(p.shape[-2], self.backend, batch, p, self.d0)

    @property
    def d0(self) -> float:
        return self.schedule.d0

    def fixed_for(self, p: Array) -> PairField:
        """This field with its backend chosen once, for a run starting from ``p (B, N, dim)``
        (``"auto"`` resolved by :func:`choose_backend` from N, batch, threads and the cutoff
        at the paper's settled density, not from the positions, so no member's start changes
        another's backend; a named backend is kept): every query of the run uses it."""
        batch = int(np.prod(p.shape[:-2])) if p.ndim > 2 else 1
        return PairField(self.schedule, choose_backend(p.shape[-2], self.backend, batch),
                         self.precision)

    def is_large(self, p: Array) -> bool:
        """True where the swarm ``p`` runs on a compiled backend; the controllers then use
        their fused kernels too."""
        return self.backend_for(p) in COMPILED

    def repulsion(self, p: Array) -> Array:
        """``Σ_j η(d_ij) f(d_ij) n_ij`` for every UAV, ``(B, N, dim)``; NaN on every UAV of a
        batch member that holds a non-finite position (whatever the backend)."""
        s = self.sample(p)
        return s.force if s is not None else self._backend(p).repulsion(p, self.schedule)

    def neighbour_stats(self, p: Array) -> tuple[Array, Array]:
        """``(|R_i|, c_i)``: size and centroid of each repelling set (``c_i = p_i`` if empty)."""
        return self._backend(p).neighbour_stats(p, self.d0)

    def min_distance(self, p: Array) -> Array:
        """``min_{i<j} d_ij`` per batch member, ``(B,)``; NaN for a member that holds a
        non-finite position (whatever the backend).  Served from this sample's pass where the
        repulsion of the same positions found it (exact), else computed."""
        s = self._last.get(p)
        if s is not None and not np.isnan(s.min_distance).any():
            return s.min_distance
        if s is not None:
            missing = np.isnan(s.min_distance) & ~non_finite_members(
                p.reshape(-1, *p.shape[-2:])).reshape(s.min_distance.shape)
            if not missing.any():
                return s.min_distance
            return np.where(missing, self._backend(p).min_distance(p), s.min_distance)
        return self._backend(p).min_distance(p)


__all__ = [
    "AUTO_NUMPY_WORK", "COMPILED", "COST_MODEL", "DEFAULT_WINDOW_UAVS", "PRECISIONS",
    "WINDOW_CELLS", "Backend", "PairField", "Sample", "backend_cost_ms", "backends",
    "choose_backend", "neighbour_pairs", "non_finite_members", "window_fraction",
]
