"""NumPy + SciPy ``cKDTree`` reference of the clustering-stage computation (issue 6), written
independently of :mod:`uavswarm` so the benchmark compares two implementations of the same math:

* repulsion ``Σ_{j: d_ij ≤ d_0} η(d_ij) f(d_ij) n_ij``, ``f = (1/d - 1/d_0)/d²``, with the
  piecewise-affine schedule table ``(edges, a, b)``; pairs from ``cKDTree.query_pairs``;
* the form-P velocity law and the angle law with ``θ̇_r`` from the previous sample, dead-band and
  input limits (docs/theory.md §6);
* 4 classical RK4 substeps of the unicycle with the command held;
* the minimum pairwise distance from ``cKDTree.query(k=2)``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def repulsion(p: np.ndarray, edges: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Net repulsion of one swarm ``p (N, 2)``."""
    d0 = float(edges[-1])
    pairs = cKDTree(p).query_pairs(d0, output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    diff = p[i] - p[j]
    d = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    keep = d <= d0
    i, j, diff, d = i[keep], j[keep], diff[keep], d[keep]
    k = np.searchsorted(edges, d, side="left")
    eta = a[k] + b[k] * d
    w = eta * (1.0 / d - 1.0 / d0) / d**3
    fij = w[:, None] * diff
    n = p.shape[0]
    out = np.empty_like(p)
    for ax in range(p.shape[1]):
        out[:, ax] = np.bincount(i, fij[:, ax], n) - np.bincount(j, fij[:, ax], n)
    return out


def n_pairs(p: np.ndarray, d0: float) -> int:
    """Unordered pairs within ``d_0``."""
    return int(cKDTree(p).count_neighbors(cKDTree(p), d0) - p.shape[0]) // 2


def min_distance(p: np.ndarray) -> float:
    d, _ = cKDTree(p).query(p, k=2)
    return float(d[:, 1].min())


def wrap(x: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - x, 2 * np.pi)


def cluster_step(x: np.ndarray, state: dict, edges, a, b, *, p_o=(0.0, 0.0), k_a=0.01, k=5.0,
                 k_omega=2.0, v_max=5.0, omega_max=np.pi / 2, deadband=1e-3, tc=0.05,
                 n_sub=4) -> tuple[np.ndarray, dict, float]:
    """One clustering-stage control step of one swarm ``x (N, 3) = [x, y, θ]``: controller,
    ``n_sub`` RK4 substeps, min-distance check; returns ``(x_next, state, min_distance)``."""
    p, th = x[:, :2], x[:, 2]
    f = k_a * (np.asarray(p_o) - p) + repulsion(p, edges, a, b)
    fn = np.hypot(f[:, 0], f[:, 1])
    active = fn >= deadband
    thr = np.arctan2(f[:, 1], f[:, 0])
    alpha = wrap(thr - th)
    v = k * (f[:, 0] * np.cos(th) + f[:, 1] * np.sin(th))
    thd = np.where(state["valid"], wrap(thr - state["theta_r"]) / tc, 0.0)
    w = np.where(active, k_omega * alpha + thd, 0.0)
    v = np.clip(v, -v_max, v_max)
    w = np.clip(w, -omega_max, omega_max)
    dmin = min_distance(p)
    h = tc / n_sub

    def rhs(y: np.ndarray) -> np.ndarray:
        return np.stack([v * np.cos(y[:, 2]), v * np.sin(y[:, 2]), w], axis=-1)

    for _ in range(n_sub):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * h * k1)
        k3 = rhs(x + 0.5 * h * k2)
        k4 = rhs(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x, {"theta_r": thr, "valid": active}, dmin
