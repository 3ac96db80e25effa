"""jax-md peer of the force benchmark: the net repulsion of one 2-D swarm with jax-md's own
neighbour list (``partition.neighbor_list``, dense format, cell-list build) and its
``space.map_neighbor`` displacements, the pair law written in ``jax.numpy`` (segment by
``searchsorted``, as ours), jitted; float64 or float32.  The neighbour list is built once and
given (not timed), as the issue asks."""

from __future__ import annotations

from typing import Any

import numpy as np


def make_force(p: np.ndarray, edges: np.ndarray, a: np.ndarray, b: np.ndarray,
               dtype: str = "float64") -> tuple[Any, Any, str]:
    """``(force(R) -> (N, 2) array, R, description)`` for positions ``p (N, 2)``."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from benchmarks.peers.jaxmd_import import load_jaxmd

    space, partition, _smap, version = load_jaxmd()
    dt = jnp.float64 if dtype == "float64" else jnp.float32
    d0 = float(edges[-1])
    lo = p.min(axis=0)
    r = jnp.asarray(p - lo + d0, dtype=dt)  # inside [d0, extent + d0]
    box = float(np.max(p.max(axis=0) - lo) + 3 * d0)
    displacement, _shift = space.free()
    nbr_fn = partition.neighbor_list(displacement, jnp.asarray(box, dt), d0, dr_threshold=0.0,
                                     capacity_multiplier=1.05, format=partition.Dense)
    nbrs = nbr_fn.allocate(r)
    e_t = jnp.asarray(edges, dt)
    a_t = jnp.asarray(np.append(a, 0.0), dt)
    b_t = jnp.asarray(np.append(b, 0.0), dt)
    d0_t = dt(d0)
    neighbor_disp = space.map_neighbor(displacement)
    idx = nbrs.idx

    @jax.jit
    def force(r: Any) -> Any:
        dr = -neighbor_disp(r, r[idx])  # (N, max_nbrs, 2): r_i - r_j (jax-md gives r_j - r_i)
        mask = idx < r.shape[0]
        d2 = jnp.sum(dr * dr, axis=-1)
        d = jnp.sqrt(jnp.where(mask, d2, 1.0))
        k = jnp.searchsorted(e_t, d, side="left")
        eta = a_t[k] + b_t[k] * d
        inv = 1.0 / d
        w = jnp.where(mask & (d <= d0_t), eta * (inv - 1.0 / d0_t) * inv**3, 0.0)
        return jnp.sum(w[..., None] * dr, axis=1)

    force(r).block_until_ready()
    return force, r, f"jax {jax.__version__}, jax-md {version}, {dtype}"
