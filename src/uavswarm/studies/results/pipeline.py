"""Run every experiment of a profile, write the figures, ``summary.json`` (every number the
results page quotes) and ``results.md`` (rendered from that summary by :mod:`.report`)."""

from __future__ import annotations

import json
import math
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.config import load_scenario
from uavswarm.io import sections as doc_sections
from uavswarm.stats import mean_ci
from uavswarm.studies.results import claim1, claim2, claim3, claim4
from uavswarm.studies.results import plots as P
from uavswarm.studies.results.common import Profile
from uavswarm.studies.results.convergence import dt_convergence
from uavswarm.studies.results.report import render_results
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


def _strip(d: dict[str, Any], drop: tuple[str, ...]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if k not in drop}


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
    """Run every experiment of ``profile``, write the figures, ``summary.json`` and
    ``results.md`` under ``out``; return the summary."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from uavswarm.sim.summary import SETTLED_MIN_WINDOW
    from uavswarm.sweep.run import open_client

    prof = Profile.make(profile, seeds)
    if prof.seeds < 2:
        raise ValueError("--seeds must be at least 2 (paired intervals need two seeds)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    s: dict[str, Any] = {"setup": _setup(prof)}
    figs: dict[str, str] = {}
    steps: list[tuple[str, Callable[[], None]]] = []
    state: dict[str, Any] = {}
    sweeps = out / "sweeps"

    def step(name: str) -> Callable[[Callable[[], None]], Callable[[], None]]:
        def deco(fn: Callable[[], None]) -> Callable[[], None]:
            steps.append((name, fn))
            return fn
        return deco

    @step("Fig. 4 forces")
    def _f4() -> None:
        r = claim3.forces_vs_distance()
        s["fig4"] = {"spot": r["spot"], "params": r["params"]}
        figs["fig4"] = P.save_fig(P.plot_fig4(r), out / "fig4_forces.png")

    @step("Fig. 5 reaching laws")
    def _f5() -> None:
        r = claim1.reaching_comparison()
        cont = claim1.continuous_reaching(prof.fig5_s0)
        s["fig5"] = {"s0": r["s0"], "Tc": r["Tc"], "s_band": r["s_band"], "continuous": cont,
                     "laws": {k: _strip(v, ("s", "s_sampled")) for k, v in r["laws"].items()}}
        figs["fig5"] = P.save_fig(P.plot_fig5(r, cont), out / "fig5_reaching.png")

    @step("Table 2")
    def _t2() -> None:
        s["table2"] = claim3.segment_tables()

    @step("Prop. 1 (a) linear modes")
    def _p1a() -> None:
        lin = {sch: claim2.prop1_linear(sch, seed=0, n_agents=prof.n_agents)
               for sch in ("fixed", "segmented")}
        s.setdefault("prop1", {})["linear"] = {
            k: _strip(v, ("radius", "participation", "participation_slowest", "eigenvalues"))
            for k, v in lin.items()}
        s["prop1"]["kick_linear_check"] = claim2.kick_linear_check("fixed", prof)
        figs["prop1_linear"] = P.save_fig(P.plot_prop1_linear(lin), out / "prop1_linear.png")

    @step("cluster of Dask workers")
    def _client() -> None:
        state["ctx"] = open_client(workers=workers if workers is not None else 2)
        state["client"] = state["ctx"].__enter__()

    @step("Prop. 1 (b) kick simulations")
    def _p1b() -> None:
        kick = claim2.prop1_kick(state["client"], prof)
        s.setdefault("prop1", {})["kick"] = _strip(kick, ("raw",))
        figs["prop1_kick"] = P.save_fig(P.plot_prop1_kick(kick), out / "prop1_kick.png")

    @step("cruise stage runs")
    def _cr() -> None:
        cr = claim1.cruise_runs(prof)
        s["chattering"] = claim1.chattering_summary(cr, prof.cruise_duration / 2)
        figs["cruise"] = P.save_fig(P.plot_cruise(cr), out / "cruise.png")

    @step("cluster stage runs")
    def _cl() -> None:
        cl = claim3.cluster_runs(prof)
        s["cluster"] = {sch: {m: mean_ci(r[m]) for m in claim3.CLUSTER_METRICS}
                        for sch, r in cl["schedules"].items()}
        figs["cluster"] = P.save_fig(P.plot_cluster(cl), out / "cluster.png")

    @step("mission runs")
    def _ms() -> None:
        ms = claim4.mission_runs(prof)
        s["mission"] = {"switch_time_seed0": float(ms["switch_time"][0]),
                        "cluster_radius": ms["cluster_radius"], "d_s": ms["d_s"]}
        figs["mission"] = P.save_fig(P.plot_mission(ms), out / "mission.png")

    @step("Monte-Carlo sweeps")
    def _mc() -> None:
        c = state["client"]
        s["monte_carlo"] = {"cruise": claim1.monte_carlo(c, sweeps, prof),
                            "cluster": claim3.monte_carlo(c, sweeps, prof),
                            "mission": claim4.monte_carlo(c, sweeps, prof)}

    @step("regime-map sweeps")
    def _maps() -> None:
        c = state["client"]
        maps = {"claim1": claim1.regime_map(c, sweeps, prof),
                "claim2": claim2.regime_map(c, prof),
                "claim3": claim3.regime_map(c, sweeps, prof),
                "claim4": claim4.regime_map(c, sweeps, prof, s["mission"]["cluster_radius"])}
        s["maps"] = maps
        figs["maps"] = P.save_fig(P.plot_maps(maps), out / "regime_maps.png")

    @step("dt convergence")
    def _dt() -> None:
        if prof.dt_check:
            s["dt_convergence"] = dt_convergence(prof)

    cols = (TextColumn("[bold]{task.description}"), BarColumn(bar_width=24),
            MofNCompleteColumn(), TimeElapsedColumn())
    try:
        with Progress(*cols, console=console, disable=not progress, transient=False) as bar:
            task = bar.add_task("figures", total=len(steps))
            for name, fn in steps:
                bar.update(task, description=name)
                t1 = time.perf_counter()
                fn()
                timings[name] = round(time.perf_counter() - t1, 2)
                bar.advance(task)
            bar.update(task, description="done")
    finally:
        if "ctx" in state:
            state["ctx"].__exit__(None, None, None)
    s["claims"] = verdicts(s)
    s["meta"] = {"profile": asdict(prof), "command": command, "elapsed_s":
                 round(time.perf_counter() - t0, 1), "step_seconds": timings,
                 "workers": workers if workers is not None else 2, "figures": figs,
                 "thresholds": THRESHOLDS, "settled_min_window": SETTLED_MIN_WINDOW,
                 "version": _version()}
    summary = jsonable(s)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    (out / "results.md").write_text(render_results(summary, img_prefix=""))
    return summary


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
