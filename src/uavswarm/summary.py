"""Summary metrics of a finished run: one flat ``{name: float}`` dict per batch member.

This is what ``metrics.json`` and the sweep tables hold.  Each entry is computed from the
recorded trajectory by the array functions of :mod:`uavswarm.metrics`.
"""

from __future__ import annotations

import numpy as np

from uavswarm.mission import Run


def _pair_distance_sum(p: np.ndarray) -> np.ndarray:
    """``Σ_{i<j} d_ij`` over the last two axes ``(..., N, dim)``."""
    diff = p[..., :, None, :] - p[..., None, :, :]
    d = np.sqrt(np.sum(diff**2, axis=-1))
    return 0.5 * d.sum(axis=(-1, -2))


def summarize(run: Run) -> list[dict[str, float]]:
    """Summary metrics of every batch member of ``run``."""
    cfg = run.cfg
    res = run.result
    p = res.x[..., : cfg.dim]
    n = cfg.n_agents
    out = []
    for b in range(p.shape[0]):
        pf = p[b, -1]
        dsum = float(_pair_distance_sum(pf)) if n > 1 else float("nan")
        npairs = n * (n - 1) / 2
        out.append({
            "seed": float(run.seeds[b]),
            "final_C": 1.0 / dsum if n > 1 else float("nan"),
            "final_C_bar": npairs / dsum if n > 1 else float("nan"),
            "min_distance": float(np.min(res.min_distance[b])),
            "collision_samples": float(res.events["violation_samples"][b]),
            "switch_time": float(run.switch_time[b]),
        })
    return out
