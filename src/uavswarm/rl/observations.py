"""Per-agent observations: own state relative to the target and the K nearest neighbours.

Layout of one agent's observation vector (``dim`` spatial axes, ``K`` neighbours):

``[p_i - p_O (dim), v_i (dim), (cos θ_i, sin θ_i) if the plant has a heading, stage if the task
has two stages, then K blocks (p_j - p_i (dim), v_j - v_i (dim), mask)]``

Neighbours are the agents within the sensing range ``r``, nearest first (equal distances by
index); the rows past the last neighbour are zero with mask 0.  All functions are pure and
batch-first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from uavswarm.fields import pair_geometry

Array = np.ndarray

DENSE_NEIGHBOURS_MAX_N = 256
"""Up to this many agents per swarm the neighbours come from the all-pairs distance matrix;
above, from a k-d tree per swarm (O(N log N))."""


@dataclass(frozen=True)
class Layout:
    """Where each feature sits in an observation vector."""

    dim: int
    k: int
    heading: bool
    stage: bool

    @property
    def own(self) -> int:
        return 2 * self.dim + 2 * self.heading + self.stage

    @property
    def per_neighbour(self) -> int:
        return 2 * self.dim + 1

    @property
    def size(self) -> int:
        return self.own + self.k * self.per_neighbour

    def bounds(self) -> tuple[Array, Array]:
        """``(low, high)``: unbounded positions and velocities, ``[-1, 1]`` for the heading's
        cosine and sine, ``[0, 1]`` for the stage and the masks."""
        lo, hi = np.full(self.size, -np.inf), np.full(self.size, np.inf)
        i = 2 * self.dim
        if self.heading:
            lo[i:i + 2], hi[i:i + 2] = -1.0, 1.0
            i += 2
        if self.stage:
            lo[i], hi[i] = 0.0, 1.0
        masks = self.own + np.arange(self.k) * self.per_neighbour + 2 * self.dim
        lo[masks], hi[masks] = 0.0, 1.0
        return lo, hi

    def split(self, obs: Array) -> dict[str, Array]:
        """The named parts of observations ``(..., size)``: ``p_rel``, ``v``, ``heading``
        (cos, sin; if any), ``stage`` (if any), ``dp``, ``dv`` ``(..., K, dim)``, ``mask``
        ``(..., K)``."""
        d = self.dim
        out = {"p_rel": obs[..., :d], "v": obs[..., d:2 * d]}
        i = 2 * d
        if self.heading:
            out["heading"] = obs[..., i:i + 2]
            i += 2
        if self.stage:
            out["stage"] = obs[..., i]
        nb = obs[..., self.own:].reshape(*obs.shape[:-1], self.k, self.per_neighbour)
        out.update(dp=nb[..., :d], dv=nb[..., d:2 * d], mask=nb[..., 2 * d])
        return out


def nearest_within(p: Array, k: int, r: float, d: Array | None = None) -> tuple[Array, Array]:
    """The ``k`` nearest other agents of each agent within distance ``r``: indices ``(B, N, k)``
    (``-1`` past the last one) and distances ``(B, N, k)`` (``inf`` there), nearest first.
    ``d``: the all-pairs distances of ``p`` (:func:`pair_distances`) where already at hand."""
    b, n, _ = p.shape
    idx = np.full((b, n, k), -1, dtype=np.int64)
    dist = np.full((b, n, k), np.inf)
    k_eff = min(k, n - 1)
    if k_eff <= 0:
        return idx, dist
    if n <= DENSE_NEIGHBOURS_MAX_N:
        d = pair_distances(p) if d is None else d
        assert d is not None  # pair_distances gives them up to DENSE_NEIGHBOURS_MAX_N agents
        if k_eff < n - 1:  # the k smallest first, then sorted (by distance, then index)
            part = np.argpartition(d, k_eff - 1, axis=-1)[..., :k_eff]
            dpart = np.take_along_axis(d, part, axis=-1)
            key = np.lexsort((part, dpart), axis=-1)
            order = np.take_along_axis(part, key, axis=-1)
        else:
            order = np.argsort(d, axis=-1, kind="stable")[..., :k_eff]
        dk = np.take_along_axis(d, order, axis=-1)
    else:
        order = np.empty((b, n, k_eff), dtype=np.int64)
        dk = np.empty((b, n, k_eff))
        for m in range(b):
            dd, ii = cKDTree(p[m]).query(p[m], k=k_eff + 1)
            dk[m], order[m] = dd[:, 1:], ii[:, 1:]
    inside = dk <= r
    idx[..., :k_eff] = np.where(inside, order, -1)
    dist[..., :k_eff] = np.where(inside, dk, np.inf)
    return idx, dist


def pair_distances(p: Array) -> Array | None:
    """All-pairs distances ``(B, N, N)`` (``inf`` on the diagonal) for swarms of up to
    :data:`DENSE_NEIGHBOURS_MAX_N` agents, else ``None``."""
    return pair_geometry(p)[1] if p.shape[-2] <= DENSE_NEIGHBOURS_MAX_N else None


def neighbour_rows(p: Array, v: Array, k: int, r: float, d: Array | None = None) -> Array:
    """The neighbour blocks ``(B, N, K, 2·dim + 1)``: ``(p_j - p_i, v_j - v_i, 1)`` of the
    ``K`` nearest ``j`` within ``r``, zero rows past the last (the NumPy reference of
    :func:`uavswarm.rl.kernels.sense`; ``d`` as in :func:`nearest_within`)."""
    b, n, _ = p.shape
    idx, _ = nearest_within(p, k, r, d)
    valid = idx >= 0
    safe = np.where(valid, idx, 0).reshape(b, n * k, 1)
    pj = np.take_along_axis(p, safe, axis=1).reshape(b, n, k, -1)
    vj = np.take_along_axis(v, safe, axis=1).reshape(b, n, k, -1)
    dp = np.where(valid[..., None], pj - p[:, :, None, :], 0.0)
    dv = np.where(valid[..., None], vj - v[:, :, None, :], 0.0)
    return np.concatenate([dp, dv, valid[..., None].astype(float)], axis=-1)


def observe(layout: Layout, p: Array, v: Array, p_o: Array, r: float,
            heading: Array | None = None, stage: Array | None = None,
            rows: Array | None = None) -> Array:
    """Observations ``(B, N, layout.size)`` of positions ``p`` and velocities ``v``
    ``(B, N, dim)``, headings ``(B, N)`` and stages ``(B,)``; ``rows``: the neighbour blocks
    where already at hand (default: :func:`neighbour_rows`)."""
    b, n, dim = p.shape
    if rows is None:
        rows = neighbour_rows(p, v, layout.k, r)
    out = np.empty((b, n, layout.size))
    out[..., :dim] = p - p_o
    out[..., dim:2 * dim] = v
    i = 2 * dim
    if layout.heading:
        assert heading is not None, "this layout observes headings"
        out[..., i] = np.cos(heading)
        out[..., i + 1] = np.sin(heading)
        i += 2
    if layout.stage:
        out[..., i] = np.asarray(stage, float)[:, None]
    out[..., layout.own:] = rows.reshape(b, n, layout.k * layout.per_neighbour)
    return out
