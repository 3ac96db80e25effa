"""Plots of one run, from its trajectory Dataset (:func:`uavswarm.io.trajectory.to_dataset`).

All functions take a Dataset of one run (a batch is reduced to its first seed) and return a
matplotlib Figure; :func:`save_run_plots` writes the standard set as PNG files atomically.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from uavswarm import metrics
from uavswarm.viz.axes import axes3d
from uavswarm.viz.dataset import one_seed, run_config, seed_suffix
from uavswarm.viz.formation import plot_formation

Array = np.ndarray


MAX_PATHS = 400
"""At most this many UAV paths are drawn (an even stride over the agents; start and end markers
are drawn for every UAV): a Line2D per UAV made a 10⁵-UAV run's plots take minutes and GBs."""

MAX_EXACT_CLUSTERING = 2000
"""Above this many UAVs the ``C`` and ``C̄`` curves are estimated from a fixed random subset of
this many UAVs (the mean pairwise distance of a uniform subset is unbiased for the mean over all
pairs), and say so; the exact O(N²) sum takes ~5 s per recorded sample at N = 10⁵.  The values
in ``metrics.json`` stay exact."""


def _shown(n: int) -> Array:
    """Indices of the UAVs whose paths are drawn."""
    return np.unique(np.linspace(0, n - 1, min(n, MAX_PATHS)).round().astype(int))


def pair_distance_sum_curve(p: Array) -> tuple[Array, str]:
    """``Σ_{i<j} d_ij`` of every snapshot of ``p (T, N, dim)`` -- exact up to
    :data:`MAX_EXACT_CLUSTERING` UAVs, else ``N(N-1)/(m(m-1))`` times the sum over a fixed
    random subset of ``m`` UAVs -- and a label suffix saying which."""
    n = p.shape[-2]
    idx = clustering_subset(n)
    if idx is None:
        return metrics.pair_distance_sum(p), ""
    return subset_pair_distance_sum(p[..., idx, :], n)


def clustering_subset(n: int) -> Array | None:
    """The fixed UAV subset the ``C``/``C̄`` curves of an ``n``-UAV run are estimated from
    (None: exact)."""
    if n <= MAX_EXACT_CLUSTERING:
        return None
    return np.sort(np.random.default_rng(0).choice(n, MAX_EXACT_CLUSTERING, replace=False))


def subset_pair_distance_sum(q: Array, n: int) -> tuple[Array, str]:
    """``Σ_{i<j} d_ij`` of an ``n``-UAV swarm estimated from the ``m`` UAVs of ``q (T, m, dim)``:
    ``n(n-1)/(m(m-1))`` times their sum, and the label suffix saying so."""
    m = q.shape[-2]
    scale = n * (n - 1) / (m * (m - 1))
    return scale * metrics.pair_distance_sum(q), f" (estimated, {m} of {n} UAVs)"


def _paths_title(n: int) -> str:
    shown = len(_shown(n))
    return f"N = {n}" if shown == n else f"N = {n}, {shown} paths drawn"


def _draw_paths(ax: plt.Axes, p: Array, cfg: dict, ms: float) -> None:
    """Paths of the shown UAVs, start (○) and end (×) markers, the target; 2-D or 3-D axes."""
    n, dim = p.shape[1], p.shape[2]
    cmap = plt.get_cmap("viridis")
    cols = [p[..., j] for j in range(dim)]
    for i in _shown(n):
        ax.plot(*(c[:, i] for c in cols), lw=0.8, color=cmap(i / max(n - 1, 1)))
    ax.plot(*(c[0] for c in cols), "o", mfc="none", mec="k", ms=ms, ls="none", label="start")
    ax.plot(*(c[-1] for c in cols), "x", color="crimson", ms=ms, ls="none", label="end")
    p_o = cfg["field"]["p_o"]
    ax.plot(*p_o[:dim], "*", color="gold", mec="k", ms=14, ls="none", label="target $p_O$")
    if dim == 2:
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")


def _switch(ds: xr.Dataset) -> float | None:
    vals = json.loads(ds.attrs.get("switch_time", "[]"))
    return vals[0] if vals and vals[0] is not None else None


def _mark_switch(ax: plt.Axes, ds: xr.Dataset) -> None:
    ts = _switch(ds)
    if ts is not None:
        ax.axvline(ts, color="0.3", ls=":", lw=1.2, label=f"stage switch ({ts:.1f} s)")


def plot_trajectories(ds: xr.Dataset) -> Figure:
    """UAV paths with start (○) and end (×) markers, the target and ``d_0`` (3-D axes for a
    3-D run)."""
    ds = one_seed(ds)
    cfg = run_config(ds)
    p = ds["position"].values
    n, dim = p.shape[1], p.shape[2]
    fig = plt.figure(figsize=(7, 6))
    ax = axes3d(fig, 1, 1, 1) if dim == 3 else fig.add_subplot(1, 1, 1)
    _draw_paths(ax, p, cfg, 5 if n <= MAX_PATHS else 1)
    ts = _switch(ds)
    if ts is not None:
        k = int(np.searchsorted(ds["time"].values, ts))
        ax.plot(*(p[k, :, j] for j in range(dim)), ".", color="tab:orange", ms=4, ls="none",
                label="at stage switch")
    if dim == 2:
        p_o = cfg["field"]["p_o"]
        ax.add_patch(plt.Circle((p_o[0], p_o[1]), cfg["field"]["d0"], fill=False, ls="--",
                                color="0.5", label=f"$d_0$ = {cfg['field']['d0']} m"))
    ax.set_title(f"{cfg['name']}: {_paths_title(n)}, {cfg['stage']}{seed_suffix(ds)}")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def plot_clustering(ds: xr.Dataset) -> Figure:
    """Clustering metric ``C = 1/Σ d_ij`` and ``C̄ = 1/mean d_ij`` over time, each on its own
    axes (they differ by the factor ``N(N-1)/2``)."""
    ds = one_seed(ds)
    p = ds["position"].values
    t = ds["time"].values
    dsum, how = pair_distance_sum_curve(p)
    n = p.shape[1]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    ax.plot(t, 1.0 / dsum, color="tab:blue", label="$C = 1/\\sum d_{ij}$" + how)
    ax.set_ylabel("C [1/m]")
    ax2.plot(t, n * (n - 1) / 2 / dsum, color="tab:red", label="$\\bar C$ = 1/mean $d_{ij}$"
             + how)
    ax2.set_ylabel("$\\bar C$ [1/m]")
    ax2.set_xlabel("time [s]")
    for a in (ax, ax2):
        a.set_yscale("log")
        _mark_switch(a, ds)
        a.legend(loc="best", fontsize=8)
    ax.set_title(f"clustering metric{seed_suffix(ds)}")
    fig.tight_layout()
    return fig


def plot_min_distance(ds: xr.Dataset) -> Figure:
    """Minimum pairwise distance with the safety distance ``d_s``."""
    ds = one_seed(ds)
    cfg = run_config(ds)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(ds["time"], ds["min_distance"], color="k", lw=1, label="min $d_{ij}$")
    d_s = cfg["field"]["d_s"]
    ax.axhline(d_s, color="crimson", ls="--", label=f"$d_s$ = {d_s} m")
    _mark_switch(ax, ds)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("distance [m]")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    ax.set_title(f"minimum pairwise distance{seed_suffix(ds)}")
    fig.tight_layout()
    return fig


def plot_cruise_signals(ds: xr.Dataset, agents: tuple[int, ...] = (0, 1, 2)) -> Figure:
    """``a_cmd`` and ``s`` (x axis) of a few UAVs during the cruise stage."""
    ds = one_seed(ds)
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    t = ds["time"].values
    agents = tuple(a for a in agents if a < ds.sizes["agent"])
    for name, ax, unit in (("a_cmd", axes[0], "m/s²"), ("s", axes[1], "m/s")):
        if name not in ds:
            ax.text(0.5, 0.5, f"no {name} in this run", ha="center", transform=ax.transAxes)
            continue
        for a in agents:
            ax.plot(t, ds[name].values[:, a, 0], lw=0.8, label=f"UAV {a}")
        ax.set_ylabel(f"{name}$_x$ [{unit}]")
        _mark_switch(ax, ds)
    if "s" in ds:
        s = ds["s"].values
        finite = np.isfinite(s).any(axis=(1, 2))
        if finite.any():
            axes[1].set_xlim(t[0], t[finite][-1] * 1.05)
    axes[0].legend(fontsize=8, ncol=4)
    axes[0].set_title(f"cruise stage: commanded acceleration and sliding variable{seed_suffix(ds)}")
    axes[1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_overview(ds: xr.Dataset) -> Figure:
    """Four panels: paths, C̄, min distance, ``a_cmd`` -- the README picture."""
    ds = one_seed(ds)
    cfg = run_config(ds)
    p = ds["position"].values
    t = ds["time"].values
    n, dim = p.shape[1], p.shape[2]
    fig = plt.figure(figsize=(11, 8))
    ax = axes3d(fig, 2, 2, 1) if dim == 3 else fig.add_subplot(2, 2, 1)
    _draw_paths(ax, p, cfg, 4 if n <= MAX_PATHS else 1)
    ax.set_title(f"paths ({_paths_title(n)})")
    ax.legend(fontsize=7)
    dsum, how = pair_distance_sum_curve(p)
    ax = fig.add_subplot(2, 2, 2)
    ax.plot(t, n * (n - 1) / 2 / dsum)
    ax.set_yscale("log")
    ax.set_ylabel("$\\bar C$ [1/m]")
    ax.set_title("$\\bar C$ = 1/mean $d_{ij}$" + how)
    _mark_switch(ax, ds)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    ax = fig.add_subplot(2, 2, 3)
    ax.plot(t, ds["min_distance"], "k", lw=1, label="min $d_{ij}$")
    ax.axhline(cfg["field"]["d_s"], color="crimson", ls="--",
               label=f"$d_s$ = {cfg['field']['d_s']} m")
    ax.set_ylim(bottom=0)
    ax.set_ylabel("distance [m]")
    ax.set_title("minimum pairwise distance")
    _mark_switch(ax, ds)
    ax.legend(fontsize=7)
    ax.set_xlabel("time [s]")
    ax = fig.add_subplot(2, 2, 4)
    ax.set_xlabel("time [s]")
    if "a_cmd" in ds:
        for a in range(min(3, n)):
            ax.plot(t, ds["a_cmd"].values[:, a, 0], lw=0.8, label=f"UAV {a}")
        ax.set_ylabel("$a_{cmd,x}$ [m/s²]")
        ax.set_title("cruise: commanded acceleration (x)")
        ax.legend(fontsize=7)
    elif "v_cmd" in ds:
        for a in range(min(3, n)):
            ax.plot(t, ds["v_cmd"].values[:, a], lw=0.8, label=f"UAV {a}")
        ax.set_ylabel("v [m/s]")
        ax.set_title("cluster: speed command")
        ax.legend(fontsize=7)
    fig.suptitle(f"uavswarm {cfg['name']}{seed_suffix(ds)}")
    fig.tight_layout()
    return fig


PLOTS = {
    "trajectories.png": plot_trajectories,
    "formation.png": plot_formation,
    "clustering.png": plot_clustering,
    "min_distance.png": plot_min_distance,
    "cruise_signals.png": plot_cruise_signals,
    "overview.png": plot_overview,
}


def save_figure(fig: Figure, path: Path, dpi: int = 110) -> None:
    """Save ``fig`` as PNG through a temporary file and a rename."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)


def save_run_plots(ds: xr.Dataset, directory: Path) -> list[Path]:
    """Write the standard plots of a run into ``directory``."""
    out = []
    for name, fn in PLOTS.items():
        if name == "cruise_signals.png" and "a_cmd" not in ds:
            continue
        path = directory / name
        save_figure(fn(ds), path)
        out.append(path)
    return out
