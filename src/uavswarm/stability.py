"""Linear stability of the second-order APF swarm: Proposition 1, Eqs. (7)-(16) (theory.md §3).

Everything here is a pure function of positions ``(N, dim)`` (no batch axis).  Tags, as in
``docs/theory.md``: *reconstructed* (an equation of the paper rebuilt by us) and *ours*
(no counterpart in the paper).

The linearisation about an equilibrium ``p*`` (Eq. 9, ``F(p*) = 0``),

    m δp̈ + c δṗ + K δp = F_d,      K = -∂F/∂p = ∇²U,

is in :mod:`uavswarm.linearization` (pair stiffnesses, ``K``, the state matrix ``A``; its public
names are re-exported here).  This module finds the equilibria and analyses the modes:

* ``U`` is invariant under rotations about ``p_O`` (in 2-D), so ``K`` always has a zero
  eigenvalue along the rigid rotation ``δp_i = Ω (p_i - p_O)`` at an equilibrium; in the state
  matrix this gives the pair ``λ = 0`` and ``λ = -c/m``.  That mode is a symmetry, not an
  oscillation, and :func:`rigid_rotation_mask` (or :func:`modes_without_rotation`) lets the
  analysis leave it out.
* Equilibria of the APF swarm need not be minima of ``U``: a Newton solve of ``F = 0`` can land
  on a saddle.  :func:`settle_equilibrium` therefore minimises ``U`` and then checks the
  Hessian ``K``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from uavswarm.fields import PiecewiseAffine, net_force, pair_geometry, swarm_potential
from uavswarm.linearization import (
    block_stiffness,
    edge_clearance,
    eigenvalue_mismatch,
    input_matrix,
    jacobian_fd,
    linearize,
    quadratic_eigenvalues,
    radial_stiffness,
    radial_transverse_blocks,
    stiffness_matrix,
    transverse_stiffness,
)

Array = np.ndarray

__all__ = [
    "Equilibrium", "Modes", "block_stiffness", "edge_clearance", "eigenvalue_mismatch",
    "expected_kick_amplitude", "input_matrix", "jacobian_fd", "least_damped",
    "linear_amplitudes", "linearize", "modes", "modes_without_rotation", "participation",
    "quadratic_eigenvalues", "radial_stiffness", "radial_transverse_blocks", "rigid_rotation",
    "rigid_rotation_mask", "rotation_free_basis", "settle_equilibrium", "stiffness_matrix",
    "transverse_stiffness",
]


# --------------------------------------------------------------------------------------------
# Equilibrium (Eq. 9)
# --------------------------------------------------------------------------------------------
def rigid_rotation(p: Array, p_o: Array) -> Array:
    """Unit rigid-rotation field about ``p_O`` in 2-D, ``δp_i ∝ (-(y_i - y_O), x_i - x_O)``,
    flattened UAV-major (*ours*).  ``U`` is invariant along it."""
    r = np.asarray(p, dtype=float) - np.asarray(p_o, dtype=float)
    if r.shape[-1] != 2:
        raise ValueError("the rigid rotation mode is implemented for 2-D swarms only")
    v = np.stack([-r[:, 1], r[:, 0]], axis=-1).ravel()
    nrm = np.linalg.norm(v)
    return v / nrm if nrm > 0 else v


@dataclass
class Equilibrium:
    """Result of :func:`settle_equilibrium`.

    ``p``: equilibrium positions ``(N, dim)``; ``residual``: ``max_i |F_i(p)|`` [m/s² at unit
    mass]; ``potential``: ``U(p)``; ``hessian_eigs``: eigenvalues of ``K`` (ascending) on the
    complement of the rigid rotation in 2-D (``2N - 1`` of them); ``min_stiffness``: the
    smallest; ``is_minimum``: all ``> -tol`` (otherwise a saddle); ``n_negative``: how many are
    ``< -tol``."""

    p: Array
    residual: float
    potential: float
    hessian_eigs: Array
    min_stiffness: float
    is_minimum: bool
    n_negative: int
    edge_clearance: float
    info: dict = field(default_factory=dict)


def _hessian_check(p: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine,
                   tol: float) -> tuple[Array, float, bool, int, Array]:
    k = stiffness_matrix(p, p_o, k_a, schedule)
    k = 0.5 * (k + k.T)
    if p.shape[1] == 2:
        # Project out the rigid rotation (an exact symmetry): eigenvalues of K on its complement.
        basis = rotation_free_basis(p, p_o)
        eig, vec = np.linalg.eigh(basis.T @ k @ basis)
        vec = basis @ vec
    else:
        eig, vec = np.linalg.eigh(k)
    n_neg = int(np.sum(eig < -tol))
    return eig, float(eig[0]), n_neg == 0, n_neg, vec[:, 0]


def settle_equilibrium(p0: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine, *,
                       gtol: float = 1e-12, max_iter: int = 20000, newton_steps: int = 20,
                       tol: float = 1e-9, escape_saddles: int = 3,
                       escape_step: float = 0.05) -> Equilibrium:
    """An equilibrium of Eq. (9), ``F_att + Σ_j F_rep = 0``, near ``p0`` (*ours*: the method).

    1. Minimise the swarm potential ``U`` (Eq. 45 swarm-level, :func:`swarm_potential`) with its
       exact gradient ``-F`` (L-BFGS-B); a damped Eq. (6) swarm descends the same ``U``, so this
       finds the states it settles to.
    2. Polish with Newton steps ``δ = K⁺ F`` (pseudo-inverse dropping stiffnesses below
       ``1e-9 max|k|``: ``K`` is singular along the rigid rotation and nearly so along the
       relative rotation of concentric rings), backtracked, kept only while they lower
       ``max |F|``.  Along a near-free direction of stiffness ``k`` the position is only
       determined to ``residual / k``; that is inherent, not a solver failure.
    3. Check the Hessian ``K`` (rotation projected out): a minimum, or a saddle with
       ``n_negative`` unstable directions.  A saddle is left ``escape_saddles`` times at most by
       a push of ``escape_step`` [m per UAV, RMS] along its most negative direction and steps
       1-3 again (``info["saddle_escapes"]``); the last result is returned either way.

    Raises ``ValueError`` if two UAVs coincide."""
    p0 = np.asarray(p0, dtype=float)
    p_o = np.asarray(p_o, dtype=float)
    n, dim = p0.shape
    if n > 1 and np.min(pair_geometry(p0)[1]) <= 0:
        raise ValueError("two UAVs share a position; the repulsion is singular there")

    def fun(x: Array) -> tuple[float, Array]:
        p = x.reshape(n, dim)
        u = float(swarm_potential(p, p_o, k_a, schedule))
        g = -net_force(p, p_o, k_a, schedule).ravel()
        return u, g

    start = p0
    escapes = 0
    while True:
        res = minimize(fun, start.ravel(), jac=True, method="L-BFGS-B",
                       options={"gtol": gtol, "ftol": 1e-15, "maxiter": max_iter, "maxcor": 30})
        p, resid, newton_used = _newton_polish(res.x.reshape(n, dim), p_o, k_a, schedule,
                                               newton_steps)
        eig, kmin, is_min, n_neg, vneg = _hessian_check(p, p_o, k_a, schedule, tol)
        if is_min or escapes >= escape_saddles:
            break
        escapes += 1
        start = p + escape_step * np.sqrt(n) * vneg.reshape(n, dim)
    return Equilibrium(p=p, residual=resid, potential=float(swarm_potential(p, p_o, k_a,
                                                                             schedule)),
                       hessian_eigs=eig, min_stiffness=kmin, is_minimum=is_min,
                       n_negative=n_neg, edge_clearance=edge_clearance(p, schedule),
                       info={"optimizer": str(res.message), "nit": int(res.nit),
                             "newton_steps": newton_used, "saddle_escapes": escapes})


def _newton_polish(p: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine,
                   newton_steps: int) -> tuple[Array, float, int]:
    n, dim = p.shape
    resid = float(np.max(np.linalg.norm(net_force(p, p_o, k_a, schedule), axis=-1)))
    newton_used = 0
    for _ in range(newton_steps):
        if resid < 1e-15:
            break
        f = net_force(p, p_o, k_a, schedule).ravel()
        k = stiffness_matrix(p, p_o, k_a, schedule)
        w, v = np.linalg.eigh(0.5 * (k + k.T))
        keep = np.abs(w) > 1e-9 * np.max(np.abs(w))
        step = v[:, keep] @ ((v[:, keep].T @ f) / w[keep])
        accepted = False
        for _ in range(12):  # backtracking: keep a step only if it lowers max |F|
            p_new = p + step.reshape(n, dim)
            r_new = float(np.max(np.linalg.norm(net_force(p_new, p_o, k_a, schedule),
                                                axis=-1)))
            if r_new < resid:
                accepted = True
                break
            step = 0.5 * step
        if not accepted:
            break
        p, resid = p_new, r_new
        newton_used += 1
    return p, resid, newton_used


# --------------------------------------------------------------------------------------------
# Modes (python-control conventions) and participation (ours)
# --------------------------------------------------------------------------------------------
@dataclass
class Modes:
    """Eigen-structure of a state matrix, in the order of ``np.linalg.eig``.

    ``eigenvalues`` ``λ``; ``wn = |λ|`` (natural frequency, rad/s); ``zeta = -Re λ / |λ|`` (damping
    ratio, NaN where ``λ = 0`` exactly), as ``control.damp``; ``eigvecs``: columns, unit norm."""

    eigenvalues: Array
    wn: Array
    zeta: Array
    eigvecs: Array

    @property
    def decay_rate(self) -> Array:
        """``-Re λ``: the envelope decays as ``exp(-(-Re λ) t)``; negative for unstable modes."""
        return -self.eigenvalues.real


def modes(a: Array) -> Modes:
    """Eigenvalues, natural frequencies ``ω_n = |λ|``, damping ratios ``ζ = -Re λ/|λ|`` and
    eigenvectors of ``A`` (*ours*; the conventions of python-control's ``damp``).  For the
    under-damped pair of a stiffness eigenvalue ``k`` (``4 m k > c²``): ``ω_n = √(k/m)``,
    ``ζ = c/(2√(k m))``; a real pole has ``ζ = ±1``."""
    lam, vec = np.linalg.eig(np.asarray(a, dtype=float))
    wn = np.abs(lam)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = -lam.real / wn
    return Modes(eigenvalues=lam, wn=wn, zeta=zeta, eigvecs=vec)


def rigid_rotation_mask(md: Modes, p_star: Array, p_o: Array, tol: float = 1e-6) -> Array:
    """Modes that are the rigid rotation about ``p_O`` (2-D): position part of the eigenvector
    parallel to the rotation field to within ``tol`` (the ``λ = 0`` and ``λ = -c/m`` pair)."""
    r = rigid_rotation(p_star, p_o)
    nd = r.size
    pos = md.eigvecs[:nd, :]
    nrm = np.linalg.norm(pos, axis=0)
    cosang = np.abs(r @ pos) / np.where(nrm > 0, nrm, 1.0)
    return (nrm > 0) & (cosang > 1.0 - tol)


def least_damped(md: Modes, n_modes: int, *, by: str = "zeta", exclude: Array | None = None,
                 unstable_first: bool = True) -> Array:
    """Indices of the ``n_modes`` least-damped modes (*ours*).

    ``by="zeta"``: smallest damping ratio (the most oscillatory: for Eq. 13 the *stiffest*
    under-damped modes, ``ζ = c/(2√k)``); ``by="decay"``: smallest decay rate ``-Re λ`` (the
    slowest to die out: the *softest* modes).  Unstable modes (``Re λ > 1e-9``) come first when
    ``unstable_first``.  ``exclude``: boolean mask of modes to skip (e.g. the rigid rotation).
    Conjugate pairs count as two modes."""
    lam = md.eigenvalues
    if by == "zeta":
        key = np.where(np.isfinite(md.zeta), md.zeta, np.inf)
    elif by == "decay":
        key = -lam.real
    else:
        raise ValueError(f"by must be 'zeta' or 'decay', not {by!r}")
    key = np.asarray(key, dtype=float).copy()
    if unstable_first:
        key = np.where(lam.real > 1e-9, -np.inf, key)
    if exclude is not None:
        key = np.where(exclude, np.nan, key)
    order = [i for i in np.argsort(key, kind="stable") if not np.isnan(key[i])]
    return np.asarray(order[:n_modes], dtype=int)


def participation(eigvecs: Array, which: Array, dim: int = 2) -> Array:
    """Each UAV's share of the energy of the modes ``which`` (*ours*), ``(N,)``, summing to 1.

    For an eigenvector ``x = [φ; λφ]`` of ``A`` the UAV's kinetic energy ``½ m |λ φ_i|²`` and its
    displacement ``|φ_i|²`` are in the same proportion, so the share of UAV ``i`` in one mode is
    ``|φ_i|² / Σ_j |φ_j|²`` (position part, ``dim`` components each).  Shares are averaged over
    the selected modes (each mode weighted equally)."""
    v = np.asarray(eigvecs)
    which = np.atleast_1d(np.asarray(which, dtype=int))
    nd = v.shape[0] // 2
    n = nd // dim
    pos = v[:nd, which].reshape(n, dim, which.size)
    e = np.sum(np.abs(pos) ** 2, axis=1)  # (N, n_modes)
    tot = e.sum(axis=0)
    e = e / np.where(tot > 0, tot, 1.0)
    return e.mean(axis=1)


# --------------------------------------------------------------------------------------------
# Rotation-free analysis and linear amplitude predictions (ours)
# --------------------------------------------------------------------------------------------
def rotation_free_basis(p_star: Array, p_o: Array) -> Array:
    """Orthonormal basis ``Q`` (``2N × (2N-1)``) of the complement of the rigid rotation about
    ``p_O`` (2-D) (*ours*).  At an equilibrium ``K r = 0`` and ``K`` is symmetric, so the
    complement is ``K``-invariant and ``QᵀKQ`` holds every mode but the rotation."""
    r = rigid_rotation(p_star, p_o)
    q, _ = np.linalg.qr(np.column_stack([r, np.eye(r.size)]))
    return q[:, 1:]


def modes_without_rotation(p_star: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine,
                           c: float, m: float = 1.0) -> Modes:
    """Modes of Eq. (13) with the rigid rotation about ``p_O`` removed exactly (*ours*).

    ``A_red = [[0, I], [-QᵀKQ/m, -(c/m) I]]`` on the rotation-free subspace
    (:func:`rotation_free_basis`); its eigenvalues are those of :func:`linearize`'s ``A`` less the
    pair ``{0, -c/m}`` of the rotation.  Eigenvectors are lifted back to the full coordinates
    ``[δp; δṗ]`` (``4N`` rows, 2-D), so :func:`participation` applies unchanged.  Use this rather
    than :func:`rigid_rotation_mask` when the swarm has other near-free directions (e.g. the
    relative rotation of concentric rings), which mix with the rotation in a plain ``eig``."""
    q = rotation_free_basis(p_star, p_o)
    k = stiffness_matrix(p_star, p_o, k_a, schedule)
    kr = q.T @ (0.5 * (k + k.T)) @ q
    nr = kr.shape[0]
    eye = np.eye(nr)
    a_red = np.block([[np.zeros((nr, nr)), eye], [-kr / m, -(c / m) * eye]])
    md = modes(a_red)
    lift = np.block([[q, np.zeros_like(q)], [np.zeros_like(q), q]])
    vec = lift @ md.eigvecs
    vec = vec / np.linalg.norm(vec, axis=0, keepdims=True)
    return Modes(eigenvalues=md.eigenvalues, wn=md.wn, zeta=md.zeta, eigvecs=vec)


def linear_amplitudes(p_star: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine,
                      c: float, m: float = 1.0) -> dict[str, Array]:
    """Per-UAV amplitude predictions of the linear model, rigid rotation removed (*ours*).

    * ``quasi_static``: Eq. (15) for an i.i.d. unit force on every UAV and axis,
      ``δp = K⁻¹ F_d`` so ``E|δp_i|² = tr (K⁻²)_ii`` → returns ``√·``;
    * ``kick``: i.i.d. unit velocity kicks, ``∫_0^∞ |δp_i|² dt = (m²/(2c)) tr (K⁻¹)_ii``
      (each mode of stiffness ``k`` contributes ``m²/(2ck)``) → returns ``√·``; for a noise force
      of unit intensity the stationary ``E|δp_i|² = tr (K⁻¹)_ii/(2c)`` has the same shape.

    Both weight the softest modes most (``1/k²``, ``1/k``)."""
    p = np.asarray(p_star, dtype=float)
    n, dim = p.shape
    q = rotation_free_basis(p, p_o)
    k = stiffness_matrix(p, p_o, k_a, schedule)
    w, v = np.linalg.eigh(q.T @ (0.5 * (k + k.T)) @ q)
    if np.any(w <= 0):
        raise ValueError("K is not positive definite off the rotation: the equilibrium is a "
                         "saddle (or degenerate), no finite linear amplitude")
    phi = (q @ v).reshape(n, dim, -1)  # mode shapes
    e = np.sum(phi**2, axis=1)  # (N, modes)
    return {"quasi_static": np.sqrt(e @ (1.0 / w**2)),
            "kick": np.sqrt(e @ (m**2 / (2.0 * c * w)))}


def expected_kick_amplitude(p_star: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine,
                            c: float, t: Array, kick: str = "velocity",
                            m: float = 1.0) -> Array:
    """Expected RMS displacement of each UAV over the sample times ``t`` after an i.i.d. kick of
    unit standard deviation per UAV and axis, in the linear model, rigid rotation removed
    (*ours*): ``√(mean_t E|δp_i(t)|²)``, ``(N,)``.

    In the eigenbasis ``φ_k`` of ``QᵀKQ`` (orthonormal, so the modal kicks are i.i.d. too) each
    mode obeys ``m q̈ + c q̇ + k q = 0`` from ``(q, q̇) = (0, 1)`` (``kick="velocity"``) or
    ``(1, 0)`` (``"position"``), and ``E|δp_i(t)|² = Σ_k |φ_ik|² q_k(t)²``.  ``t``: uniform grid."""
    from scipy.linalg import expm

    p = np.asarray(p_star, dtype=float)
    t = np.asarray(t, dtype=float)
    n, dim = p.shape
    q = rotation_free_basis(p, p_o)
    k = stiffness_matrix(p, p_o, k_a, schedule)
    w, v = np.linalg.eigh(q.T @ (0.5 * (k + k.T)) @ q)
    e = np.sum((q @ v).reshape(n, dim, -1) ** 2, axis=1)  # (N, modes)
    z0 = np.array([0.0, 1.0]) if kick == "velocity" else np.array([1.0, 0.0])
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    msq = np.empty(w.size)
    for j, kj in enumerate(w):
        mat = np.array([[0.0, 1.0], [-kj / m, -c / m]])
        z = expm(mat * t[0]) @ z0
        step = expm(mat * dt)
        acc = 0.0
        for _ in range(t.size):
            acc += z[0] ** 2
            z = step @ z
        msq[j] = acc / t.size
    return np.sqrt(e @ msq)
