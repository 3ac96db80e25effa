"""Pair interactions behind one interface (SPEC §1, §4; scale in issue 6).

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
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uavswarm.fields import PiecewiseAffine, pair_geometry, repulsion
from uavswarm.registry import Registry

Array = np.ndarray


@dataclass(frozen=True)
class Backend:
    """A neighbour-search backend: three batched functions of positions ``(B, N, dim)``."""

    repulsion: Callable[[Array, PiecewiseAffine], Array]
    neighbour_stats: Callable[[Array, float], tuple[Array, Array]]
    min_distance: Callable[[Array], Array]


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
    from uavswarm.kernels import repulsion_celllist

    return repulsion_celllist(p, schedule.edges, schedule.a, schedule.b)


def _celllist_stats(p: Array, d0: float) -> tuple[Array, Array]:
    from uavswarm.kernels import neighbour_stats_celllist

    return neighbour_stats_celllist(p, d0)


def _celllist_min_distance(p: Array) -> Array:
    from uavswarm.kernels import min_distance_celllist

    return min_distance_celllist(p)


backends.register("celllist", Backend(_celllist_repulsion, _celllist_stats,
                                      _celllist_min_distance))


def _compiled_allpairs_repulsion(p: Array, schedule: PiecewiseAffine) -> Array:
    from uavswarm.kernels import repulsion_allpairs

    return repulsion_allpairs(p, schedule.edges, schedule.a, schedule.b)


def _compiled_allpairs_stats(p: Array, d0: float) -> tuple[Array, Array]:
    from uavswarm.kernels import neighbour_stats_allpairs

    return neighbour_stats_allpairs(p, d0)


def _compiled_allpairs_min_distance(p: Array) -> Array:
    from uavswarm.kernels import min_distance_allpairs

    return min_distance_allpairs(p)


backends.register("compiled_allpairs", Backend(
    _compiled_allpairs_repulsion, _compiled_allpairs_stats, _compiled_allpairs_min_distance))


def neighbour_pairs(p: Array, d0: float, backend: str = "celllist") -> Array:
    """Every ordered pair ``(b, i, j)``, ``i ≠ j``, with ``d_ij ≤ d_0`` (the repelling sets),
    ``(n_pairs, 3)`` int64 in lexicographic order; ``backend`` ``"allpairs"`` or ``"celllist"``."""
    p = np.asarray(p, dtype=float)
    pb = p.reshape((int(np.prod(p.shape[:-2])), *p.shape[-2:]))
    if backend == "allpairs":
        _, d = pair_geometry(pb)
        return np.argwhere(d <= d0).astype(np.int64)
    from uavswarm.kernels import neighbour_pairs_celllist

    return neighbour_pairs_celllist(pb, d0)


@dataclass(frozen=True)
class PairField:
    """The repulsive pair field of a swarm with coefficient schedule ``schedule``."""

    schedule: PiecewiseAffine
    backend: str = "auto"

    def _backend(self, shape: tuple[int, ...]) -> Backend:
        batch = int(np.prod(shape[:-2])) if len(shape) > 2 else 1
        return backends[choose_backend(shape[-2], self.backend, batch)]

    @property
    def d0(self) -> float:
        return self.schedule.d0

    def is_large(self, p: Array) -> bool:
        """True where the swarm ``p`` runs on a compiled backend; the controllers then use
        their fused kernels too."""
        batch = int(np.prod(p.shape[:-2])) if p.ndim > 2 else 1
        return choose_backend(p.shape[-2], self.backend, batch) in COMPILED

    def repulsion(self, p: Array) -> Array:
        """``Σ_j η(d_ij) f(d_ij) n_ij`` for every UAV, ``(B, N, dim)``; NaN on every UAV of a
        batch member that holds a non-finite position (whatever the backend)."""
        return self._backend(p.shape).repulsion(p, self.schedule)

    def neighbour_stats(self, p: Array) -> tuple[Array, Array]:
        """``(|R_i|, c_i)``: size and centroid of each repelling set (``c_i = p_i`` if empty)."""
        return self._backend(p.shape).neighbour_stats(p, self.d0)

    def min_distance(self, p: Array) -> Array:
        """``min_{i<j} d_ij`` per batch member, ``(B,)``; NaN for a member that holds a
        non-finite position (whatever the backend)."""
        return self._backend(p.shape).min_distance(p)


AUTO_CELLLIST_N = 64
"""Above this many agents ``backend="auto"`` uses the cell list.  Measured (docs/performance.md,
one swarm, d_0 = 14.3, 2-core machine): repulsion all-pairs / cell list = 0.12 / 0.29 ms at
N = 20, 0.26 / 0.19 ms at N = 50, 0.73 / 0.23 ms at N = 100, 22 / 0.5 ms at N = 400."""

AUTO_CELLLIST_WORK = 100_000
"""At or below :data:`AUTO_CELLLIST_N` agents, a batch holding more than this many pair slots
``B·N²`` (a 1000-seed batch of 20 UAVs) runs on ``compiled_allpairs``: one numba call over all
members, all pairs of each, instead of ``(B, N, N, 2)`` NumPy arrays or a cell grid per member
(benchmarks/bench_montecarlo.py)."""

COMPILED = ("celllist", "compiled_allpairs")


def choose_backend(n: int, backend: str = "auto", batch: int = 1) -> str:
    """The backend ``backend="auto"`` picks for ``batch`` swarms of ``n`` UAVs: ``celllist``
    above :data:`AUTO_CELLLIST_N` UAVs, ``compiled_allpairs`` for batches of small swarms above
    :data:`AUTO_CELLLIST_WORK` pair slots, else NumPy ``allpairs``; any other name is returned
    as given."""
    if backend != "auto":
        return backend
    if n > AUTO_CELLLIST_N:
        return "celllist"
    if n > 1 and batch * n * n > AUTO_CELLLIST_WORK:
        return "compiled_allpairs"
    return "allpairs"
