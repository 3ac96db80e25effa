"""Snapshot metrics of compactness, separation and alignment (theory.md §11), and
:func:`over_time`, which maps a snapshot metric over the time axis.

A snapshot is ``(..., N, dim)`` with any leading batch dimensions; a metric returns ``(...)``
(NaN for a snapshot holding any non-finite value).  The r-disk graph metrics are in
:mod:`uavswarm.metrics.graph`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

import uavswarm.metrics.distances as dist
from uavswarm.metrics.distances import BLOCK_ELEMENTS, batch_chunk, dense_distances, pair_distances
from uavswarm.metrics.series import finite_snapshot, flatten_batch

Array = np.ndarray

NUMBA_MIN_N = 2048
"""Above this ``N``, :func:`pair_distance_sum` (``backend="auto"``) uses the numba kernel."""


# --------------------------------------------------------------------------------------------
# Compactness: Σ d_ij, C and C̄ (Eqs. 56-58, reconstructed [R-high]; C̄ is ours)
# --------------------------------------------------------------------------------------------
def _pds_numpy(p: Array, chunk: int | None) -> Array:
    """Chunked ``Σ_{i<j} d_ij`` of ``(B, N, dim)``: rows ``[a, a+c)`` against columns ``j ≥ a``,
    a slice of the batch at a time; memory ``O(c · N)`` per batch member."""
    nb, n, dim = p.shape
    if chunk is None:
        chunk = max(1, min(n, BLOCK_ELEMENTS // (n * dim)))
    bstep = batch_chunk(chunk * n * dim)
    total = np.zeros(nb)
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        c = b - a
        upper = np.triu(np.ones((c, c)), 1)
        for k in range(0, nb, bstep):
            d = pair_distances(p[k:k + bstep, a:b], p[k:k + bstep, a:])  # (b, c, N-a): j = a + col
            total[k:k + bstep] += d[:, :, c:].sum(axis=(-1, -2))
            total[k:k + bstep] += np.sum(d[:, :, :c] * upper, axis=(-1, -2))
    return total


def pair_distance_sum(p: Array, chunk: int | None = None, backend: str = "auto") -> Array:
    """Total pairwise distance, Eq. (56), reconstructed: ``D = Σ_{i<j} d_ij``.

    Never builds the ``N × N`` matrix for large ``N``: ``backend="numpy"`` works on row blocks of
    ``chunk`` UAVs (memory ``O(N · chunk)``; default chunk keeps a block near 4 M values),
    ``backend="numba"`` is a parallel loop over pairs (memory ``O(N)``; N = 100 000: ~10 s on
    2 cores).  ``"auto"`` picks numba above ``N = 2048`` if it is installed.  Returns ``(...)``
    (``0`` for ``N < 2``; NaN if the snapshot holds NaN)."""
    x, batch = flatten_batch(p)
    n = x.shape[1]
    if backend == "auto":
        backend = "numpy"
        if n > NUMBA_MIN_N:
            try:
                import numba  # noqa: F401

                backend = "numba"
            except ImportError:  # pragma: no cover - numba is a dependency
                pass
    if n < 2:
        out = np.where(finite_snapshot(x), 0.0, np.nan)
    elif backend == "numpy":
        out = _pds_numpy(x, chunk)
    elif backend == "numba":
        from uavswarm.kernels.allpairs import pair_distance_sums

        out = pair_distance_sums(np.ascontiguousarray(x))
    else:
        raise ValueError(f"unknown backend {backend!r}; use 'auto', 'numpy' or 'numba'")
    return out.reshape(batch)


def clustering_metric(p: Array, **kw: Any) -> Array:
    """The paper's clustering metric, Eqs. (56-58), reconstructed: ``C = 1 / Σ_{i<j} d_ij``.

    Scales with ``N⁻²``; compare across ``N`` with :func:`clustering_metric_mean`.  Returns
    ``(...)``; NaN for ``N < 2``, ``inf`` if all UAVs coincide.  ``kw`` go to
    :func:`pair_distance_sum`."""
    return clustering_metrics(p, **kw)[0]


def clustering_metric_mean(p: Array, **kw: Any) -> Array:
    """Normalised clustering metric (ours, theory.md §7):
    ``C̄ = (N(N-1)/2) / Σ_{i<j} d_ij = 1 / mean_{i<j} d_ij``.  Returns ``(...)``."""
    return clustering_metrics(p, **kw)[1]


def clustering_metrics(p: Array, **kw: Any) -> tuple[Array, Array]:
    """``(C, C̄)`` of :func:`clustering_metric` and :func:`clustering_metric_mean` from one
    :func:`pair_distance_sum` (the O(N²) part: ~5 s at N = 10⁵ on 2 cores)."""
    d = pair_distance_sum(p, **kw)
    n = np.shape(p)[-2]
    with np.errstate(divide="ignore", invalid="ignore"):
        return (np.where(n >= 2, 1.0 / d, np.nan),
                np.where(n >= 2, 0.5 * n * (n - 1) / d, np.nan))


# --------------------------------------------------------------------------------------------
# Separation: nearest neighbours, d_min (theory.md §11)
# --------------------------------------------------------------------------------------------
def nearest_neighbour_distance(p: Array) -> Array:
    """Distance from each UAV to its nearest other UAV, ``min_{j≠i} d_ij``; exact.

    All pairs (batch-chunked) for ``N ≤ 512``, a ``cKDTree`` per snapshot above.  Returns
    ``(..., N)``: ``inf`` for ``N = 1``, NaN for every UAV of a snapshot holding NaN."""
    x, batch = flatten_batch(p)
    nb, n, dim = x.shape
    out = np.full((nb, n), np.inf)
    if n >= 2:
        if n <= dist.DENSE_PAIRS_MAX_N:
            step = batch_chunk(n * n * dim)
            eye = np.eye(n, dtype=bool)
            for a in range(0, nb, step):
                d = dense_distances(x[a:a + step])
                d[:, eye] = np.inf
                out[a:a + step] = d.min(axis=-1)
        else:
            for b in range(nb):
                if np.all(np.isfinite(x[b])):
                    out[b] = cKDTree(x[b]).query(x[b], k=2)[0][:, 1]
    out[~finite_snapshot(x)] = np.nan
    return out.reshape((*batch, n))


def min_pairwise_distance(p: Array) -> Array:
    """Minimum separation ``d_min = min_{i≠j} d_ij`` (theory.md §11), exact (``cKDTree`` for
    large ``N``).  Returns ``(...)``; ``inf`` for ``N < 2``, NaN for a snapshot holding NaN."""
    return np.min(nearest_neighbour_distance(p), axis=-1)


def mean_nearest_neighbour_distance(p: Array) -> Array:
    """Mean nearest-neighbour distance ``(1/N) Σ_i min_{j≠i} d_ij``.  Returns ``(...)``; NaN for
    ``N < 2``."""
    nn = nearest_neighbour_distance(p)
    if nn.shape[-1] < 2:
        return np.full(nn.shape[:-1], np.nan)
    return np.mean(nn, axis=-1)


def cohesion_radius(p: Array) -> Array:
    """Cohesion radius ``max_i ||p_i - p̄||`` about the centroid ``p̄`` (theory.md §11).
    Returns ``(...)``."""
    p = np.asarray(p, dtype=float)
    c = p.mean(axis=-2, keepdims=True)
    return np.sqrt(np.max(np.sum((p - c) ** 2, axis=-1), axis=-1))


def velocity_mismatch(v: Array) -> Array:
    """Olfati-Saber velocity mismatch ``K = ½ Σ_i ||v_i - v̄||²`` (some write it
    with positions; it is the velocity disagreement).  Returns ``(...)``."""
    v = np.asarray(v, dtype=float)
    return 0.5 * np.sum((v - v.mean(axis=-2, keepdims=True)) ** 2, axis=(-1, -2))


# --------------------------------------------------------------------------------------------
# Alignment (theory.md §11)
# --------------------------------------------------------------------------------------------
def order_parameter(v: Array, v_min: float = 0.0) -> Array:
    """Order parameter (polarisation) ``Φ = (1/N') ||Σ_i v_i/||v_i|| ||`` over the ``N'`` UAVs
    with speed ``> v_min`` (zero-speed UAVs have no heading and are excluded).  ``Φ = 1`` for
    a perfectly aligned swarm.  Returns ``(...)``; NaN if no UAV moves or a velocity is NaN."""
    v = np.asarray(v, dtype=float)
    speed = np.linalg.norm(v, axis=-1)
    moving = speed > v_min
    unit = np.where(moving[..., None], v / np.where(moving, speed, 1.0)[..., None], 0.0)
    count = moving.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        phi = np.linalg.norm(unit.sum(axis=-2), axis=-1) / count
    return np.where((count > 0) & finite_snapshot(v), phi, np.nan)


def order_parameter_headings(theta: Array) -> Array:
    """Order parameter of unicycle headings ``θ (..., N)``:
    ``Φ = (1/N) ||Σ_i (cos θ_i, sin θ_i)||``.  Returns ``(...)``."""
    theta = np.asarray(theta, dtype=float)
    return np.abs(np.mean(np.exp(1j * theta), axis=-1))


def over_time(fn: Callable[..., Array], x: Array, *args: object, event_ndim: int = 2,
              vectorized: bool = True, **kw: object) -> Array:
    """Map a snapshot metric over the time axis: ``x (..., T, *event)`` -> ``(..., T)``.

    ``event_ndim`` is the number of trailing snapshot axes (2 for ``(N, dim)``, 1 for headings
    ``(N,)``).  The built-in metrics broadcast over leading axes (and bound their memory), so
    ``vectorized=True`` calls ``fn`` once; use ``vectorized=False`` for a user function that
    only takes one snapshot."""
    x = np.asarray(x)
    lead = x.shape[: x.ndim - event_ndim]
    if not lead:
        raise ValueError("x has no time axis")
    if vectorized:
        out = np.asarray(fn(x, *args, **kw), dtype=float)
        if out.shape != lead:
            raise ValueError(f"{getattr(fn, '__name__', fn)} returned {out.shape}, "
                             f"expected {lead}; use vectorized=False")
        return out
    out = np.empty(lead)
    for idx in np.ndindex(*lead):
        out[idx] = float(fn(x[idx], *args, **kw))
    return out
