"""Artificial potential field of the seed paper (theory.md §2, Eqs. 1-6 and 44).

Every function is element-wise / batched: positions are ``(..., N, dim)`` with any leading batch
dimensions.  Tags: *paper (prose)*, *reconstructed*, *ours*, as in ``docs/theory.md``.

Repulsion coefficient schedules ``η(d)`` are represented as a :class:`PiecewiseAffine` table,
``η(d) = a_k + b_k d`` on ``(e_{k-1}, e_k]`` and ``0`` beyond the last edge ``e_m = d_0``.  Fixed,
segmented (piecewise constant) and continuous (linear) schedules are all of this form, which gives
one fast kernel and an exact potential ``ψ_η`` for every schedule.  Users add a schedule by
registering a builder in :data:`schedules` that returns a :class:`PiecewiseAffine`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from uavswarm.registry import Registry

Array = np.ndarray


# --------------------------------------------------------------------------------------------
# Attraction (Eqs. 2-3, reconstructed [R-high])
# --------------------------------------------------------------------------------------------
def attraction_potential(p: Array, p_o: Array, k_a: float) -> Array:
    """Attractive potential, Eq. (2), reconstructed: ``U_att,i = ½ k_a ||p_i - p_O||²``.

    Returns ``(..., N)``."""
    return 0.5 * k_a * np.sum((p - p_o) ** 2, axis=-1)


def attraction(p: Array, p_o: Array, k_a: float) -> Array:
    """Attractive force, Eq. (3), reconstructed: ``F_att,i = k_a (p_O - p_i)``."""
    return k_a * (p_o - p)


# --------------------------------------------------------------------------------------------
# Khatib repulsion (Eqs. 4-5, reconstructed [R-high])
# --------------------------------------------------------------------------------------------
def khatib_f(d: Array, d0: float) -> Array:
    """Scalar Khatib repulsion, Eq. (5), reconstructed: ``f(d) = (1/d - 1/d_0) / d²`` for
    ``d ≤ d_0`` and ``0`` beyond.  The pair force is ``F_rep,ij = η(d) f(d) n_ij``."""
    d = np.asarray(d, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = (1.0 / d - 1.0 / d0) / d**2
    return np.where(d <= d0, f, 0.0)


def pair_weight(eta, inv_d, inv_d0):  # scalars (in numba) or arrays
    """The pair law: Khatib weight with a coefficient, Eqs. (5) and (44), reconstructed:

        w(d) = η(d) f(d) / d = η (1/d - 1/d_0) / d³,   F_rep,ij = w(d_ij) (p_i - p_j),

    from ``eta = η(d)``, ``inv_d = 1/d`` and ``inv_d0 = 1/d_0``, for ``d ≤ d_0`` (the caller
    zeroes ``d > d_0``).  Plain arithmetic on scalars or arrays: the NumPy functions here call
    it and every numba pair kernel compiles this same function (:mod:`uavswarm.kernels`,
    ``njit(inline="always")``), so the law is written once."""
    return eta * (inv_d - inv_d0) * (inv_d * inv_d * inv_d)


def khatib_weight(d: Array, schedule: PiecewiseAffine) -> Array:
    """:func:`pair_weight` of distances ``d`` (any shape) under ``schedule``: ``η(d) f(d)/d``,
    ``0`` for ``d > d_0`` and for ``d = inf`` (the diagonal of :func:`pair_geometry`)."""
    d = np.asarray(d, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = pair_weight(schedule(d), 1.0 / d, 1.0 / schedule.d0)
    return np.where(d <= schedule.d0, w, 0.0)


def khatib_f_prime(d: Array, d0: float) -> Array:
    """Derivative of :func:`khatib_f`, Eq. (11), reconstructed:
    ``f'(d) = -(3/d⁴ - 2/(d_0 d³))`` for ``d ≤ d_0``, ``0`` beyond."""
    d = np.asarray(d, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        fp = -(3.0 / d**4 - 2.0 / (d0 * d**3))
    return np.where(d <= d0, fp, 0.0)


def khatib_potential_unit(d: Array, d0: float) -> Array:
    """Khatib potential per unit coefficient, Eq. (4), reconstructed:
    ``½ (1/d - 1/d_0)²`` for ``d ≤ d_0``, else 0.  Equals ``∫_d^{d_0} f(r) dr``."""
    d = np.asarray(d, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = 0.5 * (1.0 / d - 1.0 / d0) ** 2
    return np.where(d <= d0, u, 0.0)


# --------------------------------------------------------------------------------------------
# Coefficient schedules η(d) (Eq. 44 reconstructed [R-med]; continuous is ours)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PiecewiseAffine:
    """Repulsion coefficient ``η(d) = a_k + b_k d`` on ``(edges[k-1], edges[k]]``
    (``edges[-1] := 0``), and ``η = 0`` for ``d > edges[-1] = d_0``.

    ``name`` and ``description`` are for tables and plots only.
    """

    edges: Array
    a: Array
    b: Array
    name: str = "custom"
    description: str = ""
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        e = np.asarray(self.edges, dtype=float)
        a = np.asarray(self.a, dtype=float)
        b = np.asarray(self.b, dtype=float)
        if e.ndim != 1 or e.size == 0 or a.shape != e.shape or b.shape != e.shape:
            raise ValueError("edges, a and b must be 1-D arrays of equal, non-zero length")
        if np.any(np.diff(e) <= 0) or e[0] <= 0:
            raise ValueError("schedule edges must be positive and strictly increasing")
        object.__setattr__(self, "edges", e)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @property
    def d0(self) -> float:
        """Cut-off distance ``d_0`` (the last edge)."""
        return float(self.edges[-1])

    def segment(self, d: Array) -> Array:
        """Index ``k`` of the segment ``(e_{k-1}, e_k]`` holding ``d`` (``len(edges)`` beyond)."""
        return np.searchsorted(self.edges, d, side="left")

    def __call__(self, d: Array) -> Array:
        """``η(d)``, element-wise."""
        d = np.asarray(d, dtype=float)
        k = self.segment(d)
        a = np.append(self.a, 0.0)[k]
        b = np.append(self.b, 0.0)[k]
        return a + b * np.where(np.isfinite(d), d, 0.0)

    def derivative(self, d: Array) -> Array:
        """``dη/dd`` inside segments (the jumps at the edges are not included)."""
        k = self.segment(np.asarray(d, dtype=float))
        return np.append(self.b, 0.0)[k]

    def table(self) -> list[tuple[float, float, float, float]]:
        """Rows ``(d_lo, d_hi, η(d_lo+), η(d_hi))`` -- our Table 2 for this schedule."""
        lo = np.concatenate([[0.0], self.edges[:-1]])
        return [
            (float(lo[k]), float(self.edges[k]), float(self.a[k] + self.b[k] * lo[k]),
             float(self.a[k] + self.b[k] * self.edges[k]))
            for k in range(self.edges.size)
        ]


schedules: Registry[Callable[..., PiecewiseAffine]] = Registry("coefficient schedule")


@schedules.register("fixed")
def fixed(*, eta0: float = 1.0, d0: float = 14.3, **_: object) -> PiecewiseAffine:
    """Fixed coefficient (traditional APF): ``η(d) = η_0`` for ``d ≤ d_0``."""
    return PiecewiseAffine(np.array([d0]), np.array([eta0]), np.zeros(1), name="fixed",
                           description=f"eta = {eta0:g}")


SEGMENT_RULES: dict[str, Callable[[Array, Array, float, float], Array]] = {
    # rule -> eta_k from (d_k, k, eta0, d_s); theory.md §2.1: Eq. 44 and the Table 2 candidates
    "A": lambda dk, k, eta0, ds: eta0 * dk / dk[-1],
    "B": lambda dk, k, eta0, ds: eta0 * k / k[-1],
    "C": lambda dk, k, eta0, ds: eta0 * (dk / dk[-1]) ** 2,
    "D": lambda dk, k, eta0, ds: eta0 * 2.0 ** (-(k[-1] - k)),
}


def segment_edges(d_s: float = 0.3, width: float = 2.0, n: int = 7) -> Array:
    """Segment edges of Eq. (44), paper (prose): ``d_k = d_s + width·k``, ``k = 1..n``."""
    return d_s + width * np.arange(1, n + 1)


@schedules.register("segmented")
def segmented(*, eta0: float = 1.0, d_s: float = 0.3, d0: float = 14.3, n: int = 7,
              rule: str = "A", table: list[tuple[float, float]] | None = None,
              **_: object) -> PiecewiseAffine:
    """Segmented coefficient, Eq. (44), reconstructed [R-med]:

        η(d) = η_0                     for d ≤ d_s (safety zone),
        η(d) = η_k = η_0 d_k / d_n     for d_{k-1} < d ≤ d_k, k = 1..n (rule A),
        η(d) = 0                       for d > d_n = d_0,

    with ``d_k = d_s + (d_0 - d_s) k / n`` (2 m segments for the paper's values).  Rules B-D
    (candidates), or a ``table`` of ``(d_k, η_k)`` pairs (``d_k`` increasing, last ``d_k = d_0``),
    replace ``η_k``.
    """
    if table is not None:
        dk = np.array([float(r[0]) for r in table])
        etak = np.array([float(r[1]) for r in table])
        desc = "user table"
    else:
        if rule not in SEGMENT_RULES:
            raise ValueError(f"unknown segment rule {rule!r}; allowed: {sorted(SEGMENT_RULES)}")
        dk = d_s + (d0 - d_s) * np.arange(1, n + 1) / n
        k = np.arange(1, n + 1, dtype=float)
        etak = SEGMENT_RULES[rule](dk, k, eta0, d_s)
        desc = f"rule {rule}"
    edges = np.concatenate([[d_s], dk])
    a = np.concatenate([[eta0], etak])
    return PiecewiseAffine(edges, a, np.zeros_like(a), name="segmented", description=desc,
                           meta={"rule": rule if table is None else "table"})


@schedules.register("continuous")
def continuous(*, eta0: float = 1.0, d0: float = 14.3, **_: object) -> PiecewiseAffine:
    """Continuous coefficient (*ours*): ``η(d) = η_0 d / d_n`` -- the trend of Eq. (44) without
    the jumps at segment edges."""
    return PiecewiseAffine(np.array([d0]), np.zeros(1), np.array([eta0 / d0]),
                           name="continuous", description=f"eta = {eta0:g} d / {d0:g}")


def make_schedule(name: str, **params: object) -> PiecewiseAffine:
    """Build a registered schedule by name."""
    return schedules[name](**params)


def _affine_f_antiderivative(r: Array, a: Array, b: Array, d0: float) -> Array:
    """Antiderivative of ``(a + b r) f(r)``, ``f = r⁻³ - r⁻²/d_0``:
    ``a(-1/(2r²) + 1/(d_0 r)) + b(-1/r - ln(r)/d_0)``."""
    return a * (-0.5 / r**2 + 1.0 / (d0 * r)) + b * (-1.0 / r - np.log(r) / d0)


def psi(d: Array, schedule: PiecewiseAffine) -> Array:
    """Potential of a (piecewise) coefficient (ours): ``ψ_η(d) = ∫_d^{d_0} η(r) f(r) dr``.

    Exact for every :class:`PiecewiseAffine`; continuous in ``d`` even where ``η`` jumps, and
    equal to Eq. (4) ``½η(1/d - 1/d_0)²`` for a fixed ``η``.
    """
    d = np.asarray(d, dtype=float)
    e, a, b, d0 = schedule.edges, schedule.a, schedule.b, schedule.d0
    out = np.zeros_like(d)
    lo_edges = np.concatenate([[0.0], e[:-1]])
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(e.size):
            lo = np.maximum(d, lo_edges[k])
            hi = e[k]
            active = lo < hi
            seg = _affine_f_antiderivative(hi, a[k], b[k], d0) - _affine_f_antiderivative(
                np.where(active, lo, hi), a[k], b[k], d0)
            out = out + np.where(active, seg, 0.0)
    return out


# --------------------------------------------------------------------------------------------
# Pair forces on whole swarms
# --------------------------------------------------------------------------------------------
def pair_geometry(p: Array) -> tuple[Array, Array]:
    """All-pairs differences ``p_i - p_j`` (``(..., N, N, dim)``) and distances (``(..., N, N)``,
    ``inf`` on the diagonal)."""
    diff = p[..., :, None, :] - p[..., None, :, :]
    d = np.sqrt(np.sum(diff**2, axis=-1))
    n = p.shape[-2]
    d[..., np.arange(n), np.arange(n)] = np.inf
    return diff, d


def pair_repulsion(p: Array, schedule: PiecewiseAffine) -> Array:
    """Pair forces ``F_rep,ij = η(d_ij) f(d_ij) n_ij``, Eq. (5) with Eq. (44), shape
    ``(..., N, N, dim)``; ``F_rep,ij = -F_rep,ji``."""
    diff, d = pair_geometry(p)
    return khatib_weight(d, schedule)[..., None] * diff


def repulsion(p: Array, schedule: PiecewiseAffine) -> Array:
    """Net repulsion on each UAV, ``Σ_j η(d_ij) f(d_ij) n_ij`` (all pairs), ``(..., N, dim)``.

    Exact O(N²) evaluation; :mod:`uavswarm.pairs` gives the same sums in O(N) for large N.
    """
    diff, d = pair_geometry(p)
    return np.einsum("...ij,...ijk->...ik", khatib_weight(d, schedule), diff)


def net_force(p: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine) -> Array:
    """Net virtual force, theory.md §6: ``F_i = F_att,i + Σ_j η(d_ij) f(d_ij) n_ij``."""
    return attraction(p, p_o, k_a) + repulsion(p, schedule)


def swarm_potential(p: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine) -> Array:
    """Swarm potential, Eq. (45) swarm-level (reconstructed):
    ``U = Σ_i ½ k_a ||p_i - p_O||² + Σ_{i<j} ψ_η(d_ij)``; ``-∂U/∂p_i = F_i``.  Shape ``(...)``."""
    _, d = pair_geometry(p)
    iu = np.triu_indices(p.shape[-2], k=1)
    pairs = d[..., iu[0], iu[1]]
    return np.sum(attraction_potential(p, p_o, k_a), axis=-1) + np.sum(psi(pairs, schedule),
                                                                       axis=-1)


def apf_law(force: Array, v: Array, c: float, m: float = 1.0) -> Array:
    """Second-order APF swarm, Eq. (6), reconstructed [R-high] (without the disturbance):
    ``m p̈_i = F_i - c ṗ_i`` with the net virtual force ``F_i = F_att,i + Σ_j F_rep,ij``;
    returns ``p̈``."""
    return (force - c * v) / m


def apf_acceleration(p: Array, v: Array, p_o: Array, k_a: float, schedule: PiecewiseAffine,
                     c: float, m: float = 1.0) -> Array:
    """:func:`apf_law` with the all-pairs :func:`net_force` of ``p``."""
    return apf_law(net_force(p, p_o, k_a, schedule), v, c, m)


def pair_jacobian(diff: Array, d: Array, schedule: PiecewiseAffine) -> Array:
    """Jacobian of a pair force, Eq. (11), reconstructed [R-high]:
    ``J_ij = ∂F_rep,ij/∂p_i = (ηf)'(d) n nᵀ + (η f(d)/d)(I - n nᵀ)``, with
    ``(ηf)' = η f' + η' f`` (``η'`` is non-zero only for the continuous schedule).

    ``diff``/``d`` from :func:`pair_geometry`; returns ``(..., N, N, dim, dim)``, zero for
    ``d > d_0`` and on the diagonal.
    """
    d0 = schedule.d0
    finite = np.isfinite(d)
    dd = np.where(finite, d, 1.0)
    n = diff / dd[..., None]
    eta = schedule(dd)
    radial = eta * khatib_f_prime(dd, d0) + schedule.derivative(dd) * khatib_f(dd, d0)
    trans = khatib_weight(dd, schedule)
    radial = np.where(finite, radial, 0.0)
    trans = np.where(finite, trans, 0.0)
    dim = diff.shape[-1]
    nn = n[..., :, None] * n[..., None, :]
    eye = np.eye(dim)
    return radial[..., None, None] * nn + trans[..., None, None] * (eye - nn)
