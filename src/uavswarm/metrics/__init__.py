"""Metrics of a recorded run (theory.md §11): pure array functions, no I/O, no state.

Conventions (all *ours* unless tagged otherwise):

* time ``t`` is ``(T,)`` seconds; positions, velocities, sliding variables and commands are
  ``(..., T, N, dim)`` with any leading batch dimensions; a *snapshot* is ``(..., N, dim)``.
* Windows are given by ``t_start``: the samples with ``t >= t_start`` are used.
* NaN marks a sample that does not belong to the stage being measured (the mission writes NaN
  for the other stage).  Snapshot metrics return NaN for a snapshot holding any non-finite
  value.  Windowed and convergence metrics use only the *valid* samples, i.e. the time samples
  whose whole ``(N, dim)`` snapshot is finite (per batch member); a batch member with too few
  valid samples gets NaN.

Snapshot metrics (``(..., N, dim) -> (...)``) are registered in :data:`metric_functions`;
:func:`over_time` maps any of them over the time axis.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.sparse import linalg as sparse_linalg
from scipy.spatial import cKDTree

from uavswarm.metrics.series import (
    _finite_snapshot,
    _flat,
    detrended_rms,
    direction_reversal_rate,
    hf_power,
    net_displacement,
    position_peak_to_peak,
    position_rms,
    quasi_sliding_band,
    reaching_time,
    safety_violations,
    settling_time,
    time_to_cluster,
    total_variation_rate,
    velocity_rms,
    zero_crossing_rate,
)
from uavswarm.registry import Registry

Array = np.ndarray

@dataclass(frozen=True)
class Metric:
    """A registered snapshot metric: ``fn(snapshot, **kw) -> (...)`` of the positions
    (``of = "p"``) or velocities (``of = "v"``) ``(..., N, dim)``.  With ``summary = "key"``,
    :func:`uavswarm.sim.summary.summarize` writes ``key`` = ``fn`` of each member's final snapshot
    (the built-ins are summarised by their own windowed entries and leave it ``None``)."""

    name: str
    fn: Callable[..., Array]
    of: str = "p"
    summary: str | None = None

    def __post_init__(self) -> None:
        if self.of not in ("p", "v"):
            raise ValueError(f"metric {self.name!r}: of = {self.of!r}, allowed 'p' or 'v'")

    def __call__(self, *args: Any, **kw: Any) -> Array:
        return self.fn(*args, **kw)


metric_functions: Registry[Metric] = Registry("metric", make=Metric)
"""Snapshot metrics by name: ``@metric_functions.register(name, of="p", summary=None)``."""

_BLOCK_ELEMENTS = 4_000_000
"""Target size (number of float64 values) of one temporary block in the chunked kernels."""

DENSE_PAIRS_MAX_N = 512
"""Above this ``N``, nearest-neighbour queries use a ``cKDTree`` instead of all pairs."""

DENSE_GRAPH_MAX_N = 2000
"""Above this ``N``, r-disk graphs are built with a ``cKDTree`` and λ2 uses sparse ``eigsh``."""

NUMBA_MIN_N = 2048
"""Above this ``N``, :func:`pair_distance_sum` (``backend="auto"``) uses the numba kernel."""


# --------------------------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------------------------
def _batch_chunk(per_item: int) -> int:
    """How many batch members fit in one temporary block of ``per_item`` values each."""
    return max(1, _BLOCK_ELEMENTS // max(per_item, 1))


def _pair_dist(a: Array, b: Array) -> Array:
    """Distances between ``a (..., M, dim)`` and ``b (..., K, dim)``: ``(..., M, K)``."""
    diff = a[..., :, None, :] - b[..., None, :, :]
    return np.sqrt(np.einsum("...k,...k->...", diff, diff))


def _dense_dist(p: Array) -> Array:
    """All pair distances of ``(B, N, dim)``, ``(B, N, N)`` (the diagonal is 0)."""
    return _pair_dist(p, p)



# --------------------------------------------------------------------------------------------
# Compactness: Σ d_ij, C and C̄ (Eqs. 56-58, reconstructed [R-high]; C̄ is ours)
# --------------------------------------------------------------------------------------------
def _pds_numpy(p: Array, chunk: int | None) -> Array:
    """Chunked ``Σ_{i<j} d_ij`` of ``(B, N, dim)``: rows ``[a, a+c)`` against columns ``j ≥ a``,
    a slice of the batch at a time; memory ``O(c · N)`` per batch member."""
    nb, n, dim = p.shape
    if chunk is None:
        chunk = max(1, min(n, _BLOCK_ELEMENTS // (n * dim)))
    bstep = _batch_chunk(chunk * n * dim)
    total = np.zeros(nb)
    for a in range(0, n, chunk):
        b = min(a + chunk, n)
        c = b - a
        upper = np.triu(np.ones((c, c)), 1)
        for k in range(0, nb, bstep):
            d = _pair_dist(p[k:k + bstep, a:b], p[k:k + bstep, a:])  # (b, c, N-a): j = a + col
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
    x, batch = _flat(p)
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
        out = np.where(_finite_snapshot(x), 0.0, np.nan)
    elif backend == "numpy":
        out = _pds_numpy(x, chunk)
    elif backend == "numba":
        from uavswarm.kernels.allpairs import pair_distance_sums

        out = pair_distance_sums(np.ascontiguousarray(x))
    else:
        raise ValueError(f"unknown backend {backend!r}; use 'auto', 'numpy' or 'numba'")
    return out.reshape(batch)


def clustering_metric(p: Array, **kw: object) -> Array:
    """The paper's clustering metric, Eqs. (56-58), reconstructed: ``C = 1 / Σ_{i<j} d_ij``.

    Scales with ``N⁻²``; compare across ``N`` with :func:`clustering_metric_mean`.  Returns
    ``(...)``; NaN for ``N < 2``, ``inf`` if all UAVs coincide.  ``kw`` go to
    :func:`pair_distance_sum`."""
    return clustering_metrics(p, **kw)[0]


def clustering_metric_mean(p: Array, **kw: object) -> Array:
    """Normalised clustering metric (ours, theory.md §7):
    ``C̄ = (N(N-1)/2) / Σ_{i<j} d_ij = 1 / mean_{i<j} d_ij``.  Returns ``(...)``."""
    return clustering_metrics(p, **kw)[1]


def clustering_metrics(p: Array, **kw: object) -> tuple[Array, Array]:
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
    x, batch = _flat(p)
    nb, n, dim = x.shape
    out = np.full((nb, n), np.inf)
    if n >= 2:
        if n <= DENSE_PAIRS_MAX_N:
            step = _batch_chunk(n * n * dim)
            eye = np.eye(n, dtype=bool)
            for a in range(0, nb, step):
                d = _dense_dist(x[a:a + step])
                d[:, eye] = np.inf
                out[a:a + step] = d.min(axis=-1)
        else:
            for b in range(nb):
                if np.all(np.isfinite(x[b])):
                    out[b] = cKDTree(x[b]).query(x[b], k=2)[0][:, 1]
    out[~_finite_snapshot(x)] = np.nan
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
# r-disk proximity graph: deviation energy, λ2, rank (Olfati-Saber 2006; theory.md §11)
# --------------------------------------------------------------------------------------------
def _disk_edges(q: Array, r: float) -> tuple[Array, Array, Array]:
    """Undirected edges ``i < j`` with ``d_ij < r`` of one finite snapshot ``(N, dim)``:
    ``(i, j, d_ij)``."""
    n = q.shape[0]
    if n <= DENSE_GRAPH_MAX_N:
        i, j = np.triu_indices(n, 1)
        d = np.linalg.norm(q[i] - q[j], axis=-1)
    else:
        ij = cKDTree(q).query_pairs(r, output_type="ndarray")
        i, j = ij[:, 0], ij[:, 1]
        d = np.linalg.norm(q[i] - q[j], axis=-1)
    m = d < r
    return i[m], j[m], d[m]


def deviation_energy(p: Array, d_ref: float, r: float) -> Array:
    """Olfati-Saber deviation energy over the r-disk graph (theory.md §11):

    ``E(q) = 1/(|E(q)|+1) Σ_i Σ_{j∈N_i} (||q_j - q_i|| - d)²``,  ``N_i = {j ≠ i : d_ij < r}``,

    with ``|E(q)|`` the number of undirected edges (so every edge enters the double sum twice,
    as in the source).  ``d = d_ref``; the relative form is ``E / d_ref²``.  Returns ``(...)``
    (``0`` for an empty graph; NaN for a snapshot holding NaN)."""
    x, batch = _flat(p)
    nb, n, dim = x.shape
    out = np.zeros(nb)
    if n >= 2:
        if n <= DENSE_PAIRS_MAX_N:
            step = _batch_chunk(n * n * dim)
            off = ~np.eye(n, dtype=bool)
            for a in range(0, nb, step):
                d = _dense_dist(x[a:a + step])
                m = (d < r) & off
                dev = np.where(m, (d - d_ref) ** 2, 0.0).sum(axis=(-1, -2))
                out[a:a + step] = dev / (0.5 * m.sum(axis=(-1, -2)) + 1.0)
        else:
            for b in range(nb):
                if np.all(np.isfinite(x[b])):
                    _, _, d = _disk_edges(x[b], r)
                    out[b] = 2.0 * np.sum((d - d_ref) ** 2) / (d.size + 1.0)
    out[~_finite_snapshot(x)] = np.nan
    return out.reshape(batch)


def _laplacian_sparse(q: Array, r: float) -> sparse.csr_matrix:
    n = q.shape[0]
    i, j, _ = _disk_edges(q, r)
    a = sparse.coo_matrix((np.ones(2 * i.size), (np.r_[i, j], np.r_[j, i])), shape=(n, n))
    return csgraph.laplacian(a.tocsr())


def _lambda2_sparse(lap: sparse.csc_matrix) -> float:
    """λ2 of a connected graph's sparse Laplacian: shift-invert Lanczos about ``σ < 0``, with a
    symmetric-ordering LU of ``L - σI`` (positive definite; far less fill-in than COLAMD)."""
    n = lap.shape[0]
    sigma = -1e-6 * max(1.0, float(lap.diagonal().max()))
    lu = sparse_linalg.splu((lap - sigma * sparse.identity(n, format="csc")).tocsc(),
                            permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                            options={"SymmetricMode": True})
    op = sparse_linalg.LinearOperator((n, n), matvec=lu.solve, dtype=float)
    vals = sparse_linalg.eigsh(lap, k=2, sigma=sigma, which="LM", OPinv=op,
                               return_eigenvectors=False)
    return float(np.sort(vals)[1])


def _dense_laplacian_spectrum(x: Array, r: float) -> tuple[Array, Array]:
    """Eigenvalues ``(B, N)`` (ascending) of the r-disk Laplacians of ``x (B, N, dim)`` and the
    zero tolerance ``(B,)``.

    ``eigvalsh`` is backward stable: an eigenvalue is off by ``≲ c N ε ||L||`` with
    ``||L|| ≤ 2 d_max``.  The tolerance ``10 N ε · 2 d_max`` separates round-off from a true
    non-zero eigenvalue, which is at least ``4/(N · diam) ≥ 4/N²`` (Mohar 1991), for
    ``N`` up to about 5000."""
    nb, n, dim = x.shape
    eig = np.empty((nb, n))
    tol = np.empty(nb)
    step = _batch_chunk(n * n * max(dim, 2))
    off = ~np.eye(n, dtype=bool)
    idx = np.arange(n)
    for a in range(0, nb, step):
        adj = ((_dense_dist(x[a:a + step]) < r) & off).astype(float)
        deg = adj.sum(axis=-1)
        lap = -adj
        lap[:, idx, idx] = deg
        eig[a:a + step] = np.linalg.eigvalsh(lap)
        tol[a:a + step] = 20.0 * n * np.finfo(float).eps * np.maximum(deg.max(axis=-1), 1.0)
    return eig, tol


def algebraic_connectivity(p: Array, r: float, method: str = "auto") -> Array:
    """Algebraic connectivity ``λ2(L(G))`` of the unweighted r-disk graph
    (edges ``d_ij < r``, ``L = D - A``; theory.md §11): ``> 0`` iff the graph is connected.

    ``method="dense"`` uses ``eigvalsh`` (default for ``N ≤ 2000``) and sets the round-off of a
    disconnected graph's second zero eigenvalue to exactly 0; ``"sparse"`` counts the connected
    components (``λ2 = 0`` if more than one) and otherwise uses shift-invert ``eigsh`` about a
    small negative shift (N = 100 000 with ~30 neighbours each: about 10 s).
    Returns ``(...)``; NaN for ``N < 2`` or a snapshot with NaN."""
    x, batch = _flat(p)
    nb, n, _ = x.shape
    out = np.full(nb, np.nan)
    if method == "auto":
        method = "dense" if n <= DENSE_GRAPH_MAX_N else "sparse"
    if method not in ("dense", "sparse"):
        raise ValueError(f"unknown method {method!r}; use 'auto', 'dense' or 'sparse'")
    if n < 2:
        return out.reshape(batch)
    fin = _finite_snapshot(x)
    if method == "dense" or n < 3:
        eig, tol = _dense_laplacian_spectrum(x, r)
        out = np.where(eig[:, 1] > tol, eig[:, 1], 0.0)
    else:
        for b in range(nb):
            if not fin[b]:
                continue
            lap = _laplacian_sparse(x[b], r)
            ncomp = csgraph.connected_components(lap, directed=False, return_labels=False)
            out[b] = 0.0 if ncomp > 1 else _lambda2_sparse(lap.tocsc())
    out[~fin] = np.nan
    return out.reshape(batch)


def normalised_connectivity(p: Array, r: float) -> Array:
    """Olfati-Saber's normalised connectivity ``rank L / (N-1) = (N - #components) / (N-1)``
    of the r-disk graph (``1`` iff connected): the number of non-zero Laplacian eigenvalues for
    ``N ≤ 2000``, connected components of the sparse graph above.  Returns ``(...)``; NaN for
    ``N < 2`` or a snapshot with NaN."""
    x, batch = _flat(p)
    nb, n, _ = x.shape
    out = np.full(nb, np.nan)
    if n < 2:
        return out.reshape(batch)
    fin = _finite_snapshot(x)
    if n <= DENSE_GRAPH_MAX_N:
        eig, tol = _dense_laplacian_spectrum(x, r)
        out = np.sum(eig > tol[:, None], axis=-1) / (n - 1)
    else:
        for b in range(nb):
            if fin[b]:
                ncomp = csgraph.connected_components(_laplacian_sparse(x[b], r),
                                                     directed=False, return_labels=False)
                out[b] = (n - ncomp) / (n - 1)
    out = np.where(fin, out, np.nan)
    return out.reshape(batch)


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
    return np.where((count > 0) & _finite_snapshot(v), phi, np.nan)


def order_parameter_headings(theta: Array) -> Array:
    """Order parameter of unicycle headings ``θ (..., N)``:
    ``Φ = (1/N) ||Σ_i (cos θ_i, sin θ_i)||``.  Returns ``(...)``."""
    theta = np.asarray(theta, dtype=float)
    return np.abs(np.mean(np.exp(1j * theta), axis=-1))


for _fn in (pair_distance_sum, clustering_metric, clustering_metric_mean, min_pairwise_distance,
            mean_nearest_neighbour_distance, cohesion_radius, velocity_mismatch,
            deviation_energy, algebraic_connectivity, normalised_connectivity, order_parameter,
            order_parameter_headings):
    metric_functions.register(_fn.__name__, _fn)
del _fn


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


__all__ = [
    "Metric",
    "algebraic_connectivity",
    "clustering_metric",
    "clustering_metric_mean",
    "cohesion_radius",
    "detrended_rms",
    "deviation_energy",
    "direction_reversal_rate",
    "hf_power",
    "mean_nearest_neighbour_distance",
    "metric_functions",
    "min_pairwise_distance",
    "nearest_neighbour_distance",
    "net_displacement",
    "normalised_connectivity",
    "order_parameter",
    "order_parameter_headings",
    "over_time",
    "pair_distance_sum",
    "position_peak_to_peak",
    "position_rms",
    "quasi_sliding_band",
    "reaching_time",
    "safety_violations",
    "settling_time",
    "time_to_cluster",
    "total_variation_rate",
    "velocity_mismatch",
    "velocity_rms",
    "zero_crossing_rate",
]
