"""Metrics of a swarm that loses members or senses poorly (pure array functions, batch first).

* ``C̄`` of the swarm members only (:func:`member_c_bar`): ``1 / mean_{i<j} d_ij`` over the
  UAVs that are still members (active or frozen; lost UAVs are not);
* connectivity: the number of connected components of the sensing graph over time (recorded
  by the engine as ``sensing_components`` when the run has a sensing model; for exact sensing
  the graph is the ``d_0``-disk graph, :func:`disk_components`);
* re-clustering time after a loss (:func:`recluster_time`, *ours*): from the first loss until
  the members' ``C̄`` stays within ``tol`` (default 5 %) of its final value;
* collisions are the engine's (samples with a present pair closer than ``d_s``).
"""

from __future__ import annotations

import numpy as np

from uavswarm.metrics.series import stays_time
from uavswarm.sensing import graph_components

Array = np.ndarray

RECLUSTER_TOL = 0.05
"""Band of :func:`recluster_time`: ``|C̄(t)/C̄_final - 1| ≤ 5 %``."""


def member_c_bar(p: Array, member: Array) -> Array:
    """``C̄ = 1 / mean_{i<j} d_ij`` over the pairs of members, ``p (B, T, N, dim)``, ``member
    (B, T, N)`` -> ``(B, T)`` (NaN with fewer than two members)."""
    out = np.full(p.shape[:2], np.nan)
    for b in range(p.shape[0]):
        diff = p[b][:, :, None, :] - p[b][:, None, :, :]
        d = np.sqrt(np.sum(diff * diff, axis=-1))  # (T, N, N)
        pair = member[b][:, :, None] & member[b][:, None, :]
        pair &= ~np.eye(p.shape[2], dtype=bool)
        cnt = pair.sum(axis=(-1, -2))
        s = np.where(pair, d, 0.0).sum(axis=(-1, -2))
        with np.errstate(divide="ignore", invalid="ignore"):
            out[b] = np.where(cnt > 0, cnt / s, np.nan)
    return out


def disk_components(p: Array, member: Array, r: float) -> Array:
    """Connected components of the ``r``-disk graph over the members, ``p (B, T, N, dim)``,
    ``member (B, T, N)`` -> ``(B, T)`` int."""
    diff = p[..., :, None, :] - p[..., None, :, :]
    return graph_components(np.sum(diff * diff, axis=-1) <= r * r, member)


def loss_time(t: Array, status: Array, lost: int = 2) -> Array:
    """First recorded time at which a UAV of the member has status ``≥ lost`` (lost), ``(B,)``;
    NaN if none is lost.  ``status (B, T, N)``."""
    hit = (status >= lost).any(axis=-1)
    k = np.argmax(hit, axis=-1)
    return np.where(hit.any(axis=-1), t[k], np.nan)


def recluster_time(t: Array, c_bar: Array, t_loss: Array, tol: float = RECLUSTER_TOL) -> Array:
    """Time from ``t_loss (B,)`` until ``c_bar (B, T)`` stays within ``tol`` of its final value
    (0 if it never leaves the band; NaN without a loss or if the last sample is outside)."""
    final = c_bar[:, -1:]
    err = np.abs(c_bar / final - 1.0)
    err = np.where(t[None, :] >= t_loss[:, None], err, np.nan)
    return stays_time(err, t, tol) - t_loss


def value_before(t: Array, x: Array, t_event: Array) -> Array:
    """``x (B, T)`` at the last sample before ``t_event (B,)`` (NaN without an event)."""
    idx = np.sum(t[None, :] < t_event[:, None], axis=-1) - 1
    ok = np.isfinite(t_event) & (idx >= 0)
    return np.where(ok, x[np.arange(x.shape[0]), np.maximum(idx, 0)], np.nan)


def resilience_metrics(t: Array, p: Array, status: Array, components: Array | None
                       ) -> dict[str, Array]:
    """Per member ``(B,)``: ``C_bar_before_loss`` (members just before the first loss),
    ``C_bar_after_loss`` (members at the end), ``loss_time``, ``recluster_time``, and from the
    sensing-graph ``components (B, T)`` (if given) ``components_mean``, ``components_max`` and
    ``connected_fraction`` (share of samples with one component)."""
    member = status <= 1
    cb = member_c_bar(p, member)
    tl = loss_time(t, status)
    out = {"loss_time": tl, "C_bar_before_loss": value_before(t, cb, tl),
           "C_bar_after_loss": cb[:, -1], "recluster_time": recluster_time(t, cb, tl)}
    if components is not None:
        out.update(components_mean=components.mean(axis=-1),
                   components_max=components.max(axis=-1).astype(float),
                   connected_fraction=(components == 1).mean(axis=-1))
    return out
