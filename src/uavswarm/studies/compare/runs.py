"""Running a comparison: :func:`run_compare` runs (or resumes) the sweep of a
:class:`~uavswarm.studies.compare.selection.Selection` and writes its tables and plots.

Files under ``--out``: ``sweep/`` (the sweep engine's results and trajectories),
``compare_sweep.toml`` (``uavswarm sweep DIR/compare_sweep.toml --out DIR/sweep`` reruns exactly
the same cases; a rerun of ``compare`` skips the finished ones), ``comparison.csv`` (long:
scenario, method, metric, n, mean, 95 % interval, status, reason), ``per_seed.csv``,
``comparison.md``, ``overlay_<scenario>.png`` and ``compare.json`` (timings, selection)."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uavswarm.config import ConfigError
from uavswarm.studies.compare.analysis import SWEEP_DIR, analyse
from uavswarm.studies.compare.cases import build_sweep
from uavswarm.studies.compare.markdown import report_markdown
from uavswarm.studies.compare.plots import plots
from uavswarm.studies.compare.selection import Selection

__all__ = ["PER_SEED_COLUMNS", "CompareReport", "run_compare", "write_tables"]

PER_SEED_COLUMNS = ("scenario", "method", "seed", "status", "fail_reasons", "error")
"""The leading columns of ``per_seed.csv`` (then every ``metric.*`` column)."""
TABLE_FILES = ("comparison.csv", "comparison.md", "per_seed.csv", "compare_sweep.toml",
               "compare.json")
"""The files every comparison writes besides its plots, in the order they are reported."""


@dataclass
class CompareReport:
    """What :func:`run_compare` did: seconds in the sweep and in all, the sweep engine's
    summary line, the number of cases and the files written."""

    seconds_sweep: float
    seconds_total: float
    sweep_line: str
    cases: int
    files: list[Path]


def write_tables(out: Path, df: Any, table: Any, sel: Selection) -> None:
    """``per_seed.csv`` (the rows of ``df``, sorted by scenario, method, seed),
    ``comparison.csv`` (the long ``table``) and ``comparison.md``."""
    keep = [*PER_SEED_COLUMNS, *[c for c in df.columns if c.startswith("metric.")]]
    df[[c for c in keep if c in df.columns]].sort_values(["scenario", "method", "seed"]).to_csv(
        out / "per_seed.csv", index=False)
    table.to_csv(out / "comparison.csv", index=False)
    (out / "comparison.md").write_text(report_markdown(table, sel))


def run_compare(sel: Selection, out: str | Path, *, workers: int | None = None,
                progress: bool = True) -> CompareReport:
    """Run (or resume) the comparison ``sel`` into ``out`` and write the tables and plots (see
    the module docstring); everything is validated before anything is written."""
    from uavswarm.sweep.run import run_sweep

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {str(out)!r} is a file; give a directory")
    t0 = time.perf_counter()
    sweep = build_sweep(sel)
    rep = run_sweep(sweep, out / SWEEP_DIR, workers=workers, progress=progress)
    t1 = time.perf_counter()
    (out / "compare_sweep.toml").write_text(sweep.text)
    df, table, series = analyse(out, sel)
    write_tables(out, df, table, sel)
    figs = plots(series, sel, out)
    t2 = time.perf_counter()
    meta = {"methods": sel.methods, "scenarios": sel.scenarios, "seeds": sel.seeds,
            "metrics": sel.metrics, "cases": len(sweep.cases), "seconds_sweep": t1 - t0,
            "seconds_total": t2 - t0, "sweep": rep.line(), "workers": workers}
    (out / "compare.json").write_text(json.dumps(meta, indent=1))
    files = [out / n for n in TABLE_FILES] + figs
    return CompareReport(t1 - t0, t2 - t0, rep.line(), len(sweep.cases), files)
