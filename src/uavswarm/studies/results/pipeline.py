"""Run every experiment of a profile, write the figures, ``summary.json`` (every number the
results page quotes) and ``results.md`` (rendered from that summary by :mod:`.report`)."""

from __future__ import annotations

import json
import math
import shutil
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.config import load_scenario
from uavswarm.io import sections as doc_sections
from uavswarm.studies.results.common import Profile
from uavswarm.studies.results.report import render_results
from uavswarm.studies.results.steps import DEFAULT_WORKERS, STEPS, RunState
from uavswarm.studies.results.verdicts import THRESHOLDS, verdicts


def jsonable(x: Any) -> Any:
    """``x`` with NumPy values made JSON values (non-finite floats -> ``None``)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        if np.iscomplexobj(x):
            return {"re": jsonable(x.real), "im": jsonable(x.imag)}
        return jsonable(x.tolist())
    if isinstance(x, np.bool_ | bool):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, complex | np.complexfloating):
        return {"re": float(x.real), "im": float(x.imag)}
    return x


def _version() -> str:
    from uavswarm.sweep.spec import package_version

    return package_version()


def _setup(prof: Profile) -> dict[str, Any]:
    """The configuration values the results page quotes (from the presets as run)."""
    def cfg(preset: str) -> Any:
        return load_scenario(preset=preset, overrides=prof.base_sets(1.0))

    cr, cl, ms = cfg("paper-cruise"), cfg("paper-cluster"), cfg("paper-mission")
    return {
        "cruise": {"n_agents": cr.n_agents, "Tc": cr.time.Tc, "n_sub": cr.time.n_sub,
                   "c": cr.cruise.c, "law": cr.cruise.law, "params": cr.cruise.law_kwargs(),
                   "s_band": cr.metrics.s_band, "hf_cutoff": cr.metrics.hf_cutoff},
        "cluster": {"n_agents": cl.n_agents, "k": cl.cluster.k, "k_a": cl.field.k_a,
                    "side": cl.initial.side, "settle_band": cl.metrics.settle_band,
                    "d_s": cl.field.d_s, "Tc": cl.time.Tc},
        "mission": {"n_agents": ms.n_agents, "side": ms.initial.side,
                    "start_distance": float(np.linalg.norm(np.asarray(ms.initial.center)
                                                           - np.asarray(ms.field.p_o))),
                    "switch": ms.mission.switch, "r_switch": ms.r_switch,
                    "law": ms.cruise.law, "schedule": ms.field.schedule, "rule": ms.field.rule,
                    "cluster_radius": ms.metrics.cluster_radius, "d_s": ms.field.d_s,
                    "k": ms.cluster.k, "k_a": ms.field.k_a, "Tc": ms.time.Tc},
    }


def run_all(out: str | Path, profile: str = "full", seeds: int | None = None,
            workers: int | None = None, progress: bool = True, console: Any = None,
            command: str = "") -> dict[str, Any]:
    """Run every experiment of ``profile`` (the :data:`~.steps.STEPS`), write the figures,
    ``summary.json`` and ``results.md`` under ``out``; return the summary."""
    from uavswarm.sim.summary import SETTLED_MIN_WINDOW

    prof = Profile.make(profile, seeds)
    if prof.seeds < 2:
        raise ValueError("--seeds must be at least 2 (paired intervals need two seeds)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    state = RunState(prof, out, workers, {"setup": _setup(prof)})
    try:
        timings = run_steps(state, progress, console)
    finally:
        state.close()
    s = state.summary
    s["claims"] = verdicts(s)
    s["meta"] = {"profile": asdict(prof), "command": command, "elapsed_s":
                 round(time.perf_counter() - t0, 1), "step_seconds": timings,
                 "workers": workers if workers is not None else DEFAULT_WORKERS,
                 "figures": state.figs, "thresholds": THRESHOLDS,
                 "settled_min_window": SETTLED_MIN_WINDOW, "version": _version()}
    summary = jsonable(s)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    (out / "results.md").write_text(render_results(summary, img_prefix=""))
    return summary


def run_steps(state: RunState, progress: bool = True, console: Any = None) -> dict[str, float]:
    """Run every step of :data:`~.steps.STEPS` on ``state`` in order under a progress bar;
    returns the seconds each took, by name."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    timings: dict[str, float] = {}
    cols = (TextColumn("[bold]{task.description}"), BarColumn(bar_width=24),
            MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*cols, console=console, disable=not progress, transient=False) as bar:
        task = bar.add_task("figures", total=len(STEPS))
        for name, fn in STEPS:
            bar.update(task, description=name)
            t1 = time.perf_counter()
            fn(state)
            timings[name] = round(time.perf_counter() - t1, 2)
            bar.advance(task)
        bar.update(task, description="done")
    return timings


def write_docs(figs_dir: str | Path, docs_dir: str | Path = "docs") -> Path:
    """Copy the figures of a finished run to ``docs/img/results`` and write
    ``docs/results.md`` from its ``summary.json``."""
    figs_dir, docs_dir = Path(figs_dir), Path(docs_dir)
    summary = json.loads((figs_dir / "summary.json").read_text())
    img = docs_dir / "img" / "results"
    img.mkdir(parents=True, exist_ok=True)
    for name in summary["meta"]["figures"].values():
        shutil.copy2(figs_dir / name, img / name)
    shutil.copy2(figs_dir / "summary.json", img / "summary.json")
    path = docs_dir / "results.md"
    kept = doc_sections.sections(path.read_text()) if path.exists() else []
    path.write_text(doc_sections.compose(render_results(summary, img_prefix="img/results/"),
                                         kept))  # sections other commands own are kept
    return path
