"""The linearised APF swarm about an equilibrium, Eqs. (11)-(15) (theory.md §3): pair
stiffnesses, the stiffness matrix ``K``, the state matrix ``A`` and input matrix ``B``, and the
checks of the analytic Jacobian.

Everything here is a pure function of positions ``(N, dim)`` (no batch axis).  Tags, as in
``docs/theory.md``: *reconstructed* (an equation of the paper rebuilt by us) and *ours*
(no counterpart in the paper).

The swarm of Eq. (6), ``m p̈_i = F_att,i + Σ_j F_rep,ij + F_d,i - c ṗ_i``, is a damped gradient
system: ``F = -∇U`` with the swarm potential ``U`` of :func:`uavswarm.fields.swarm_potential`.
About an equilibrium ``p*`` (Eq. 9, ``F(p*) = 0``) the perturbation obeys Eq. (13)/(14),

    m δp̈ + c δṗ + K δp = F_d,      K = -∂F/∂p = ∇²U,

with the ``dim × dim`` blocks (Eq. 11 for ``J_ij``)

    K_ii = k_a I - Σ_{j≠i} J_ij,   K_ij = J_ij,
    J_ij = ∂F_rep,ij/∂p_i = (ηf)'(d) n nᵀ + (η f(d)/d) (I - n nᵀ).

``K`` is symmetric.  The *radial* pair stiffness ``-(ηf)'(d)`` is positive, the *transverse* one
``-η f(d)/d`` is negative (:func:`radial_stiffness`, :func:`transverse_stiffness`), so a single
UAV's diagonal block ``K_ii`` (:func:`block_stiffness`) can be indefinite; whether the whole
``K`` is depends on the couplings.  For the segmented schedule ``η`` jumps at the segment edges,
so ``F`` is discontinuous there and the Jacobian is only defined away from them;
:func:`edge_clearance` says how far the pairs are.
"""

from __future__ import annotations

import numpy as np

from uavswarm.fields import (
    PiecewiseAffine,
    khatib_f,
    khatib_f_prime,
    khatib_weight,
    net_force,
    pair_geometry,
    pair_jacobian,
)

Array = np.ndarray


# --------------------------------------------------------------------------------------------
# Pair stiffnesses (Eqs. 11, 15; reconstructed)
# --------------------------------------------------------------------------------------------
def radial_stiffness(d: Array, schedule: PiecewiseAffine) -> Array:
    """Radial pair stiffness, Eq. (15), reconstructed: ``κ(d) = -(ηf)'(d) = -(η f' + η' f)``.

    For a fixed ``η``: ``κ = η (3 - 2d/d_0)/d⁴ > 0`` for ``d < 1.5 d_0`` (46.9 at ``d = 0.5``,
    2.86 at ``d = 1`` for ``η = 1``, ``d_0 = 14.3``).  Zero beyond ``d_0``.  The jumps of a
    segmented ``η`` (delta functions in ``(ηf)'``) are not included."""
    d = np.asarray(d, dtype=float)
    d0 = schedule.d0
    return -(schedule(d) * khatib_f_prime(d, d0) + schedule.derivative(d) * khatib_f(d, d0))


def transverse_stiffness(d: Array, schedule: PiecewiseAffine) -> Array:
    """Transverse pair stiffness, Eq. (11), reconstructed (theory.md §3):
    ``τ(d) = -η(d) f(d)/d``, **negative** for ``d < d_0`` (-15.4 at ``d = 0.5``, -0.93 at
    ``d = 1`` for ``η = 1``, ``d_0 = 14.3``): a pair alone pushes a sideways perturbation further
    sideways."""
    return -khatib_weight(d, schedule)


# --------------------------------------------------------------------------------------------
# Stiffness matrix and state matrix (Eqs. 11-14; reconstructed)
# --------------------------------------------------------------------------------------------
def stiffness_matrix(p: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine) -> Array:
    """Stiffness ``K = -∂F/∂p`` (``dim N × dim N``, UAV-major: rows ``dim·i .. dim·i+dim-1``),
    Eq. (14), reconstructed: ``K_ii = k_a I - Σ_j J_ij``, ``K_ij = J_ij`` with the analytic pair
    Jacobians ``J_ij`` of Eq. (11) (:func:`uavswarm.fields.pair_jacobian`).  Equals the Hessian of
    the swarm potential ``U`` away from the segment edges."""
    p = np.asarray(p, dtype=float)
    n, dim = p.shape
    diff, d = pair_geometry(p)
    jac = pair_jacobian(diff, d, schedule)  # (N, N, dim, dim), zero on the diagonal
    blocks = jac.copy()
    diag = k_a * np.eye(dim) - jac.sum(axis=1)
    blocks[np.arange(n), np.arange(n)] = diag
    return blocks.transpose(0, 2, 1, 3).reshape(n * dim, n * dim)


def linearize(p_star: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine, c: float,
              m: float = 1.0) -> Array:
    """State matrix of the linearised APF swarm, Eqs. (13)-(14), reconstructed:
    ``m δp̈ + c δṗ + K δp = F_d`` written as ``ẋ = A x + B F_d`` with ``x = [δp; δṗ]`` (each
    UAV-major, ``dim N`` long), so

        A = [[0, I], [-K/m, -(c/m) I]],   B = [[0], [I/m]]   (B: :func:`input_matrix`).

    ``A`` is ``2 dim N × 2 dim N`` (``4N × 4N`` in 2-D)."""
    k = stiffness_matrix(p_star, p_o, k_a, schedule)
    nd = k.shape[0]
    eye = np.eye(nd)
    return np.block([[np.zeros((nd, nd)), eye], [-k / m, -(c / m) * eye]])


def quadratic_eigenvalues(k: Array, c: float, m: float = 1.0) -> Array:
    """Eigenvalues of ``m δp̈ + c δṗ + K δp = 0`` formed from ``K`` alone (*ours*): with
    proportional damping every stiffness eigenvalue ``κ`` of the symmetric ``K``
    (``eigvalsh``) gives the pair ``λ = (-c ± √(c² - 4 m κ)) / (2m)``.  An independent check of
    ``eig(A)`` of :func:`linearize` (a symmetric ``dim N`` problem, not the ``2 dim N`` state
    matrix)."""
    kappa = np.linalg.eigvalsh(0.5 * (k + k.T))
    root = np.sqrt((c * c - 4.0 * m * kappa).astype(complex))
    return np.concatenate([(-c + root) / (2 * m), (-c - root) / (2 * m)])


def eigenvalue_mismatch(a: Array, b: Array) -> float:
    """Largest distance from an eigenvalue of either set to the nearest of the other,
    relative to ``max |λ|`` (0 when the two multisets coincide up to round-off)."""
    gap = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))), 1e-300)
    return float(max(gap.min(axis=0).max(), gap.min(axis=1).max()) / scale)


def input_matrix(n_agents: int, dim: int = 2, m: float = 1.0) -> Array:
    """``B`` of :func:`linearize`: the disturbance force ``F_d`` enters the velocity rows."""
    nd = n_agents * dim
    return np.vstack([np.zeros((nd, nd)), np.eye(nd) / m])


def jacobian_fd(p: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine,
                h: float = 1e-6) -> Array:
    """Central finite-difference Jacobian ``∂F/∂p`` of the net force (*ours*, the check of
    Eq. 11): ``dim N × dim N``, UAV-major; equals ``-stiffness_matrix`` up to ``O(h²)`` when no
    pair distance lies within ``h`` of a segment edge or of ``d_0``."""
    p = np.asarray(p, dtype=float)
    n, dim = p.shape
    out = np.empty((n * dim, n * dim))
    for col in range(n * dim):
        dp = np.zeros(n * dim)
        dp[col] = h
        fp = net_force(p + dp.reshape(n, dim), p_o, k_a, schedule).ravel()
        fm = net_force(p - dp.reshape(n, dim), p_o, k_a, schedule).ravel()
        out[:, col] = (fp - fm) / (2.0 * h)
    return out


def edge_clearance(p: Array, schedule: PiecewiseAffine) -> float:
    """Smallest ``|d_ij - e_k|`` over pairs and schedule edges (including ``d_0``) (*ours*): where
    the Jacobian of a piecewise ``η`` is valid to within this distance."""
    _, d = pair_geometry(np.asarray(p, dtype=float))
    iu = np.triu_indices(d.shape[0], k=1)
    pairs = d[iu]
    if pairs.size == 0:
        return float("inf")
    return float(np.min(np.abs(pairs[:, None] - schedule.edges[None, :])))



# --------------------------------------------------------------------------------------------
# Per-UAV blocks (Eq. 14; Proposition 1 argues from them)
# --------------------------------------------------------------------------------------------
def block_stiffness(p_star: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine) -> Array:
    """Per-UAV stiffness ``K_i = k_a I - Σ_j J_ij`` of Eq. (14), reconstructed (neighbours held
    still), ``(N, dim, dim)``.  Proposition 1 (Eqs. 15-16) argues from these blocks; the rigour
    note says they can be indefinite (transverse part ``k_a - Σ_j η f/d``)."""
    k = stiffness_matrix(p_star, p_o, k_a, schedule)
    n, dim = np.asarray(p_star).shape
    blocks = k.reshape(n, dim, n, dim)
    return blocks[np.arange(n), :, np.arange(n), :]


def radial_transverse_blocks(p_star: Array, p_o: Array, k_a: float,
                             schedule: PiecewiseAffine) -> tuple[Array, Array]:
    """``(e_rᵀ K_i e_r, e_tᵀ K_i e_t)`` per UAV (*ours*): its own stiffness along and across its
    radius from ``p_O`` (2-D; a UAV at ``p_O`` gets the eigenvalues of ``K_i``, larger first)."""
    p = np.asarray(p_star, dtype=float)
    kb = block_stiffness(p, p_o, k_a, schedule)
    rel = p - np.asarray(p_o, dtype=float)
    rr = np.linalg.norm(rel, axis=-1)
    er = np.where(rr[:, None] > 1e-9, rel / np.maximum(rr, 1e-300)[:, None], 0.0)
    et = np.stack([-er[:, 1], er[:, 0]], axis=-1)
    kr = np.einsum("ni,nij,nj->n", er, kb, er)
    kt = np.einsum("ni,nij,nj->n", et, kb, et)
    centre = rr <= 1e-9
    if np.any(centre):
        ev = np.linalg.eigvalsh(kb[centre])
        kr[centre], kt[centre] = ev[:, -1], ev[:, 0]
    return kr, kt
