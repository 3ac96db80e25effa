"""Pair interactions behind one interface (SPEC §1, §4; scale in issue 6).

:class:`PairField` answers the three questions the controllers and the engine ask of a swarm:
the net repulsion on each UAV, the count and centroid of each UAV's repelling set
``R_i = {j ≠ i : d_ij ≤ d_0}``, and the minimum pairwise distance.  The ``allpairs`` backend is
exact NumPy over all pairs (O(N²) memory and time, best for small N).  Other backends register
in :data:`backends` and must give identical pair sets and forces.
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
    return d.min(axis=(-1, -2))


backends.register("allpairs", Backend(repulsion, _allpairs_stats,
                                      _allpairs_min_distance))


@dataclass(frozen=True)
class PairField:
    """The repulsive pair field of a swarm with coefficient schedule ``schedule``."""

    schedule: PiecewiseAffine
    backend: str = "auto"

    def _backend(self, n: int) -> Backend:
        name = self.backend
        if name == "auto":
            name = "celllist" if n > AUTO_CELLLIST_N and "celllist" in backends else "allpairs"
        return backends[name]

    @property
    def d0(self) -> float:
        return self.schedule.d0

    def repulsion(self, p: Array) -> Array:
        """``Σ_j η(d_ij) f(d_ij) n_ij`` for every UAV, ``(B, N, dim)``."""
        return self._backend(p.shape[-2]).repulsion(p, self.schedule)

    def neighbour_stats(self, p: Array) -> tuple[Array, Array]:
        """``(|R_i|, c_i)``: size and centroid of each repelling set (``c_i = p_i`` if empty)."""
        return self._backend(p.shape[-2]).neighbour_stats(p, self.d0)

    def min_distance(self, p: Array) -> Array:
        """``min_{i<j} d_ij`` per batch member, ``(B,)``."""
        return self._backend(p.shape[-2]).min_distance(p)


AUTO_CELLLIST_N = 400
"""Above this many agents ``backend="auto"`` uses the cell list (where it is installed)."""
