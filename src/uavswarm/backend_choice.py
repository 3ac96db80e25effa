"""Which pair backend ``backend="auto"`` picks (:func:`choose_backend`): NumPy ``allpairs`` for
little work, else the compiled backend of lower modelled cost (:func:`backend_cost_ms`, constants
:data:`COST_MODEL` fitted to ``benchmarks/bench_backends.py``), the cell list's cost through the
share of a swarm inside one UAV's window (:func:`window_fraction`).  Part of the core, beneath
:mod:`uavswarm.pairs` (which re-exports these names); it imports no other module of the package.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray

AUTO_NUMPY_WORK = 1_000
"""Up to this many pair slots ``B·N²`` (one swarm of 31 UAVs) ``backend="auto"`` uses NumPy
``allpairs`` (benchmarks/bench_backends.py, one swarm of 20: NumPy 0.06-0.12 ms per control
sample, compiled 0.03-0.3 ms depending on how fast the OpenMP threads wake; of 50: a tie in a
fresh process, compiled 5x faster inside ``make bench``).  It keeps the paper's 20-UAV runs on
the reference NumPy arithmetic."""

WINDOW_CELLS = 5
"""Cells per axis of the cell list's stencil (cell side ``d_0/2``)."""

DEFAULT_WINDOW_UAVS = 200
"""UAVs in a window at the paper's settled spacing (2.5 m): ``(2.5 · 14.3)² / 2.5²`` ≈ 204."""

COST_MODEL = {"c_f": 0.085, "a": 6.25e-6, "l_f": 0.41, "l_0": 2.55e-4, "l_1": 6.44e-6}
"""Constants of :func:`backend_cost_ms` [ms]: least-squares fit (relative error) to two runs
of the 69 cases of ``python -m benchmarks.bench_backends`` on a 2-core machine (B = 1, 8, 64;
N = 20-1600; paper, sparse and compact swarms), one in a fresh process and one inside
``make bench``: the per-call fixed cost of numba's parallel regions differs ~10x between the
two (OpenMP threads waking from a passive wait), so the fixed costs ``c_f``, ``l_f`` are a
compromise; ``a`` is per ordered pair slot per thread, ``l_0``, ``l_1`` per UAV and per UAV·window
member per thread.  Refit on other hardware with the same benchmark."""

COMPILED = ("celllist", "compiled_allpairs")


def window_fraction(p: Array, cutoff: float) -> float:
    """Mean over the batch members of ``Π_axis min(1, 2.5 cutoff / extent_axis)``: the share of a
    member's UAVs inside one UAV's cell-list window (a 5-cell stencil of side ``d_0/2`` per
    axis), for UAVs spread evenly over their bounding box.  1 when the cutoff spans the swarm
    (every pair is a candidate and a grid cannot prune); 1 for a member with a non-finite
    position."""
    extent = np.ptp(p.reshape(-1, *p.shape[-2:]), axis=-2)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.minimum(1.0, WINDOW_CELLS * 0.5 * cutoff / extent)
    share = np.where(np.isfinite(extent), share, 1.0)
    return float(np.prod(share, axis=-1).mean())


def backend_cost_ms(name: str, n: int, batch: int = 1, window: float = 1.0,
                    threads: int = 2) -> float:
    """Modelled milliseconds of one repulsion plus one minimum distance (what the engine asks
    per control sample) on a compiled backend, for ``batch`` swarms of ``n`` UAVs:

    * ``compiled_allpairs``: ``c_f + a · B N² / min(B, T)`` (parallel over the members);
    * ``celllist``: ``l_f + B N (l_0 + l_1 k_w) / T`` with ``k_w = N · window`` the UAVs in a
      window (:func:`window_fraction`), so the cutoff enters through ``k_w``;

    ``T`` threads; constants in :data:`COST_MODEL`, fitted to ``benchmarks/bench_backends.py``.
    """
    c = COST_MODEL
    if name == "compiled_allpairs":
        return c["c_f"] + c["a"] * batch * n * n / min(batch, threads)
    if name == "celllist":
        return c["l_f"] + batch * n * (c["l_0"] + c["l_1"] * n * window) / threads
    raise ValueError(f"no cost model for backend {name!r}; use 'compiled_allpairs' or 'celllist'")


def choose_backend(n: int, backend: str = "auto", batch: int = 1, p: Array | None = None,
                   cutoff: float | None = None) -> str:
    """The backend ``backend="auto"`` picks for ``batch`` swarms of ``n`` UAVs (any other name
    is returned as given): NumPy ``allpairs`` up to :data:`AUTO_NUMPY_WORK` pair slots
    ``B·N²``; above, the compiled backend of lower :func:`backend_cost_ms`.  The cell list's
    cost depends on the cutoff through the UAVs in a window.  Where the two bounds (an empty
    window; the whole swarm in the window) pick the same backend, the positions are not looked
    at; otherwise the window is estimated from the positions ``p`` and the ``cutoff``
    (:func:`window_fraction`), or without them from the paper density
    (:data:`DEFAULT_WINDOW_UAVS` UAVs per window)."""
    if backend != "auto":
        return backend
    if n < 2 or batch * n * n <= AUTO_NUMPY_WORK:
        return "allpairs"
    threads = _threads()
    c_ap = backend_cost_ms("compiled_allpairs", n, batch, threads=threads)
    if c_ap <= backend_cost_ms("celllist", n, batch, 0.0, threads):
        return "compiled_allpairs"
    if c_ap > backend_cost_ms("celllist", n, batch, 1.0, threads):
        return "celllist"
    window = (window_fraction(p, cutoff) if p is not None and cutoff is not None
              else min(1.0, DEFAULT_WINDOW_UAVS / n))
    c_cl = backend_cost_ms("celllist", n, batch, window, threads)
    return "compiled_allpairs" if c_ap <= c_cl else "celllist"


def _threads() -> int:
    import numba

    return int(numba.get_num_threads())


__all__ = [
    "AUTO_NUMPY_WORK", "COMPILED", "COST_MODEL", "DEFAULT_WINDOW_UAVS", "WINDOW_CELLS",
    "backend_cost_ms", "choose_backend", "window_fraction",
]
