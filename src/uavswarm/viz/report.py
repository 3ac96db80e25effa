"""``uavswarm report``: one self-contained interactive HTML file of a run.

The page holds a playable view of the swarm (plotly frames, a time slider and Play/Pause), the
time series ``C``, ``C̄``, minimum distance, ``|s|`` and ``a_cmd`` of UAVs picked in the legend,
the metrics table, the full config and the provenance (version, git revision, seed).
plotly.js is inlined once (``include_plotlyjs=True`` on the first figure), so the file opens
with no network.  Sweep and ``compare`` directories get their own pages
(:mod:`uavswarm.viz.report_studies`); :func:`build_report` picks by what the directory holds.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.viz.page import FigureHtml, Page, Section, Table, fmt, render
from uavswarm.viz.plots import clustering_subset, pair_distance_sum_curve, subset_pair_distance_sum
from uavswarm.viz.report_studies import compare_page, sweep_page
from uavswarm.viz.source import RunView, follow, frame_samples, open_view, switch_time

Array = np.ndarray

MAX_UAVS_SHOWN = 500
"""The swarm view draws at most this many UAVs (an even stride over the agents)."""
MAX_SELECTABLE = 20
"""``|s|`` and ``a_cmd`` traces for at most this many UAVs (three shown, the rest in the legend)."""
MAX_CURVE_SAMPLES = 600
STAGE_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c")
COLOUR_NAMES = ("blue", "orange", "green")


# ------------------------------------------------------------------------------ one run
def swarm_figure(view: RunView, n_frames: int) -> tuple[Any, int, str]:
    """Playable x-y view: UAV markers coloured by stage, the target and the ``d_0`` ring; one
    plotly frame per selected sample, the axis window following the swarm."""
    import plotly.graph_objects as go

    t = view.t
    idx = frame_samples(t, n_frames)
    shown = np.unique(np.linspace(0, view.n - 1, min(view.n, MAX_UAVS_SHOWN)).round()
                      .astype(int))
    stage = view.stage_index()
    names = view.stage_names()
    target = view.p_o[:2]
    c_s, half_w, pts = follow(view, idx, lambda p: p[shown, :2])
    d0 = float(view.cfg["field"]["d0"])
    ang = np.linspace(0, 2 * np.pi, 90)
    hover = [f"UAV {i}" for i in shown]

    def uavs(f: int) -> Any:
        k = idx[f]
        return go.Scatter(x=pts[f][:, 0], y=pts[f][:, 1], mode="markers", text=hover,
                          name="UAVs", marker={"size": 7 if shown.size <= 100 else 4,
                                               "color": STAGE_COLOURS[stage[k] % 3]})

    def ranges(f: int) -> dict[str, Any]:
        c, h = c_s[f], half_w[f]
        return {"xaxis": {"range": [c[0] - h, c[0] + h]},
                "yaxis": {"range": [c[1] - h, c[1] + h]}}

    def label(k: int) -> str:
        return f"{t[k]:.2f} s, {names[stage[k]]}"

    fig = go.Figure(
        data=[uavs(0),
              go.Scatter(x=[target[0]], y=[target[1]], mode="markers", name="target p_O",
                         marker={"symbol": "star", "size": 16, "color": "gold",
                                 "line": {"color": "black", "width": 1}}),
              go.Scatter(x=target[0] + d0 * np.cos(ang), y=target[1] + d0 * np.sin(ang),
                         mode="lines", name=f"d_0 = {d0:g} m",
                         line={"dash": "dash", "color": "grey", "width": 1})],
        frames=[go.Frame(data=[uavs(f)], traces=[0], name=str(f), layout=ranges(f))
                for f in range(idx.size)])
    step_args = {"mode": "immediate", "frame": {"duration": 0, "redraw": True},
                 "transition": {"duration": 0}}
    fig.update_layout(
        height=720, width=820, margin={"l": 60, "r": 20, "t": 40, "b": 40},
        xaxis={"title": {"text": "x [m]"}, **ranges(0)["xaxis"]},
        yaxis={"title": {"text": "y [m]"}, "scaleanchor": "x", "scaleratio": 1,
               **ranges(0)["yaxis"]},
        legend={"orientation": "h", "y": 1.06},
        updatemenus=[{"type": "buttons", "direction": "left", "x": 0.0, "y": -0.08,
                      "xanchor": "left", "showactive": False, "buttons": [
                          {"label": "Play", "method": "animate",
                           "args": [None, {"mode": "immediate", "fromcurrent": True,
                                           "frame": {"duration": 120, "redraw": True},
                                           "transition": {"duration": 0}}]},
                          {"label": "Pause", "method": "animate",
                           "args": [[None], {"mode": "immediate",
                                             "frame": {"duration": 0, "redraw": False}}]}]}],
        sliders=[{"active": 0, "x": 0.16, "len": 0.84, "y": -0.04,
                  "currentvalue": {"prefix": "t = "},
                  "steps": [{"label": label(k), "method": "animate",
                             "args": [[str(f)], step_args]} for f, k in enumerate(idx)]}])
    note = (f"{shown.size} of {view.n} UAVs drawn (an even stride). " if shown.size < view.n
            else "") + f"{idx.size} frames over {t[idx[0]]:g}-{t[idx[-1]]:g} s; colour = stage ("
    note += ", ".join(f"{COLOUR_NAMES[j % 3]}: {n}" for j, n in enumerate(names)) + ")."
    if view.dim == 3:
        note += " x-y projection of a 3-D run."
    return fig, idx.size, note


def _curve_samples(t: Array) -> Array:
    return np.unique(np.linspace(0, t.size - 1, min(t.size, MAX_CURVE_SAMPLES)).round()
                     .astype(int))


def signals_figure(view: RunView) -> tuple[Any, str]:
    """Stacked time series: ``C``, ``C̄``, min distance with ``d_s``, and ``|s|`` and
    ``a_cmd,x`` of up to :data:`MAX_SELECTABLE` UAVs (toggled in the legend)."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    ds, t = view.ds, view.t
    ks = _curve_samples(t)
    sub = clustering_subset(view.n)
    pos = ds["position"].isel(time=ks)
    p = np.asarray((pos if sub is None else pos.isel(agent=sub)).values, dtype=float)
    if sub is None:
        dsum, how = pair_distance_sum_curve(p)
    else:
        dsum, how = subset_pair_distance_sum(p, view.n)
    rows = ["C = 1/Σ d_ij [1/m]", "C̄ = 1/mean d_ij [1/m]", "min d_ij [m]"]
    has_s, has_a = "s" in ds, "a_cmd" in ds
    rows += ["|s| [m/s]"] * has_s + ["a_cmd,x [m/s²]"] * has_a
    fig = make_subplots(rows=len(rows), cols=1, shared_xaxes=True, vertical_spacing=0.04)
    tk = t[ks]
    fig.add_trace(go.Scatter(x=tk, y=1 / dsum, name="C" + how, line={"color": "#1f77b4"}),
                  1, 1)
    fig.add_trace(go.Scatter(x=tk, y=view.n * (view.n - 1) / 2 / dsum, name="C̄" + how,
                             line={"color": "#d62728"}), 2, 1)
    fig.add_trace(go.Scatter(x=t, y=np.asarray(ds["min_distance"].values, float),
                             name="min d_ij", line={"color": "black", "width": 1}), 3, 1)
    d_s = float(view.cfg["field"]["d_s"])
    fig.add_hline(y=d_s, line={"color": "crimson", "dash": "dash"}, row=3, col=1,
                  annotation_text=f"d_s = {d_s:g} m")
    agents = np.unique(np.linspace(0, view.n - 1, min(view.n, MAX_SELECTABLE)).round()
                       .astype(int))
    row = 4
    for name, fn in (("s", lambda v: np.linalg.norm(v, axis=-1)), ("a_cmd", lambda v: v[..., 0])):
        if name not in ds:
            continue
        vals = np.asarray(ds[name].isel(time=ks, agent=agents).values, dtype=float)
        vals = fn(vals)
        for j, a in enumerate(agents):
            fig.add_trace(go.Scatter(x=tk, y=vals[:, j], name=f"UAV {a}", legendgroup=f"u{a}",
                                     showlegend=(row == 4), line={"width": 1},
                                     visible=True if j < 3 else "legendonly"), row, 1)
        row += 1
    for r, title in enumerate(rows, start=1):
        fig.update_yaxes(title_text=title, row=r, col=1, title_font={"size": 11})
    fig.update_yaxes(type="log", row=1, col=1)
    fig.update_yaxes(type="log", row=2, col=1)
    fig.update_xaxes(title_text="time [s]", row=len(rows), col=1)
    ts = switch_time(view)
    if ts is not None:
        fig.add_vline(x=ts, line={"color": "grey", "dash": "dot"})
    fig.update_layout(height=220 * len(rows), margin={"l": 70, "r": 20, "t": 30, "b": 40},
                      legend={"title": {"text": "click to show/hide"}})
    note = ("C and C̄ from every "
            f"{max(1, int(np.ceil(t.size / ks.size)))}-th recorded sample{how}. ")
    if has_s or has_a:
        note += (f"|s| and a_cmd,x of {agents.size} UAVs ({', '.join(map(str, agents[:3]))} "
                 "shown; click a legend entry to show or hide a UAV).")
    return fig, note


def _metrics_table(m: dict[str, Any], seed: int) -> Table:
    if "mean" in m:
        ci = m.get("ci95", {})
        mine: dict[str, Any] = next(
            (r for r in m.get("per_seed", []) if r.get("seed") == seed), {})
        rows = [[k, fmt(mine.get(k)), fmt(v),
                 "—" if not ci.get(k) else f"[{fmt(ci[k][0])}, {fmt(ci[k][1])}]"]
                for k, v in m["mean"].items()]
        return Table(["metric", f"seed {seed}", f"mean of {m.get('n_seeds', '?')} seeds",
                      "95 % interval"], rows)
    return Table(["metric", "value"], [[k, fmt(v)] for k, v in m.items()
                                       if k not in ("scenario", "stage")])


def run_lead(view: RunView, m: dict[str, Any] | None) -> list[str]:
    """Sentences computed from the run's numbers."""
    t = view.t
    cfg = view.cfg
    lines = [f"{cfg['stage']} run, N = {view.n} UAVs, {view.dim}-D, {t[-1] - t[0]:g} s "
             f"simulated ({t.size} recorded samples), {view.seed_label}."]
    ts = switch_time(view)
    if ts is not None:
        lines.append(f"Stage switch at t = {ts:g} s.")
    if m is not None:
        vals = m["mean"] if "mean" in m else m
        d_s = float(cfg["field"]["d_s"])
        md, col = vals.get("min_distance"), vals.get("collision_samples")
        if md is not None and col is not None:
            verdict = ("no recorded sample" if col == 0
                       else f"{fmt(col)} recorded samples" + (" (mean over seeds)"
                                                               if "mean" in m else ""))
            lines.append(f"Minimum pairwise distance {fmt(md)} m against d_s = {d_s:g} m: "
                         f"{verdict} below d_s.")
    return lines


def run_page(view: RunView, metrics: dict[str, Any] | None, config_text: str,
             n_frames: int = 120) -> Page:
    """The report page of one run."""
    html = FigureHtml()
    swarm, frames, snote = swarm_figure(view, n_frames)
    sig, signote = signals_figure(view)
    sections = [Section("swarm", "Swarm", html(swarm, "swarm"), frames, note=snote),
                Section("signals", "Signals", html(sig, "signals"), note=signote)]
    if metrics is not None:
        sections.append(Section("metrics", "Metrics (metrics.json)",
                                table=_metrics_table(metrics, view.seed)))
    sections.append(Section("config", "Config", pre=config_text))
    a = view.ds.attrs
    prov = [("scenario", view.cfg["name"]), ("seed", str(view.seed)),
            ("seeds in the result", json.dumps(view.seeds)),
            ("uavswarm version", str(a.get("uavswarm_version", "unknown"))),
            ("git revision", str(a.get("git_revision", "unknown"))),
            ("run created", str(a.get("created", "unknown"))), ("results", str(view.path))]
    return Page(f"uavswarm report: {view.cfg['name']}", run_lead(view, metrics), sections, prov)


# ------------------------------------------------------------------------------ entry
def results_kind(path: Path) -> str:
    """``"compare"``, ``"sweep"`` or ``"run"``: what a results directory holds."""
    if path.is_dir() and (path / "compare.json").is_file():
        return "compare"
    if path.is_dir() and (path / "sweep.json").is_file():
        return "sweep"
    return "run"


def build_report(results: Path, seed: int | None = None, n_frames: int = 120) -> tuple[str, str]:
    """The HTML report of a run, sweep or compare directory, and which kind it was."""
    kind = results_kind(results)
    if kind == "compare":
        return render(compare_page(results)), kind
    if kind == "sweep":
        return render(sweep_page(results)), kind
    view = open_view(results, seed)
    metrics, config_text = _run_files(results, view)
    return render(run_page(view, metrics, config_text, n_frames)), kind


def _run_files(results: Path, view: RunView) -> tuple[dict[str, Any] | None, str]:
    d = results if results.is_dir() and not results.name.endswith(".zarr") else results.parent
    m = json.loads((d / "metrics.json").read_text()) if (d / "metrics.json").is_file() else None
    if (d / "config.toml").is_file():
        return m, (d / "config.toml").read_text()
    return m, json.dumps(view.cfg, indent=2)
