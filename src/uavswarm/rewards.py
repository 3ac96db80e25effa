"""Reward terms of the RL environment: a registry of pure functions of one transition.

Each term maps a :class:`Transition` (batch-first arrays of one control period, from sample
``k`` to ``k+1``) to a per-agent reward ``(B, N)``; the environment's reward is the weighted
sum ``r = Σ_term w_term · term`` with the weights of the scenario's ``rl.reward``.  Penalties
are negative terms, so every weight is a plain non-negative scale.  Register a new term with
``@reward_terms.register("name")``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from uavswarm import metrics as M
from uavswarm.registry import Registry

Array = np.ndarray


@dataclass(frozen=True)
class Transition:
    """One control period of a batch of swarms, ``(B, N, ...)`` arrays (``dim`` spatial axes).

    ``u``, ``u_prev``: the commands applied over ``[t_k, t_{k+1})`` and the period before,
    divided by each channel's largest magnitude in the action box (so they lie in
    ``[-1, 1]``; channels a stage does not use are 0);
    ``nearest``: each agent's nearest-neighbour distance at ``t_{k+1}`` (``inf`` alone);
    ``pair_sum``: ``Σ_{i<j} d_ij`` at ``t_{k+1}`` per swarm ``(B,)``, where the environment has
    it."""

    p: Array
    p_next: Array
    p_o: Array
    u: Array
    u_prev: Array
    nearest: Array
    d_s: float
    pair_sum: Array | None = None


RewardTerm = Callable[[Transition], Array]
reward_terms: Registry[RewardTerm] = Registry("reward term")


@reward_terms.register("progress")
def progress(tr: Transition) -> Array:
    """Progress to the target [m]: ``||p_k - p_O|| - ||p_{k+1} - p_O||`` per agent."""
    return (np.linalg.norm(tr.p - tr.p_o, axis=-1)
            - np.linalg.norm(tr.p_next - tr.p_o, axis=-1))


@reward_terms.register("compactness")
def compactness(tr: Transition) -> Array:
    """Swarm compactness at ``t_{k+1}`` [1/m]: the normalised clustering metric
    ``C̄ = 1 / mean_{i<j} d_ij``, shared by every agent of a swarm (0 for a single UAV)."""
    n = tr.p.shape[-2]
    if tr.pair_sum is None or n < 2:
        c_bar = M.clustering_metric_mean(tr.p_next)
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            c_bar = 0.5 * n * (n - 1) / tr.pair_sum
    c_bar = np.nan_to_num(c_bar, nan=0.0, posinf=0.0)
    return np.broadcast_to(c_bar[..., None], tr.p.shape[:-1]).copy()


@reward_terms.register("collision")
def collision(tr: Transition) -> Array:
    """Collision penalty: ``-1`` for each agent whose nearest neighbour is closer than ``d_s``
    at ``t_{k+1}``."""
    return -(tr.nearest < tr.d_s).astype(float)


@reward_terms.register("effort")
def effort(tr: Transition) -> Array:
    """Control effort: ``-||u||²`` of the normalised command."""
    return -np.sum(tr.u**2, axis=-1)


@reward_terms.register("chatter")
def chatter(tr: Transition) -> Array:
    """Chatter: ``-||u_k - u_{k-1}||²`` of the normalised command (0 at the first step)."""
    return -np.sum((tr.u - tr.u_prev) ** 2, axis=-1)


def _finite(x: Array) -> Array:
    return x if np.isfinite(x).all() else np.nan_to_num(x, nan=0.0, posinf=0.0, neginf=0.0)


def total_reward(tr: Transition, weights: Mapping[str, float]) -> tuple[Array, dict[str, Array]]:
    """``(Σ w_term · term, {term: values})``, each ``(B, N)``; a non-finite value (a diverged
    swarm) counts as 0."""
    parts = {name: _finite(reward_terms[name](tr)) for name in weights}
    total = np.zeros(tr.p.shape[:-1])
    for name, w in weights.items():
        total = total + w * parts[name]
    return total, parts
