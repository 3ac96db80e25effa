"""Limited sensing: what each UAV's controller sees of its neighbours (a core module, pure
batch-first array functions; the engine carries the state).

Every UAV ``i`` of every batch member receives, per control sample ``t_k``, one *message* from
each other UAV ``j``: ``j``'s position and velocity as of ``t_{k-D}`` (``D = delay_steps``
control periods of latency; before ``t_D`` the state at ``t_0``).  What reaches the controller,
per ordered pair ``(i, j)``, ``j ≠ i``, in this order (*ours*):

1. range: ``j`` is seen if ``||p_j(t_{k-D}) - p_i(t_k)|| ≤ range`` (default ``d_0``);
2. K nearest: of those, only the ``K = max_neighbours`` closest (ties to the lower index);
3. drop: each message is lost independently with probability ``q = drop_prob`` (a lost
   neighbour is not seen this period: nothing is held over);
4. noise: the relative position gets ``σ ξ_ij``, ``ξ_ij ~ N(0, I)`` (``σ = noise_std``).

The result is a :class:`View`: received relative positions ``r_ij = p_j(t_{k-D}) - p_i(t_k) +
σ ξ_ij``, relative velocities ``v_j(t_{k-D}) - v_i(t_k)`` and the mask of seen pairs, all
``(B, N, N, ...)``.  Each batch member draws its uniforms (drop) and normals (noise) from its
own stream, the same number every period, so a member's view does not depend on its batch.
UAVs that are not there (``present`` false: lost and removed) send nothing.

With every key at its default (range ``d_0``, no limit on ``K``, no noise, delay or drop) the
controllers do not use a view at all and fly on the exact positions (bit-identical to a run
without a ``[sensing]`` table).  With a view, the controllers' pair sums run over the seen
pairs (:class:`SensedField` for the paper's controllers and the APF; the baselines read the
view directly), O(N²) per member: meant for swarms up to a few hundred UAVs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from uavswarm.fields import PiecewiseAffine, khatib_weight

Array = np.ndarray


@dataclass(frozen=True)
class SensingModel:
    """Parameters of the sensing model (module docstring); ``range = None`` means ``d_0``."""

    range: float
    max_neighbours: int | None = None
    noise_std: float = 0.0
    delay_steps: int = 0
    drop_prob: float = 0.0

    def is_ideal(self, d0: float) -> bool:
        """True when the model changes nothing: every neighbour within ``d_0``, exact, now."""
        return (self.range == d0 and self.max_neighbours is None and self.noise_std == 0
                and self.delay_steps == 0 and self.drop_prob == 0)

    @property
    def is_random(self) -> bool:
        return self.noise_std > 0 or self.drop_prob > 0


@dataclass(frozen=True)
class View:
    """What each UAV sees of the others: ``rel (B, N, N, dim)`` received ``p_j - p_i``,
    ``rel_v (B, N, N, dim)`` received ``v_j - v_i``, ``seen (B, N, N)`` (never the diagonal)."""

    rel: Array
    rel_v: Array
    seen: Array


def message_buffer(p: Array, v: Array, delay_steps: int) -> tuple[Array, Array]:
    """The delay line at the first sample: ``D + 1`` copies of ``(p, v)``, oldest first,
    ``(B, D+1, N, dim)`` each."""
    reps = (1, delay_steps + 1, 1, 1)
    return np.tile(p[:, None], reps), np.tile(v[:, None], reps)


def push_messages(buffer: tuple[Array, Array], p: Array, v: Array) -> tuple[Array, Array]:
    """The delay line one period later: drop the oldest sample, append ``(p, v)`` (a copy)."""
    hp, hv = buffer
    return (np.concatenate([hp[:, 1:], p[:, None]], axis=1),
            np.concatenate([hv[:, 1:], v[:, None]], axis=1))


def sensing_draws(model: SensingModel, rngs: Sequence[np.random.Generator], n: int, dim: int
                  ) -> tuple[Array | None, Array | None]:
    """One period's draws of every member from its own stream: uniforms ``(B, N, N)`` for the
    drops (if ``drop_prob > 0``), then normals ``(B, N, N, dim)`` for the noise (if
    ``noise_std > 0``)."""
    u = np.stack([r.random((n, n)) for r in rngs]) if model.drop_prob > 0 else None
    xi = np.stack([r.standard_normal((n, n, dim)) for r in rngs]) if model.noise_std > 0 \
        else None
    return u, xi


def k_nearest(dist: Array, k: int) -> Array:
    """``(..., N, N)`` mask of each row's ``k`` smallest finite entries (ties to the lower
    column index)."""
    order = np.argsort(dist, axis=-1, kind="stable")
    rank = np.empty_like(order)
    np.put_along_axis(rank, order, np.arange(dist.shape[-1]), axis=-1)
    return (rank < k) & np.isfinite(dist)


def sense(model: SensingModel, p: Array, v: Array, p_msg: Array, v_msg: Array,
          present: Array | None = None, u: Array | None = None, xi: Array | None = None
          ) -> View:
    """The :class:`View` of UAVs at ``p, v (B, N, dim)`` (their own state now) receiving the
    messages ``p_msg, v_msg (B, N, dim)`` (the others' state ``D`` periods ago); ``present
    (B, N)`` marks the UAVs that send (default all); ``u``, ``xi`` the period's draws
    (:func:`sensing_draws`).  Steps 1-4 of the module docstring."""
    rel = p_msg[:, None, :, :] - p[:, :, None, :]
    dist = np.sqrt(np.sum(rel * rel, axis=-1))
    n = p.shape[-2]
    seen = (dist <= model.range) & ~np.eye(n, dtype=bool)
    if present is not None:
        seen &= present[:, None, :]
    if model.max_neighbours is not None:
        seen &= k_nearest(np.where(seen, dist, np.inf), model.max_neighbours)
    if u is not None:
        seen &= u >= model.drop_prob
    if xi is not None:
        rel = rel + model.noise_std * xi
    rel_v = v_msg[:, None, :, :] - v[:, :, None, :]
    return View(rel=rel, rel_v=rel_v, seen=seen)


def sensed_repulsion(view: View, schedule: PiecewiseAffine) -> Array:
    """Net repulsion over the seen pairs, ``F_i = Σ_{j seen} w(||r_ij||) (-r_ij)`` with the pair
    law ``w`` of :func:`uavswarm.fields.khatib_weight` (zero beyond ``d_0``), ``(B, N, dim)``."""
    d = np.sqrt(np.sum(view.rel * view.rel, axis=-1))
    w = np.where(view.seen, khatib_weight(np.where(view.seen, d, np.inf), schedule), 0.0)
    return -np.einsum("...ij,...ijk->...ik", w, view.rel)


def sensed_stats(view: View, p: Array, d0: float) -> tuple[Array, Array]:
    """``(|R_i|, c_i)`` of the seen repelling sets (seen and ``||r_ij|| ≤ d_0``): count and
    centroid ``p_i + mean_j r_ij`` (``p_i`` when empty)."""
    d = np.sqrt(np.sum(view.rel * view.rel, axis=-1))
    m = view.seen & (d <= d0)
    count = m.sum(axis=-1)
    s = np.einsum("...ij,...ijk->...ik", m.astype(float), view.rel)
    centroid = np.where(count[..., None] > 0, p + s / np.maximum(count, 1)[..., None], p)
    return count, centroid


@dataclass(frozen=True)
class SensedField:
    """A :class:`uavswarm.pairs.PairField` stand-in that answers the controllers' pair queries
    from a :class:`View` (the positions passed in only give the UAVs' own positions)."""

    schedule: PiecewiseAffine
    view: View
    backend: str = "sensed"

    @property
    def d0(self) -> float:
        return self.schedule.d0

    def is_large(self, p: Array) -> bool:
        return False

    def repulsion(self, p: Array) -> Array:
        return sensed_repulsion(self.view, self.schedule)

    def neighbour_stats(self, p: Array) -> tuple[Array, Array]:
        return sensed_stats(self.view, p, self.d0)


CLOSURE_MAX_N = 64
"""Up to this many UAVs :func:`graph_components` counts by transitive closure (batched
matrix products); above, one sparse block-diagonal graph through SciPy."""


def graph_components(adj: Array, member: Array | None = None) -> Array:
    """Connected components of each graph of a batch, ``adj (..., N, N)`` bool (``i ~ j`` if
    ``adj_ij`` or ``adj_ji``), counted over the nodes with ``member (..., N)`` true (default
    all): ``(...)`` int.  Small graphs: the reachability ``R`` by repeated squaring, then
    ``Σ_i 1/|R_i|`` (each component of size ``s`` adds ``s · 1/s``); large ones: SciPy."""
    shape, n = adj.shape[:-2], adj.shape[-1]
    a = adj.reshape(-1, n, n)
    m = np.ones(a.shape[:2], bool) if member is None else member.reshape(-1, n)
    a = (a | np.swapaxes(a, -1, -2)) & m[:, :, None] & m[:, None, :]
    if n <= CLOSURE_MAX_N:
        r = (a | (np.eye(n, dtype=bool) & m[:, :, None])).astype(np.float32)
        for _ in range(max(1, int(np.ceil(np.log2(max(n - 1, 1)))))):
            r = np.minimum(r @ r, 1.0)
        size = r.sum(axis=-1)
        count = np.where(m, 1.0 / np.maximum(size, 1.0), 0.0).sum(axis=-1)
        return np.rint(count).astype(int).reshape(shape)
    k, i, j = np.nonzero(a)
    size = a.shape[0] * n
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    graph = csr_matrix((np.ones(k.size, np.int8), (k * n + i, k * n + j)), shape=(size, size))
    labels = connected_components(graph, directed=False)[1].reshape(-1, n)
    labels = np.sort(np.where(m, labels, -1), axis=-1)
    distinct = 1 + np.count_nonzero(np.diff(labels, axis=-1), axis=-1)
    distinct -= (labels[:, 0] == -1)  # the non-member marker is not a component
    return distinct.reshape(shape)


def view_components(seen: Array, member: Array | None = None) -> Array:
    """Connected components of each batch member's sensing graph (``i ~ j`` if either sees the
    other), counted over the UAVs with ``member (B, N)`` true (default all), ``(B,)`` int."""
    return graph_components(seen, member)


def observe(model: SensingModel, buffer: tuple[Array, Array] | None, p: Array, v: Array,
            present: Array | None, rngs: Sequence[np.random.Generator]
            ) -> tuple[View, tuple[Array, Array]]:
    """One control sample of the sensing model: push ``(p, v)`` into the delay line (or start
    it), draw the period's drops and noise from each member's stream, and :func:`sense`.
    Returns the view and the new delay line."""
    buffer = message_buffer(p, v, model.delay_steps) if buffer is None else \
        push_messages(buffer, p, v)
    u, xi = sensing_draws(model, rngs, p.shape[-2], p.shape[-1])
    return sense(model, p, v, buffer[0][:, 0], buffer[1][:, 0], present, u, xi), buffer


def with_sensed_field(ctrl: Any, view: View) -> Any:
    """``ctrl`` (a frozen controller with a ``field``) answering its pair queries from ``view``
    (the ``with_view`` of the paper's controllers and the APF)."""
    return replace(ctrl, field=SensedField(ctrl.field.schedule, view))


__all__ = [
    "SensedField",
    "SensingModel",
    "View",
    "graph_components",
    "k_nearest",
    "message_buffer",
    "observe",
    "push_messages",
    "sense",
    "sensed_repulsion",
    "sensed_stats",
    "sensing_draws",
    "view_components",
    "with_sensed_field",
]
