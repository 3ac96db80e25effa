"""``uavswarm run``: a scenario's run, its results written under the ``--out`` rule
(:mod:`uavswarm.io.outdir`: nothing is written unless the run finishes, every file appears by
rename, no file uavswarm did not write is replaced)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import tomli_w
import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from uavswarm.cli.guard import (
    EXIT_FAILED,
    EXIT_STRICT,
    check_terminated,
    console,
    err_console,
    escape,
    fail,
    plain,
    warn,
)
from uavswarm.config import ConfigError, Scenario, load_scenario

PLUGIN_HELP = ("import MODULE first (it registers reaching laws, plants, stages, baselines, "
               "metrics, ...), repeatable")


def load_cli_plugins(modules: list[str] | None) -> list[str]:
    """Import the entry-point plug-ins and the ``--plugin`` modules; exit 2 if one fails."""
    from uavswarm.config.plugins import PluginError, load_for_cli

    try:
        return load_for_cli(modules)
    except PluginError as e:
        fail(f"--plugin: {e}")
    return []


def _collision_line(per_seed: list[dict[str, Any]], d_s: float) -> str | None:
    """``None`` when no UAVs came closer than ``d_s``; else one line saying how often."""
    hit = [r for r in per_seed if (r.get("collision_samples") or 0) > 0]
    if not hit:
        return None
    first = min(r["first_collision_time"] for r in hit)
    worst = min(r["min_distance"] for r in hit)
    seeds = "" if len(per_seed) == 1 else f" in {len(hit)} of {len(per_seed)} seeds"
    return (f"collisions{seeds}: UAVs came closer than d_s = {d_s:g} m in "
            f"{sum(int(r['collision_samples']) for r in hit)} control samples (first at "
            f"t = {first:g} s, closest {worst:.3g} m); see metrics.json collision_samples")



def _simulate_with_progress(cfg: Scenario, seed_list: list[int], quiet: bool,
                            stream_to: Path | None) -> Any:
    """``run_scenario`` under a rich progress bar on stderr (polled for SIGTERM)."""
    from uavswarm.sim.mission import run_scenario

    total = cfg.n_steps + 1
    every = max(1, total // 200)
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                  TextColumn("{task.percentage:>5.1f}%"), TimeElapsedColumn(),
                  TextColumn("eta"), TimeRemainingColumn(), console=err_console,
                  disable=quiet, transient=False) as bar:
        task = bar.add_task(escape(f"{cfg.name} ({cfg.stage}, N={cfg.n_agents}, "
                                   f"{len(seed_list)} seed{'s' * (len(seed_list) > 1)})"),
                            total=total)

        def progress(k: int) -> None:
            check_terminated()
            if k % every == 0 or k == total - 1:
                bar.update(task, completed=k + 1)

        # a diverging loop is caught by the engine (non-finite state), not by warnings
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            return run_scenario(cfg, seed_list, progress=progress, stream_to=stream_to)


def run(
    file: Annotated[Path | None, typer.Argument(help="scenario TOML file")] = None,
    preset: Annotated[str | None, typer.Option(help="preset name (see `uavswarm presets`)")]
    = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override: key=value "
                                                   "(TOML value), repeatable")] = None,
    out: Annotated[str, typer.Option(help="results directory: new, empty, or written by an "
                                     "earlier run (docs/cli.md, 'The --out rule')")] = "out",
    seeds: Annotated[int, typer.Option(min=1, max=1_000_000, help="run this many seeds (seed, "
                                       "seed+1, ...) as one batch")] = 1,
    trajectory: Annotated[bool | None, typer.Option(help="write trajectory (default: on for "
                                                    "up to 16 seeds)")] = None,
    plots: Annotated[bool | None, typer.Option(help="write plots (default: output.plots)")]
    = None,
    force: Annotated[bool, typer.Option(help="write into a directory holding other files "
                                        "(beside them; they are never replaced)")] = False,
    strict: Annotated[bool, typer.Option(help="exit with code 3 if UAVs collided (closer "
                                         "than field.d_s); the results are still written")]
    = False,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
    plugin: Annotated[list[str] | None, typer.Option(
        "--plugin", help=PLUGIN_HELP)] = None,
    report: Annotated[bool, typer.Option(help="also write report.html (`uavswarm report`)")]
    = False,
) -> None:
    """Run a scenario; write trajectory, metrics.json, config.toml and plots into --out."""
    from uavswarm.io.outdir import check_out_text, claim
    from uavswarm.sim.engine import SimulationError

    if file is None and preset is None:
        fail("give a scenario FILE or --preset NAME (see `uavswarm presets`)")
    load_cli_plugins(plugin)
    out_path = check_out_text(out)
    cfg = load_scenario(file, preset, set_ or [], plugins=plugin or [])
    seed_list = [cfg.seed + i for i in range(seeds)]
    want_traj = trajectory if trajectory is not None else len(seed_list) <= 16
    stream = want_traj and cfg.streams(len(seed_list))
    too_big = cfg.resource_error(len(seed_list), stream)
    if too_big is not None:
        raise ConfigError(f"{too_big} (with {len(seed_list)} seeds)")
    target = claim(out_path, force=force)
    staging = target.staging
    assert staging is not None
    try:
        result = _simulate_with_progress(cfg, seed_list, quiet,
                                         staging / ".record.zarr" if stream else None)
        body, per_seed = _write_results(cfg, result, seed_list, staging, want_traj, stream,
                                        plots if plots is not None else cfg.output.plots,
                                        report, out_path)
        check_terminated()
        written = target.publish()
    except SimulationError as e:
        target.abandon()
        fail(f"simulation stopped: {e}; nothing was written", code=EXIT_FAILED)
    except BaseException:
        target.abandon()
        raise
    print_metrics(body if len(seed_list) == 1 else body["mean"], title=f"{cfg.name} metrics"
                   + ("" if len(seed_list) == 1 else f" (mean of {len(seed_list)} seeds)"))
    console.print(f"wrote {', '.join(p.name for p in written)} to {out_path}/", markup=False,
                  highlight=False)
    collided = _collision_line(per_seed, cfg.field.d_s)
    if collided is not None:
        warn(collided)
        if strict:
            raise typer.Exit(EXIT_STRICT)


def _write_run_report(ds: Any, staging: Path, out: Path) -> None:
    """``report.html`` of a finished run, from its in-memory record and staged files."""
    from uavswarm.io.trajectory import atomic_write_text
    from uavswarm.viz.report import render, run_page
    from uavswarm.viz.source import view_of

    metrics = json.loads((staging / "metrics.json").read_text())
    page = run_page(view_of(ds, out), metrics, (staging / "config.toml").read_text())
    atomic_write_text(staging / "report.html", render(page))


def _write_results(cfg: Scenario, result: Any, seed_list: list[int], staging: Path,
                   want_traj: bool, stream: bool, want_plots: bool, report: bool = False,
                   out: Path | None = None
                   ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Write metrics.json, config.toml, the trajectory, the plots and (``report``)
    report.html into ``staging``."""
    import shutil

    from uavswarm.io.trajectory import full_record, to_dataset, write_dataset
    from uavswarm.sim.summary import aggregate, encode_metrics, summarize

    per_seed = summarize(result)
    head = {"scenario": cfg.name, "stage": cfg.stage, "plant": result.plant.name,
            "backend": result.backend}
    if len(seed_list) == 1:
        body: dict[str, Any] = {**head, **per_seed[0]}
    else:
        body = {**head, "seeds": seed_list, **aggregate(per_seed), "per_seed": per_seed}
    (staging / "metrics.json").write_text(json.dumps(encode_metrics(body), indent=2) + "\n")
    (staging / "config.toml").write_text(tomli_w.dumps(rerun_config(cfg)))
    # the in-memory record (every sample, or every keep_every-th one when streamed)
    ds = to_dataset(result) if want_plots or report or (want_traj and not stream) else None
    if want_traj:
        if stream:
            write_dataset(to_dataset(full_record(result)), staging, "zarr")
            shutil.rmtree(staging / ".record.zarr")
        else:
            assert ds is not None  # built above for an in-memory trajectory
            write_dataset(ds, staging, cfg.output.format)
    if want_plots:
        from uavswarm.viz.plots import save_run_plots

        assert ds is not None  # built above for the plots
        save_run_plots(ds, staging)
    if report:
        _write_run_report(ds, staging, out if out is not None else staging)
    return body, per_seed


def rerun_config(cfg: Scenario) -> dict[str, Any]:
    """``cfg`` as a TOML table that reruns it exactly: ``inf`` and ``nan`` as TOML writes them,
    keys that are ``None`` (defaults) left out, and the law and baseline parameters resolved
    (every value written, not only the overridden ones)."""
    from uavswarm.control.baselines import baselines

    def clean(v: Any) -> Any:
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items() if x is not None}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        return v

    data = cfg.model_dump()
    data["cruise"]["law_params"] = cfg.cruise.law_kwargs()
    data["baseline"]["params"] = baselines[cfg.baseline.name].params(
        **cfg.baseline.params).model_dump()
    return clean(data)


def print_metrics(m: dict[str, Any], title: str) -> None:
    table = Table(title=plain(title), show_header=True)
    table.add_column("metric")
    table.add_column("value", justify="right")
    for k, v in m.items():
        if k in ("scenario", "stage", "plant", "backend"):
            continue
        if isinstance(v, float):
            table.add_row(plain(k), f"{v:.6g}")
        elif v is None:
            table.add_row(plain(k), "—")
        elif isinstance(v, int | str):
            table.add_row(plain(k), plain(v))
    console.print(table)

