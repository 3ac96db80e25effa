"""The final formation, zoomed in: discs of diameter ``d_s`` and the segment edges as rings.

Two discs of diameter ``d_s`` overlap exactly when their UAVs are closer than ``d_s``, so an
overlap is a safety violation one can see.  The rings are the edges of the repulsion-coefficient
schedule's segments (the distances where ``η(d)`` changes piece), drawn about the UAV nearest
the swarm's centre: the neighbours inside a ring feel that segment's coefficient.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.collections import EllipseCollection
from matplotlib.figure import Figure

from uavswarm.viz.axes import axes3d
from uavswarm.viz.dataset import one_seed, run_config, seed_suffix

Array = np.ndarray

MAX_DISCS = 5000
"""Above this many UAVs only the central :data:`MAX_DISCS` (nearest the centre) are drawn."""


def segment_edges(cfg: dict) -> Array:
    """Edges ``e_k`` of the run's coefficient schedule, ``d_0`` last (empty if it cannot be
    rebuilt from the config)."""
    from uavswarm.config import FieldConfig
    from uavswarm.fields import make_schedule

    try:
        f = FieldConfig.model_validate(cfg["field"])
        sch = make_schedule(f.schedule, eta0=f.eta0, d_s=f.d_s, d0=f.d0, n=f.n_segments,
                            rule=f.rule, table=f.table)
    except (ValueError, KeyError, TypeError):
        return np.array([])
    return np.asarray(sch.edges, dtype=float)


def plot_formation(ds: xr.Dataset) -> Figure:
    """The last recorded snapshot, zoomed to the swarm: UAVs, ``d_s`` discs, the schedule's
    segment edges as rings about the central UAV, the target."""
    import matplotlib.pyplot as plt

    ds = one_seed(ds)
    cfg = run_config(ds)
    p = np.asarray(ds["position"].isel(time=-1).values, dtype=float)
    t_end = float(ds["time"].values[-1])
    n, dim = p.shape
    d_s = float(cfg["field"]["d_s"])
    fig = plt.figure(figsize=(7, 6.5))
    title = f"final formation at t = {t_end:g} s, N = {n}{seed_suffix(ds)}"
    p_o = np.asarray(cfg["field"]["p_o"], dtype=float)
    if dim == 3:
        ax = axes3d(fig, 1, 1, 1)
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=8, color="tab:blue", label="UAV")
        ax.plot(*p_o, "*", color="gold", mec="k", ms=14, ls="none", label="target $p_O$")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8)
        fig.tight_layout()
        return fig
    ax = fig.add_subplot(1, 1, 1)
    centre = p.mean(axis=0)
    r = np.linalg.norm(p - centre, axis=1)
    keep = np.argsort(r)[:MAX_DISCS]
    q = p[keep]
    discs = EllipseCollection(np.full(len(q), d_s), np.full(len(q), d_s), np.zeros(len(q)),
                              units="xy", offsets=q, offset_transform=ax.transData,
                              facecolors=(0.86, 0.08, 0.24, 0.15), edgecolors="crimson",
                              linewidths=0.6)
    ax.add_collection(discs)
    ax.plot(q[:, 0], q[:, 1], ".", color="k", ms=3, label="UAV")
    ax.plot([], [], "o", mfc=(0.86, 0.08, 0.24, 0.15), mec="crimson", ls="none",
            label=f"disc of diameter $d_s$ = {d_s:g} m (overlap: closer than $d_s$)")
    c = q[0]
    edges = segment_edges(cfg)
    for j, e in enumerate(edges):
        last = j == len(edges) - 1
        ax.add_patch(plt.Circle(tuple(c), e, fill=False, lw=0.8, color="0.5" if last else
                                "tab:green", ls="--" if last else "-", alpha=0.8, label=(
                                    f"$d_0$ = {e:g} m" if last else
                                    "segment edges of η(d) about the central UAV"
                                    if j == 0 else None)))
    ax.plot(*p_o[:2], "*", color="gold", mec="k", ms=14, ls="none", label="target $p_O$")
    half = max(float(np.max(np.abs(q - centre))) * 1.15, 4 * d_s)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    shown = "" if len(q) == n else f" ({len(q)} central UAVs drawn)"
    ax.set_title(title + shown, fontsize=10)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.85)
    fig.tight_layout()
    return fig
