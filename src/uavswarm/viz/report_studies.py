"""Report pages of a sweep directory (``uavswarm sweep``) and a ``compare`` directory.

A sweep page holds the table of every metric per group (mean and 95 % interval) and, per swept
parameter, a plot of a metric (picked in a menu) against that parameter, one line per
combination of the other parameters.  A compare page holds, per scenario, the table of metrics
by method with PASS/FAIL and a bar chart of a picked metric by method.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.viz.page import FigureHtml, Page, Section, Table, fmt

PASS_COLOUR, FAIL_COLOUR = "#1f77b4", "#d62728"


def _interval(mean: float, lo: float, hi: float) -> str:
    s = fmt(mean)
    if np.isfinite(lo) and np.isfinite(hi):
        s += f" [{fmt(lo)}, {fmt(hi)}]"
    return s


def _menu(labels: list[str], n_traces: list[int]) -> list[dict[str, Any]]:
    """A dropdown that shows the traces of one label at a time (``n_traces[i]`` traces each,
    in order)."""
    total = sum(n_traces)
    buttons, start = [], 0
    for lab, k in zip(labels, n_traces, strict=True):
        vis = [False] * total
        vis[start:start + k] = [True] * k
        buttons.append({"label": lab, "method": "update",
                        "args": [{"visible": vis}, {"yaxis": {"title": {"text": lab}}}]})
        start += k
    return [{"buttons": buttons, "direction": "down", "x": 0.0, "y": 1.15, "xanchor": "left",
             "showactive": True}]


def _first_visible(n_traces: list[int]) -> list[bool]:
    return [True] * n_traces[0] + [False] * (sum(n_traces) - n_traces[0])


# ------------------------------------------------------------------------------ sweep
def sweep_page(out: Path) -> Page:
    """The report page of a sweep output directory."""
    import plotly.graph_objects as go

    from uavswarm.sweep.store import read_manifest, sweep_status, sweep_table

    man = read_manifest(out)
    axes: list[str] = man["axes"]
    st = sweep_status(out)
    long = sweep_table(out)
    metrics = sorted(m for m in long["metric"].unique() if m) if len(long) else []
    html = FigureHtml()
    sections = []
    if len(long):
        keys = axes or []
        groups = long.groupby(keys, sort=True, dropna=False) if keys else [((), long)]
        rows = []
        for gkey, g in groups:
            gkey = gkey if isinstance(gkey, tuple) else (gkey,)
            by = g.set_index("metric")
            n_ok = int(by["n"].max()) if len(by) else 0
            rows.append([*map(str, gkey), str(n_ok), str(int(by["failed"].iloc[0]))]
                        + [_interval(by.loc[m, "mean"], by.loc[m, "ci95_lo"],
                                     by.loc[m, "ci95_hi"]) if m in by.index else "—"
                           for m in metrics])
        sections.append(Section(
            "table", "Table: mean [95 % interval] per group", table=Table(
                [*keys, "n (max)", "failed", *metrics], rows),
            note="Student-t 95 % intervals over the finite values of each group's seeds."))
    for ax_key in axes:
        others = [a for a in axes if a != ax_key]
        fig = go.Figure()
        counts = []
        for m in metrics:
            sub = long[long["metric"] == m]
            parts = sub.groupby(others, sort=True, dropna=False) if others else [((), sub)]
            k = 0
            for okey, g in parts:
                okey = okey if isinstance(okey, tuple) else (okey,)
                g = g.sort_values(ax_key)
                name = ", ".join(f"{a} = {v}" for a, v in zip(others, okey, strict=True)) or m
                y = g["mean"].to_numpy(float)
                fig.add_trace(go.Scatter(
                    x=[str(v) if isinstance(v, str) else v for v in g[ax_key]], y=y,
                    mode="lines+markers", name=name, error_y={
                        "type": "data", "symmetric": False,
                        "array": np.nan_to_num(g["ci95_hi"].to_numpy(float) - y),
                        "arrayminus": np.nan_to_num(y - g["ci95_lo"].to_numpy(float))}))
                k += 1
            counts.append(k)
        if not counts:
            continue
        for tr, vis in zip(fig.data, _first_visible(counts), strict=True):
            tr.visible = vis
        fig.update_layout(height=440, updatemenus=_menu(metrics, counts),
                          xaxis={"title": {"text": ax_key}},
                          yaxis={"title": {"text": metrics[0]}},
                          margin={"l": 70, "r": 20, "t": 70, "b": 50})
        sections.append(Section(f"axis-{ax_key}", f"Metrics against {ax_key}",
                                html(fig, f"axis-{ax_key}"),
                                note="Pick the metric in the menu; error bars: 95 % interval."))
    sections.append(Section("sweep-file", "Sweep file", pre=man.get("sweep_toml", "")))
    lead = [f"Sweep {man['name']!r}: {st.line()}; axes: {', '.join(axes) or 'none'}; "
            f"{len(metrics)} metrics."]
    prov = [("sweep", str(man["name"])), ("uavswarm version of the sweep",
                                          str(man.get("uavswarm_version", "unknown"))),
            ("results", str(out))]
    return Page(f"uavswarm sweep report: {man['name']}", lead, sections, prov)


# ------------------------------------------------------------------------------ compare
def compare_page(out: Path) -> Page:
    """The report page of a ``uavswarm compare`` output directory."""
    import pandas as pd
    import plotly.graph_objects as go

    from uavswarm.studies.compare import method_table, metric_table

    methods_by_key = method_table()
    meta = json.loads((out / "compare.json").read_text())
    table = pd.read_csv(out / "comparison.csv")
    labels = {k: lab + (f" [{unit}]" if unit else "")
              for k, lab, unit, _ in (m.row() for m in metric_table().values())}
    html = FigureHtml()
    sections = []
    lead = [f"{meta['cases']} cases ({len(meta['methods'])} methods, "
            f"{len(meta['scenarios'])} scenarios, {meta['seeds']} seeds); {meta['sweep']}."]
    for s in meta["scenarios"]:
        sc = table[table["scenario"] == s]
        if sc.empty:
            continue
        methods = [m for m in meta["methods"] if m in set(sc["method"])]
        status = {m: sc[sc["method"] == m].iloc[0] for m in methods}
        head = ["metric", *[methods_by_key[m].label if m in methods_by_key else m for m in methods]]
        rows = [["status", *[("FAIL" if status[m]["status"] == "FAIL"
                              else f"PASS ({int(status[m]['seeds'])} seeds)") for m in methods]]]
        fails = [f"{m}: {status[m]['fail_reason']}" for m in methods
                 if status[m]["status"] == "FAIL"]
        keys = [k for k in labels if (sc[sc["metric"] == k]["n"] > 0).any()]
        for k in keys:
            r = sc[sc["metric"] == k].set_index("method")
            rows.append([labels[k], *[_interval(r.loc[m, "mean"], r.loc[m, "ci95_lo"],
                                                r.loc[m, "ci95_hi"]) if r.loc[m, "n"] else "—"
                                      for m in methods]])
        sections.append(Section(f"table-{s}", f"{s}: metrics by method", table=Table(head, rows),
                                note="mean [95 % interval] over seeds"
                                     + ("; failures: " + "; ".join(fails) if fails else "")))
        fig = go.Figure()
        for k in keys:
            r = sc[sc["metric"] == k].set_index("method").loc[methods]
            y = r["mean"].to_numpy(float)
            fig.add_trace(go.Bar(
                x=head[1:], y=y, name=labels[k],
                marker={"color": [FAIL_COLOUR if r.loc[m, "status"] == "FAIL" else PASS_COLOUR
                                  for m in methods]},
                error_y={"type": "data", "symmetric": False,
                         "array": np.nan_to_num(r["ci95_hi"].to_numpy(float) - y),
                         "arrayminus": np.nan_to_num(y - r["ci95_lo"].to_numpy(float))}))
        if keys:
            counts = [1] * len(keys)
            for tr, vis in zip(fig.data, _first_visible(counts), strict=True):
                tr.visible = vis
            fig.update_layout(height=420, updatemenus=_menu([labels[k] for k in keys], counts),
                              yaxis={"title": {"text": labels[keys[0]]}}, showlegend=False,
                              margin={"l": 70, "r": 20, "t": 70, "b": 80})
            sections.append(Section(f"bars-{s}", f"{s}: a metric by method",
                                    html(fig, f"bars-{s}"),
                                    note="blue: PASS, red: FAIL; error bars: 95 % interval. "
                                         "Pick the metric in the menu."))
    md = out / "comparison.md"
    if md.is_file():
        sections.append(Section("markdown", "comparison.md", pre=md.read_text()))
    prov = [("methods", ", ".join(meta["methods"])), ("scenarios", ", ".join(meta["scenarios"])),
            ("seeds", str(meta["seeds"])), ("results", str(out))]
    return Page("uavswarm compare report", lead, sections, prov)
