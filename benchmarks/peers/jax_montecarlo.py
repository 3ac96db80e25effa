"""JAX peer of the Monte-Carlo benchmark: the clustering stage of ``paper-cluster`` (form-P
velocity law, angle law with the previous-sample bearing rate, dead-band, limits; all-pairs
repulsion with the segmented schedule; minimum distance every sample; ``n_sub`` RK4 substeps
of the unicycle with the command held, the stage headings by rotation as in our kernel) for one
swarm, ``jax.vmap``-ed over the seeds and jitted, the 100 control periods in one
``lax.scan``.  Written for speed: x, y and θ as separate arrays, batch axis last (the vector
axis of the CPU code XLA emits), the segment of η by a select chain over the edges.  float64
or float32 (the whole computation)."""

from __future__ import annotations

from typing import Any

import numpy as np


def make_montecarlo(x0: np.ndarray, edges: np.ndarray, a: np.ndarray, b: np.ndarray, *,
                    n_steps: int, tc: float = 0.05, n_sub: int = 4, k_a: float = 0.01,
                    k: float = 5.0, k_omega: float = 2.0, v_max: float = 5.0,
                    omega_max: float = np.pi / 2, deadband: float = 1e-3,
                    dtype: str = "float64") -> tuple[Any, tuple, str]:
    """``(run(state) -> (x, y, θ, dmin (n_steps+1, B)), state, description)`` for the initial
    states ``x0 (B, N, 3)``; ``run`` is compiled (the first call is made here)."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    from jax import lax

    dt = jnp.float64 if dtype == "float64" else jnp.float32
    c = lambda v: dt(v)  # noqa: E731
    d0 = float(edges[-1])
    e_l = [c(v) for v in edges]
    a_l = [c(v) for v in a]
    b_l = [c(v) for v in b]
    h = c(tc / n_sub)
    pi = c(np.pi)

    def wrap(x: Any) -> Any:
        return pi - jnp.mod(pi - x, 2 * pi)

    def member_sample(x: Any, y: Any, th: Any, thr_prev: Any, valid: Any) -> tuple:
        dx = x[:, None] - x[None, :]
        dy = y[:, None] - y[None, :]
        d2 = dx * dx + dy * dy
        n = x.shape[0]
        off = ~jnp.eye(n, dtype=bool)
        d = jnp.sqrt(jnp.where(off, d2, 1.0))
        ea = jnp.full_like(d, a_l[0])
        eb = jnp.full_like(d, b_l[0])
        for q in range(1, len(e_l)):
            sel = d > e_l[q - 1]
            ea = jnp.where(sel, a_l[q], ea)
            eb = jnp.where(sel, b_l[q], eb)
        inv = 1.0 / d
        w = (ea + eb * d) * (inv - c(1.0 / d0)) * (inv * inv * inv)
        w = jnp.where(off & (d <= c(d0)), w, 0.0)
        fx = -c(k_a) * x + jnp.sum(w * dx, axis=1)
        fy = -c(k_a) * y + jnp.sum(w * dy, axis=1)
        dmin = jnp.sqrt(jnp.min(jnp.where(off, d2, jnp.inf)))
        act = jnp.sqrt(fx * fx + fy * fy) >= c(deadband)
        thr = jnp.arctan2(fy, fx)
        al = wrap(thr - th)
        cth, sth = jnp.cos(th), jnp.sin(th)
        v = c(k) * (fx * cth + fy * sth)
        thd = jnp.where(valid, wrap(thr - thr_prev) / c(tc), 0.0)
        om = jnp.where(act, c(k_omega) * al + thd, 0.0)
        v = jnp.clip(v, -c(v_max), c(v_max))
        om = jnp.clip(om, -c(omega_max), c(omega_max))
        ch, sh = jnp.cos(0.5 * h * om), jnp.sin(0.5 * h * om)
        cf, sf = (ch - sh) * (ch + sh), 2.0 * sh * ch
        c1, s1 = cth, sth
        for _ in range(n_sub):
            c2, s2 = c1 * ch - s1 * sh, s1 * ch + c1 * sh
            c4, s4 = c1 * cf - s1 * sf, s1 * cf + c1 * sf
            x = x + (h / 6.0) * (v * (c1 + 4.0 * c2 + c4))
            y = y + (h / 6.0) * (v * (s1 + 4.0 * s2 + s4))
            th = th + (h / 6.0) * (om + 2.0 * om + 2.0 * om + om)
            c1, s1 = c4, s4
        return x, y, th, thr, act, dmin

    batched = jax.vmap(member_sample, in_axes=-1, out_axes=-1)  # batch axis last

    @jax.jit
    def run(state: tuple) -> tuple:
        def body(carry: tuple, _: Any) -> tuple:
            x, y, th, thr, valid = carry
            x2, y2, th2, thr2, act, dmin = batched(x, y, th, thr, valid)
            return (x2, y2, th2, thr2, act), dmin

        (x, y, th, _, _), dmins = lax.scan(body, state, None, length=n_steps)
        return x, y, th, dmins

    xs = jnp.asarray(np.moveaxis(x0[..., 0], 0, -1), dt)  # (N, B)
    ys = jnp.asarray(np.moveaxis(x0[..., 1], 0, -1), dt)
    ths = jnp.asarray(np.moveaxis(x0[..., 2], 0, -1), dt)
    state = (xs, ys, ths, jnp.zeros_like(ths), jnp.zeros(ths.shape, bool))
    jax.block_until_ready(run(state))
    return run, state, f"jax {jax.__version__} (jit + vmap), {dtype}"
