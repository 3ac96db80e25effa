"""``uavswarm animate``: an MP4 (or GIF) of a recorded run.

Frames are rendered one at a time with matplotlib and piped to the ffmpeg binary that
``imageio-ffmpeg`` ships (matplotlib's ``FFMpegWriter``; no system ffmpeg needed).  Each frame
shows the UAVs with their headings and short trails, coloured by stage, the target, the ``d_0``
ring and ``d_s`` discs once the view has zoomed in, the simulated time, and two insets --
``C̄(t)`` and the minimum pairwise distance -- with a cursor.  The view follows the swarm (and
the target), so it zooms from the cruise to the settled cluster.  Above :data:`MAX_MARKERS`
UAVs a frame is a density image (UAVs per pixel) instead of markers, and positions are read
one storage chunk at a time, so a streamed 10⁵-UAV Zarr record is never loaded whole.

Two passes over the frames: the first computes the view windows and the ``C̄`` curve, the
second draws.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FFMpegWriter
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.text import Text

from uavswarm import metrics
from uavswarm.viz.outfile import MARKER, add_gif_comment
from uavswarm.viz.plots import clustering_subset, subset_pair_distance_sum
from uavswarm.viz.source import RunView, follow, frame_samples, switch_time

Array = np.ndarray

MAX_MARKERS = 2000
"""Above this many UAVs a frame draws a density image instead of markers and trails."""
STAGE_COLOURS = ("tab:blue", "tab:orange", "tab:green")
DENSITY_BINS = 320
MARGIN = 1.15  # the window's half-width over the swarm's
MIN_HALF = 2.0  # m, the narrowest window's half-width
TRAIL_POINTS = 40  # at most this many recorded samples per trail
TRAIL_VALUES = 4e6  # at most this many UAV positions held for the trails (64 MB in 2-D)


@dataclass(frozen=True)
class AnimationInfo:
    """What was written: the file, its frame count and duration (read back from the file)."""

    path: Path
    frames: int
    seconds: float
    simulated: tuple[float, float]
    density: bool


def ffmpeg_path() -> str:
    """The ffmpeg binary of ``imageio-ffmpeg``, set as matplotlib's ``animation.ffmpeg_path``."""
    import imageio_ffmpeg

    exe = imageio_ffmpeg.get_ffmpeg_exe()
    matplotlib.rcParams["animation.ffmpeg_path"] = exe
    return exe


def probe(path: Path) -> tuple[int, float]:
    """Frame count and duration [s] of a video file, counted by decoding it with ffmpeg."""
    import imageio_ffmpeg

    frames, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    return int(frames), float(secs)


def _first_pass(view: RunView, idx: Array) -> tuple[Array, Array, Array]:
    """Window centres ``(F, 2)``, half-widths ``(F,)`` and ``C̄`` at the frames ``(F,)``."""
    sub = clustering_subset(view.n)
    cen, half, kept = follow(view, idx, lambda p: p if sub is None else p[sub],
                             MARGIN, MIN_HALF)
    q = np.stack(kept)
    dsum = (metrics.pair_distance_sum(q) if sub is None
            else subset_pair_distance_sum(q, view.n)[0])
    return cen, half, view.n * (view.n - 1) / 2 / dsum


def _trail_samples(t: Array, n: int, budget: float = TRAIL_VALUES) -> Array:
    """Recorded samples kept for the trails: every ``s``-th, ``s`` the smallest stride that
    keeps ``len(t) / s * n`` positions within ``budget``."""
    stride = max(1, int(np.ceil(t.size * n / budget)))
    return np.unique(np.append(np.arange(0, t.size, stride), t.size - 1))


def _trails(p_tr: Array, t_tr: Array, t_k: float, p_k: Array, trail: float) -> Array:
    """Segments ``(N, m, 2)`` of every UAV's path over the last ``trail`` seconds up to
    ``t_k``, from the kept samples ``p_tr (S, N, ≥2)`` at ``t_tr`` and ending at ``p_k``."""
    k0, k1 = np.searchsorted(t_tr, [t_k - trail, t_k])
    ks = np.unique(np.linspace(k0, max(k0, k1 - 1), TRAIL_POINTS).round().astype(int))
    ks = ks[(ks < t_tr.size) & (t_tr[np.minimum(ks, t_tr.size - 1)] <= t_k)]
    pts = np.concatenate([p_tr[ks, :, :2], p_k[None, :, :2]], axis=0)
    return np.transpose(pts, (1, 0, 2))


Window = tuple[float, float, float, float]
"""The view window of a frame, ``(x0, x1, y0, y1)``."""
FrameDraw = Callable[[int, int, Array, Window, float], None]
"""Updates the swarm's artists for frame ``f`` at recorded sample ``k`` with positions ``p``,
the window and its half-width ``h``."""


@dataclass
class _Stage:
    """The figure's artists that every frame updates, whatever draws the swarm."""

    fig: Figure
    ax: Axes
    ring: Circle
    stamp: Text
    cursors: list[Line2D]
    handles: list[Artist]


def _insets(ax_c: Axes, ax_d: Axes, view: RunView, t_f: Array, c_bar: Array,
            d_s: float) -> list[Line2D]:
    """The ``C̄(t)`` and minimum-distance insets with the stage switch; their time cursors."""
    t = view.t
    min_d = np.asarray(view.ds["min_distance"].values, dtype=float)
    ax_c.plot(t_f, c_bar, color="tab:purple", lw=1.2)
    if np.nanmax(c_bar) > 10 * np.nanmin(c_bar):
        ax_c.set_yscale("log")
    est = "" if clustering_subset(view.n) is None else " (estimated)"
    ax_c.set_title("$\\bar C$ = 1/mean $d_{ij}$ [1/m]" + est, fontsize=9)
    ax_c.set_xlabel("time [s]", fontsize=8)
    ax_d.plot(t, min_d, color="k", lw=0.9, label="min $d_{ij}$")
    ax_d.axhline(d_s, color="crimson", ls="--", lw=0.9, label=f"$d_s$ = {d_s:g} m")
    ax_d.set_ylim(bottom=0)
    ax_d.set_title("minimum pairwise distance [m]", fontsize=9)
    ax_d.set_xlabel("time [s]", fontsize=8)
    ax_d.legend(fontsize=7, loc="upper right")
    ts = switch_time(view)
    for a in (ax_c, ax_d):
        a.tick_params(labelsize=7)
        if ts is not None:
            a.axvline(ts, color="0.5", ls=":", lw=1)
    return [a.axvline(t_f[0], color="tab:red", lw=1.2) for a in (ax_c, ax_d)]


def _stage(view: RunView, idx: Array, c_bar: Array, dpi: int, density: bool) -> _Stage:
    """The figure: the swarm axes (target, ``d_0`` ring, time stamp) and the two insets."""
    cfg = view.cfg
    d_s, d0 = float(cfg["field"]["d_s"]), float(cfg["field"]["d0"])
    target = view.p_o[:2]
    fig = plt.figure(figsize=(10, 6), dpi=dpi)
    ax = fig.add_axes((0.07, 0.08, 0.516, 0.86))
    ax_c = fig.add_axes((0.69, 0.58, 0.29, 0.34))
    ax_d = fig.add_axes((0.69, 0.10, 0.29, 0.34))
    proj = " (x-y projection of a 3-D run)" if view.dim == 3 else ""
    ax.set_xlabel("x [m]" + proj)
    ax.set_ylabel("y [m]")
    what = f"density of {view.n} UAVs" if density else f"N = {view.n}"
    ax.set_title(f"{cfg['name']}: {what}, {view.seed_label}", fontsize=10)
    cursors = _insets(ax_c, ax_d, view, view.t[idx], c_bar, d_s)
    (tgt,) = ax.plot(*target, "*", color="gold", mec="k", ms=14, zorder=5, label="target $p_O$")
    ring = plt.Circle(tuple(target), d0, fill=False, ls="--", color="0.45", lw=1,
                      label=f"$d_0$ = {d0:g} m")
    ax.add_patch(ring)
    stamp = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=10,
                    bbox={"fc": "white", "ec": "0.7", "alpha": 0.85})
    return _Stage(fig, ax, ring, stamp, cursors, [tgt, ring])


def _density_layer(st: _Stage) -> FrameDraw:
    """A log-scaled image of UAVs per pixel over the window (:data:`DENSITY_BINS` bins a side)."""
    image = st.ax.imshow(np.zeros((DENSITY_BINS, DENSITY_BINS)), origin="lower",
                         cmap="magma_r", norm=LogNorm(vmin=1, vmax=10), interpolation="nearest",
                         extent=(0, 1, 0, 1), zorder=1)
    st.fig.colorbar(image, ax=st.ax, fraction=0.04, pad=0.01).set_label("UAVs per pixel",
                                                                         fontsize=8)
    norm = cast(LogNorm, image.norm)

    def draw(f: int, k: int, p: Array, w: Window, h: float) -> None:
        x0, x1, y0, y1 = w
        hist, _, _ = np.histogram2d(p[:, 0], p[:, 1], bins=DENSITY_BINS,
                                    range=[[x0, x1], [y0, y1]])
        image.set_data(np.ma.masked_equal(hist.T, 0))
        image.set_extent(w)
        norm.vmax = max(2.0, float(hist.max()))
        image.changed()

    return draw


def _marker_layer(st: _Stage, view: RunView, idx: Array, trail: float) -> FrameDraw:
    """UAV markers coloured by stage, heading arrows, ``d_s`` discs and trails of the last
    ``trail`` seconds; their legend entries are appended to ``st.handles``."""
    ax, t = st.ax, view.t
    d_s = float(view.cfg["field"]["d_s"])
    stage = view.stage_index()
    k_tr = _trail_samples(t, view.n)
    t_tr = t[k_tr]
    p_tr = np.asarray(view.ds["position"].isel(time=k_tr).values, dtype=float)
    p0 = p_tr[0]
    theta = view.headings(idx)
    trails = LineCollection([], colors="0.55", linewidths=0.8, alpha=0.7, zorder=2)
    ax.add_collection(trails)
    discs = EllipseCollection(np.full(view.n, d_s), np.full(view.n, d_s), np.zeros(view.n),
                              units="xy", offsets=p0[:, :2],
                              offset_transform=ax.transData, facecolors="none",
                              edgecolors="crimson", linewidths=0.6, zorder=3)
    ax.add_collection(discs)
    dots = ax.scatter(p0[:, 0], p0[:, 1], s=18 if view.n <= 200 else 4,
                      zorder=4, edgecolors="none")
    arrows = None
    if theta is not None:
        arrows = ax.quiver(p0[:, 0], p0[:, 1], np.cos(theta[0]),
                           np.sin(theta[0]), angles="xy", scale_units="width", scale=28,
                           width=0.003, color="0.15", zorder=4)
    for j, name in enumerate(view.stage_names()):
        st.handles.append(ax.scatter([], [], s=18, color=STAGE_COLOURS[j % 3],
                                     label=f"UAV, {name} stage"))
    st.handles.append(plt.Line2D([], [], color="crimson", marker="o", mfc="none", ls="none",
                                 label=f"disc of diameter $d_s$ = {d_s:g} m"))

    def draw(f: int, k: int, p: Array, w: Window, h: float) -> None:
        colour = STAGE_COLOURS[stage[k] % 3]
        dots.set_offsets(p[:, :2])
        dots.set_color(colour)
        discs.set_offsets(p[:, :2])
        discs.set_visible(h < 30 * d_s)
        trails.set_segments(list(_trails(p_tr, t_tr, t[k], p, trail)) if trail > 0 else [])
        if arrows is not None and theta is not None:
            arrows.set_offsets(p[:, :2])
            arrows.set_UVC(np.cos(theta[f]), np.sin(theta[f]))

    return draw


def _write_frames(st: _Stage, draw: FrameDraw, view: RunView, idx: Array, cen: Array,
                  half: Array, writer: FFMpegWriter, out: Path, dpi: int,
                  tick: Callable[[], None]) -> None:
    """The second pass: move the window, redraw the swarm and the stamp, grab every frame."""
    t = view.t
    stage = view.stage_index()
    stages = view.stage_names()
    d0 = float(view.cfg["field"]["d0"])
    with writer.saving(st.fig, str(out), dpi):
        for f, (k, p) in enumerate(view.positions(idx)):
            c, h = cen[f], half[f]
            w = (c[0] - h, c[0] + h, c[1] - h, c[1] + h)
            st.ax.set_xlim(w[0], w[1])
            st.ax.set_ylim(w[2], w[3])
            st.ring.set_visible(h < 8 * d0)
            draw(f, k, p, w, h)
            st.stamp.set_text(f"t = {t[k]:7.2f} s   {stages[stage[k]]} stage\n"
                              f"view {2 * h:.3g} m across")
            for cur in st.cursors:
                cur.set_xdata([t[k], t[k]])
            writer.grab_frame()
            tick()


def animate(view: RunView, out: Path, *, fps: int = 20, n_frames: int = 300,
            trail: float = 5.0, dpi: int = 100, gif: bool = False,
            progress: Callable[[int, int], None] | None = None) -> AnimationInfo:
    """Render ``view`` to ``out`` (MP4, or GIF when ``gif``); ``n_frames`` frames at most,
    evenly spaced over the simulated time, played at ``fps``."""
    ffmpeg_path()
    t = view.t
    idx = frame_samples(t, n_frames)
    total = 2 * idx.size
    done = 0

    def tick() -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    density = view.n > MAX_MARKERS
    cen, half, c_bar = _first_pass(view, idx)
    done = idx.size
    if progress is not None:
        progress(done, total)
    st = _stage(view, idx, c_bar, dpi, density)
    draw = _density_layer(st) if density else _marker_layer(st, view, idx, trail)
    st.ax.legend(handles=st.handles, loc="lower right", fontsize=7, framealpha=0.85)
    writer = FFMpegWriter(fps=fps, metadata={"comment": MARKER},
                          codec=None if gif else "h264",
                          extra_args=None if gif else ["-pix_fmt", "yuv420p", "-crf", "23"])
    out.parent.mkdir(parents=True, exist_ok=True)
    _write_frames(st, draw, view, idx, cen, half, writer, out, dpi, tick)
    plt.close(st.fig)
    if gif:
        add_gif_comment(out, MARKER)
    frames, secs = probe(out)
    return AnimationInfo(out, frames, secs, (float(t[idx[0]]), float(t[idx[-1]])), density)
