"""One run of a results directory, opened for viewing (animation, report).

:func:`open_view` opens ``trajectory.nc`` or a streamed ``trajectory.zarr`` lazily, picks one
seed of a batch, and :class:`RunView` hands out what a frame needs: the times of the frames,
the positions of a block of frames read chunk by chunk (a 10⁵-UAV Zarr record is never loaded
whole), the stage of each sample and the view window that follows the swarm.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from uavswarm.io.trajectory import open_trajectory

Array = np.ndarray

STAGE_NAMES = {"cruise": "cruise", "cluster": "cluster", "apf": "APF", "baseline": "baseline"}


class ViewError(ValueError):
    """A results path or option that cannot be viewed (message names the fix)."""


@dataclass
class RunView:
    """One seed of a recorded run.  ``ds`` holds no ``seed`` dimension."""

    ds: xr.Dataset
    cfg: dict[str, Any]
    seed: int
    seeds: list[int]
    path: Path

    @property
    def t(self) -> Array:
        return self.ds["time"].values

    @property
    def n(self) -> int:
        return int(self.ds.sizes["agent"])

    @property
    def dim(self) -> int:
        return int(self.ds.sizes["axis"])

    @property
    def p_o(self) -> Array:
        return np.asarray(self.cfg["field"]["p_o"], dtype=float)

    @property
    def seed_label(self) -> str:
        """``"seed K"``, with ``" (i of M seeds)"`` when the result holds a batch."""
        return f"seed {self.seed}" + (
            f" ({self.seeds.index(self.seed) + 1} of {len(self.seeds)} seeds)"
            if len(self.seeds) > 1 else "")

    def stage_names(self) -> list[str]:
        stages = self.ds.attrs.get("stages", self.cfg["stage"]).split(",")
        return [STAGE_NAMES.get(s, s) for s in stages]

    def stage_index(self) -> Array:
        """Stage index of every recorded sample (0 = the first stage)."""
        if "stage" in self.ds:
            return np.asarray(self.ds["stage"].values, dtype=int)
        return np.zeros(self.t.size, dtype=int)

    def positions(self, idx: Array) -> Iterator[tuple[int, Array]]:
        """``(k, p (N, dim))`` for every sample index ``k`` of ``idx`` (increasing), read one
        storage chunk of samples at a time."""
        var = self.ds["position"]
        chunks = var.chunks
        if chunks is None:
            block = max(1, int(2e8 // max(1, self.n * self.dim * 8)))  # ~200 MB per read
            edges = np.arange(0, self.t.size + block, block)
        else:
            edges = np.concatenate([[0], np.cumsum(chunks[0])])
        idx = np.asarray(idx)
        for lo, hi in itertools.pairwise(edges):
            sel = idx[(idx >= lo) & (idx < hi)]
            if sel.size == 0:
                continue
            block_p = np.asarray(var.isel(time=sel).values, dtype=float)
            for j, k in enumerate(sel):
                yield int(k), block_p[j]

    def headings(self, idx: Array) -> Array | None:
        """Heading angle ``θ (len(idx), N)`` of the x-y motion, or None in 3-D."""
        if "heading" in self.ds:
            return np.asarray(self.ds["heading"].isel(time=idx).values, dtype=float)
        if self.dim == 2 and "velocity" in self.ds:
            v = np.asarray(self.ds["velocity"].isel(time=idx).values, dtype=float)
            return np.arctan2(v[..., 1], v[..., 0])
        return None


def open_view(results: str | Path, seed: int | None = None) -> RunView:
    """Open a results directory (or a trajectory file) and select seed ``seed`` (default: the
    first seed of the run)."""
    path = Path(results)
    try:
        ds = open_trajectory(path)
    except FileNotFoundError as e:
        raise ViewError(f"{e}; give a directory written by `uavswarm run` (with its "
                        "trajectory) or a trajectory file") from None
    except (OSError, ValueError) as e:
        raise ViewError(f"{results}: not a uavswarm trajectory ({e})") from None
    if "config" not in ds.attrs or "position" not in ds:
        raise ViewError(f"{results}: not a uavswarm trajectory (no config attribute or "
                        "position variable)")
    return view_of(ds, path, seed)


def view_of(ds: xr.Dataset, path: Path, seed: int | None = None) -> RunView:
    """The view of seed ``seed`` (default: the first) of a trajectory Dataset."""
    cfg = json.loads(ds.attrs["config"])
    seeds = [int(s) for s in json.loads(ds.attrs.get("seeds", f"[{cfg.get('seed', 0)}]"))]
    if "seed" in ds.dims:
        seeds = [int(s) for s in ds["seed"].values]
    pick = seeds[0] if seed is None else seed
    if pick not in seeds:
        raise ViewError(f"--seed {seed}: not in this result (its seeds: "
                        f"{_ranges(seeds)}); pick one of them")
    if "seed" in ds.dims:
        pos = seeds.index(pick)
        sw = json.loads(ds.attrs.get("switch_time", "[]"))
        ds = ds.isel(seed=pos)
        ds.attrs = {**ds.attrs, "switch_time": json.dumps(sw[pos:pos + 1])}
    return RunView(ds=ds, cfg=cfg, seed=pick, seeds=seeds, path=path)


def _ranges(seeds: list[int]) -> str:
    if len(seeds) <= 6:
        return ", ".join(map(str, seeds))
    return f"{seeds[0]}, {seeds[1]}, ..., {seeds[-1]}"


def switch_time(view: RunView) -> float | None:
    vals = json.loads(view.ds.attrs.get("switch_time", "[]"))
    return float(vals[0]) if vals and vals[0] is not None else None


def frame_samples(t: Array, n_frames: int) -> Array:
    """Indices of at most ``n_frames`` recorded samples, evenly spaced in time, first and last
    included."""
    if n_frames < 2 or t.size <= n_frames:
        return np.arange(t.size) if n_frames >= 2 else np.array([t.size - 1])
    want = np.linspace(t[0], t[-1], n_frames)
    return np.unique(np.clip(np.searchsorted(t, want), 0, t.size - 1))


def view_windows(centres: Array, half: Array, t: Array) -> tuple[Array, Array]:
    """Smoothed window centre ``(F, 2)`` and half-width ``(F,)`` of a view that follows the
    swarm, at frame times ``t (F,)``: ``w_k = w_{k-1} + a (h_k - w_{k-1})`` forward and backward
    (zero lag), ``a = 1 - exp(-Δt/τ)`` with ``τ`` 1 % of the animated time span, so the
    smoothing does not depend on the number of frames."""
    dt = float(np.mean(np.diff(t))) if t.size > 1 else 1.0
    tau = max((t[-1] - t[0]) / 100, 1e-12) if t.size > 1 else 1.0
    smooth = 1.0 - np.exp(-dt / tau)

    def filt(x: Array) -> Array:
        y = np.array(x, dtype=float)
        for k in range(1, len(y)):
            y[k] = y[k - 1] + smooth * (y[k] - y[k - 1])
        for k in range(len(y) - 2, -1, -1):
            y[k] = y[k + 1] + smooth * (y[k] - y[k + 1])
        return y

    return filt(centres), filt(half)


def swarm_box(p: Array, target: Array) -> tuple[Array, float]:
    """Centre and half-width of a square holding the central 99 % of the UAVs of ``p (N, 2)``
    (all of them up to 200 UAVs) and the target."""
    lo, hi = (np.percentile(p, [0.5, 99.5], axis=0) if p.shape[0] > 200
              else (p.min(axis=0), p.max(axis=0)))
    lo, hi = np.minimum(lo, target), np.maximum(hi, target)
    return (lo + hi) / 2, float(max(hi - lo) / 2)


def follow(view: RunView, idx: Array, keep: Callable[[Array], Any], margin: float = 1.15,
           min_half: float = 2.0) -> tuple[Array, Array, list[Any]]:
    """Window centres ``(F, 2)`` and half-widths ``(F,)`` of a view that follows the swarm and
    the target through the frames ``idx`` (smoothed by :func:`view_windows`, widened where
    needed so that every window still holds its frame's box, times ``margin``, at least
    ``min_half``), and ``keep(p)`` of every frame's positions ``p (N, dim)``."""
    target = view.p_o[:2]
    centres, halves, kept = [], [], []
    for _, p in view.positions(idx):
        c, h = swarm_box(p[:, :2], target)
        centres.append(c)
        halves.append(h)
        kept.append(keep(p))
    raw_c, raw_h = np.array(centres), np.array(halves)
    cen, half = view_windows(raw_c, raw_h, view.t[idx])
    need = np.abs(raw_c - cen).max(axis=1) + raw_h
    return cen, np.maximum(np.maximum(half, need) * margin, min_half), kept
