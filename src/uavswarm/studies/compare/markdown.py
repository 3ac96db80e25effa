"""The Markdown of a comparison (``comparison.md``): per scenario one table of metrics x
methods (mean [95 % interval], ``(n=k)`` when some seeds have no value, the status row with
the failure reasons), the winners among the passing methods, and the winner per metric over
all scenarios."""

from __future__ import annotations

from typing import Any

import numpy as np

from uavswarm.studies.compare.analysis import FAIL
from uavswarm.studies.compare.metrics import CompareMetric
from uavswarm.studies.compare.ranking import winners
from uavswarm.studies.compare.selection import Selection, method_table, scenario_table

__all__ = ["NO_DIRECTION", "cell", "fmt", "markdown", "metric_label", "report_markdown",
           "winner_summary"]

NO_DIRECTION = " (no direction declared: not ranked)"
"""Appended to the label of a metric that declares no better direction."""


def fmt(x: float) -> str:
    """A number for a table: 3 significant digits, ``n/a`` for a non-finite one, scientific
    below 1e-3 and from 1000."""
    if not np.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1000 or a < 1e-3:
        return f"{x:.2e}"
    return f"{x:.3g}"


def cell(r: dict[str, Any]) -> str:
    """One table cell of a summary row: ``mean [lo, hi]`` and ``(n=k)`` if values are missing."""
    if r["n"] == 0:
        return "n/a"
    s = fmt(r["mean"])
    if r["n"] > 1 and np.isfinite(r["ci95_lo"]):
        s += f" [{fmt(r['ci95_lo'])}, {fmt(r['ci95_hi'])}]"
    if r["n"] < r["seeds"]:
        s += f" (n={r['n']})"
    return s


def _esc(text: str) -> str:
    """A Markdown table cell: ``|`` escaped."""
    return text.replace("|", "\\|")


def metric_label(m: CompareMetric) -> str:
    """A metric's row label: label, ``[unit]``, ``↑``/``↓`` for its direction, or
    :data:`NO_DIRECTION` when it declares none."""
    u = f" [{m.unit}]" if m.unit else ""
    arrow = {"high": " ↑", "low": " ↓"}.get(m.better or "", "")
    return f"{m.label}{u}{arrow}" + (NO_DIRECTION if m.better is None else "")


def _scenario_table(table: Any, sel: Selection, s: str, ms: list[str]) -> list[str]:
    """The Markdown table of scenario ``s`` for methods ``ms`` and its winner line."""
    methods = method_table()
    sub = table[table["scenario"] == s]
    lines = ["| metric | " + " | ".join(_esc(methods[m].label) for m in ms) + " |",
             "|---|" + "---|" * len(ms)]
    status = []
    for m in ms:
        r = sub[sub["method"] == m].iloc[0]
        status.append(f"**{FAIL}** ({_esc(r['fail_reason'])})" if r["status"] == FAIL
                      else f"PASS ({r['seeds']} seeds)")
    lines.append("| **status** | " + " | ".join(status) + " |")
    for entry in sel.metric_entries():
        rows = sub[sub["metric"] == entry.key].set_index("method")
        if all(rows.loc[m, "n"] == 0 for m in ms):
            continue
        lines.append(f"| {_esc(metric_label(entry))} | "
                     + " | ".join(cell(rows.loc[m].to_dict()) for m in ms) + " |")
    lines.append("")
    w = winners(table, s, sel.metrics)
    best = [f"{k}: {v.text()}" for k, v in w.items() if v is not None]
    if best:
        lines += ["Best among passing methods: " + "; ".join(best) + ".", ""]
    return lines


def markdown(table: Any, sel: Selection) -> str:
    """One Markdown table per scenario (metrics x methods) plus a winner list."""
    scenarios = scenario_table()
    lines: list[str] = []
    for s in sel.scenarios:
        ms = [m for m in sel.methods if sel.runs(s, m)]
        if not ms:
            continue
        lines += [f"### `{s}` — {scenarios[s].description}", ""]
        lines += _scenario_table(table, sel, s, ms)
    return "\n".join(lines)


def winner_summary(table: Any, sel: Selection) -> list[str]:
    """Per metric: the winner in each scenario (passing methods only)."""
    per: dict[str, list[str]] = {}
    for s in sel.scenarios:
        for k, v in winners(table, s, sel.metrics).items():
            if v is not None:
                per.setdefault(k, []).append(f"{s}: {v.text()}")
    labels = {m.key: m.label for m in sel.metric_entries()}
    return [f"- **{labels[k]}** — " + "; ".join(v) for k, v in per.items()]


def report_markdown(table: Any, sel: Selection) -> str:
    """The whole ``comparison.md``: a title with the number of seeds, :func:`markdown` and the
    winner per metric (:func:`winner_summary`)."""
    return (f"# uavswarm compare ({sel.seeds} seeds)\n\n{markdown(table, sel)}\n"
            "## Winner per metric\n\n" + "\n".join(winner_summary(table, sel)) + "\n")
