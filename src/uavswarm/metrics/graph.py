"""Metrics of the r-disk proximity graph of a snapshot: deviation energy, algebraic
connectivity ``λ2`` and normalised connectivity (Olfati-Saber 2006; theory.md §11).

The graph of a snapshot ``(N, dim)`` has an edge ``i ~ j`` when ``d_ij < r``; small graphs are
built from all pairs, large ones (``N >`` :data:`DENSE_GRAPH_MAX_N`) with a ``cKDTree`` and
sparse linear algebra.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.sparse import linalg as sparse_linalg
from scipy.spatial import cKDTree

import uavswarm.metrics.distances as dist
from uavswarm.metrics.distances import batch_chunk, dense_distances
from uavswarm.metrics.series import finite_snapshot, flatten_batch

Array = np.ndarray

DENSE_GRAPH_MAX_N = 2000
"""Above this ``N``, r-disk graphs are built with a ``cKDTree`` and λ2 uses sparse ``eigsh``."""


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
    x, batch = flatten_batch(p)
    nb, n, dim = x.shape
    out = np.zeros(nb)
    if n >= 2:
        if n <= dist.DENSE_PAIRS_MAX_N:
            step = batch_chunk(n * n * dim)
            off = ~np.eye(n, dtype=bool)
            for a in range(0, nb, step):
                d = dense_distances(x[a:a + step])
                m = (d < r) & off
                dev = np.where(m, (d - d_ref) ** 2, 0.0).sum(axis=(-1, -2))
                out[a:a + step] = dev / (0.5 * m.sum(axis=(-1, -2)) + 1.0)
        else:
            for b in range(nb):
                if np.all(np.isfinite(x[b])):
                    _, _, d = _disk_edges(x[b], r)
                    out[b] = 2.0 * np.sum((d - d_ref) ** 2) / (d.size + 1.0)
    out[~finite_snapshot(x)] = np.nan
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
    step = batch_chunk(n * n * max(dim, 2))
    off = ~np.eye(n, dtype=bool)
    idx = np.arange(n)
    for a in range(0, nb, step):
        adj = ((dense_distances(x[a:a + step]) < r) & off).astype(float)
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
    x, batch = flatten_batch(p)
    nb, n, _ = x.shape
    out = np.full(nb, np.nan)
    if method == "auto":
        method = "dense" if n <= DENSE_GRAPH_MAX_N else "sparse"
    if method not in ("dense", "sparse"):
        raise ValueError(f"unknown method {method!r}; use 'auto', 'dense' or 'sparse'")
    if n < 2:
        return out.reshape(batch)
    fin = finite_snapshot(x)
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
    x, batch = flatten_batch(p)
    nb, n, _ = x.shape
    out = np.full(nb, np.nan)
    if n < 2:
        return out.reshape(batch)
    fin = finite_snapshot(x)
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
