"""The ``uavswarm`` command (typer + rich).

Bad input (config, flags, files) prints one line naming the field, the value and what is
allowed, and exits with code 2 (:mod:`uavswarm.errors`: every command of :data:`app` goes
through that one handler); ``--out`` follows the rule of :mod:`uavswarm.outdir`: nothing is
written unless the run finishes, every file appears by rename, and no file that uavswarm did not
write is ever replaced or deleted.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import tomli_w
import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from uavswarm import __version__
from uavswarm.config import PRESETS, ConfigError, Scenario, load_scenario, schema_rows
from uavswarm.errors import (
    EXIT_FAILED,
    EXIT_STRICT,
    App,
    check_terminated,
    err_console,
    escape,
    fail,
    plain,
    warn,
)
from uavswarm.errors import run_app as _run_app

app = App(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
          help="Simulate UAV swarms that cruise to a target and cluster there "
               "(Li et al., Drones 2025).")
console = Console()

__all__ = ["app", "err_console", "fail", "main"]


def _version(value: bool) -> None:
    if value:
        print(f"uavswarm {__version__}")
        raise typer.Exit()


PLUGIN_HELP = ("import MODULE first (it registers reaching laws, plants, baselines, metrics, "
               "...), repeatable")


def load_cli_plugins(modules: list[str] | None) -> list[str]:
    """Import the entry-point plug-ins and the ``--plugin`` modules; exit 2 if one fails."""
    from uavswarm.plugins import PluginError, load_for_cli

    try:
        return load_for_cli(modules)
    except PluginError as e:
        fail(f"--plugin: {e}")
    return []


@app.callback()
def _root(version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True, help="print the version and exit")]
        = False) -> None:
    """Simulate UAV swarms that cruise to a target and cluster there (Li et al., Drones 2025)."""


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


@app.command()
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
    from uavswarm.engine import SimulationError
    from uavswarm.mission import run_scenario
    from uavswarm.outdir import check_out_text, claim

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
    total = cfg.n_steps + 1
    every = max(1, total // 200)
    try:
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
                result = run_scenario(cfg, seed_list, progress=progress,
                                      stream_to=staging / ".record.zarr" if stream else None)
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
    _print_metrics(body if len(seed_list) == 1 else body["mean"], title=f"{cfg.name} metrics"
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
    from uavswarm.io import atomic_write_text
    from uavswarm.viz.report import render, run_page
    from uavswarm.viz.source import view_of

    metrics = json.loads((staging / "metrics.json").read_text())
    page = run_page(view_of(ds, out), metrics, (staging / "config.toml").read_text())
    atomic_write_text(staging / "report.html", render(page))


def _out_file(results: Path, out: Path | None, name: str, suffixes: tuple[str, ...],
              force: bool) -> Path:
    """``--out`` checked (default: ``name`` inside RESULTS, or next to a trajectory file)."""
    from uavswarm.viz.outfile import OutputError, check_target

    if out is None:
        base = results if results.is_dir() and not results.name.endswith(".zarr") else (
            results.parent)
        out = base / name
    try:
        return check_target(out, suffixes, force)
    except OutputError as e:
        fail(str(e))
    raise AssertionError  # unreachable: fail() exits


@app.command()
def animate(
    results: Annotated[Path, typer.Argument(help="results directory (or trajectory file)")],
    out: Annotated[Path | None, typer.Option(help="video file (default: RESULTS/swarm.mp4, "
                                             "or swarm.gif with --gif)")] = None,
    seed: Annotated[int | None, typer.Option(help="seed of a multi-seed result (default: "
                                             "its first)")] = None,
    fps: Annotated[int, typer.Option(min=1, max=120, help="frames per second")] = 20,
    frames: Annotated[int, typer.Option(min=2, help="at most this many frames, evenly spaced "
                                        "over the simulated time")] = 300,
    trail: Annotated[float, typer.Option(min=0, help="trail length [simulated s]")] = 5.0,
    dpi: Annotated[int, typer.Option(min=20, max=400, help="pixels per inch of the 10x6-inch "
                                     "frame")] = 100,
    gif: Annotated[bool, typer.Option(help="write a GIF instead of an MP4")] = False,
    force: Annotated[bool, typer.Option(help="replace an existing --out file that uavswarm "
                                        "did not write")] = False,
    quiet: Annotated[bool, typer.Option(help="no progress bar")] = False,
) -> None:
    """Animate a run: UAVs with headings and trails, the target, C̄ and min distance."""
    from uavswarm.viz.animate import animate as render_video
    from uavswarm.viz.outfile import staged
    from uavswarm.viz.source import ViewError, open_view

    suffix = ".gif" if gif else ".mp4"
    if out is not None and out.suffix.lower() in (".gif", ".mp4") and out.suffix != suffix:
        fail(f"--out {str(out)!r}: a {out.suffix} file needs "
             f"{'--gif' if out.suffix.lower() == '.gif' else 'no --gif'}")
    try:
        view = open_view(results, seed)
    except ViewError as e:
        fail(str(e))
    target = _out_file(results, out, f"swarm{suffix}", (suffix,), force)
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), TextColumn(
            "{task.completed}/{task.total}"), TimeElapsedColumn(), console=err_console,
            disable=quiet) as bar:
        task = bar.add_task(escape(f"animate {view.cfg['name']} (N={view.n})"), total=None)

        def progress(k: int, total: int) -> None:
            bar.update(task, completed=k, total=total)

        with staged(target) as tmp:
            info = render_video(view, tmp, fps=fps, n_frames=frames, trail=trail, dpi=dpi,
                                gif=gif, progress=progress)
    console.print(f"wrote {target}: {info.frames} frames, {info.seconds:.2f} s at {fps} fps, "
                  f"simulated {info.simulated[0]:g}-{info.simulated[1]:g} s"
                  + (" (density view)" if info.density else ""), markup=False, highlight=False)


@app.command("report")
def report_cmd(
    results: Annotated[Path, typer.Argument(help="results directory of a run, a sweep or a "
                                            "compare (or a trajectory file)")],
    out: Annotated[Path | None, typer.Option(help="HTML file (default: RESULTS/report.html)")]
    = None,
    seed: Annotated[int | None, typer.Option(help="seed of a multi-seed run (default: its "
                                             "first)")] = None,
    frames: Annotated[int, typer.Option(min=2, help="frames of the swarm view")] = 120,
    force: Annotated[bool, typer.Option(help="replace an existing --out file that uavswarm "
                                        "did not write")] = False,
) -> None:
    """Write one self-contained interactive HTML report (no network needed to view it)."""
    from uavswarm.viz.outfile import staged
    from uavswarm.viz.report import build_report
    from uavswarm.viz.source import ViewError

    if not results.exists():
        fail(f"{results}: no such file or directory; give a results directory")
    target = _out_file(results, out, "report.html", (".html", ".htm"), force)
    try:
        html, kind = build_report(results, seed, frames)
    except (ViewError, ConfigError) as e:
        fail(str(e))
    with staged(target) as tmp:
        tmp.write_text(html, encoding="utf-8")
    console.print(f"wrote {target} ({kind} report, {len(html.encode()) / 1e6:.1f} MB)",
                  markup=False, highlight=False)


def _write_results(cfg: Scenario, result: Any, seed_list: list[int], staging: Path,
                   want_traj: bool, stream: bool, want_plots: bool, report: bool = False,
                   out: Path | None = None
                   ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Write metrics.json, config.toml, the trajectory, the plots and (``report``)
    report.html into ``staging``."""
    import shutil

    from uavswarm.io import full_record, to_dataset, write_dataset
    from uavswarm.summary import aggregate, encode_metrics, summarize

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
            write_dataset(ds, staging, cfg.output.format)
    if want_plots:
        from uavswarm.viz.plots import save_run_plots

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


def _print_metrics(m: dict[str, Any], title: str) -> None:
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


@app.command()
def presets() -> None:
    """List the built-in scenarios."""
    table = Table(title="presets")
    table.add_column("name")
    table.add_column("stage")
    table.add_column("description")
    for name, data in PRESETS.items():
        table.add_row(plain(name), plain(data.get("stage", "mission")),
                      plain(data.get("description", "")))
    console.print(table)


def _trajectory_config(ds: Any, file: Path) -> dict[str, Any]:
    """The scenario stored in a trajectory's ``config`` attribute (one-line error if absent or
    not the JSON of a scenario)."""
    if "config" not in ds.attrs:
        fail(f"{file}: not a uavswarm trajectory (no config attribute)")
    try:
        cfg = json.loads(ds.attrs["config"])
        _ = (cfg["name"], cfg["stage"], cfg["n_agents"], cfg["field"]["schedule"],
             cfg["field"]["rule"], cfg["cruise"]["law"])
    except (TypeError, ValueError, KeyError):
        fail(f"{file}: not a uavswarm trajectory (its config attribute is not a scenario's "
             "JSON)")
    return cfg


@app.command()
def show(file: Annotated[Path, typer.Argument(help="trajectory (.nc/.zarr) or results dir")]
         ) -> None:
    """Summarise a results file."""
    from uavswarm.io import open_trajectory
    from uavswarm.outdir import results_state

    try:
        ds = open_trajectory(file)
    except FileNotFoundError as e:
        fail(str(e))
    except (OSError, ValueError, KeyError, TypeError) as e:
        fail(f"{file}: not a uavswarm trajectory ({type(e).__name__}: {e})")
    cfg = _trajectory_config(ds, file)
    t = ds["time"].values
    table = Table(title=plain(file), show_header=False)
    rows = [
        ("scenario", cfg["name"]), ("stage", cfg["stage"]), ("N", str(cfg["n_agents"])),
        ("seeds", ds.attrs.get("seeds", "")), ("time", f"{t[0]:g} .. {t[-1]:g} s, "
                                               f"{t.size} samples"),
        ("Tc / n_sub", f"{ds.attrs.get('Tc')} s / {ds.attrs.get('n_sub')}"),
        ("schedule", f"{cfg['field']['schedule']} (rule {cfg['field']['rule']})"),
        ("reaching law", cfg["cruise"]["law"]),
        ("stage switch", ds.attrs.get("switch_time", "")),
        ("variables", ", ".join(map(str, ds.data_vars))),
        ("version / git", f"{ds.attrs.get('uavswarm_version')} / "
                          f"{ds.attrs.get('git_revision')}"),
        ("created", ds.attrs.get("created", "")),
    ]
    for k, v in rows:
        table.add_row(plain(k), plain(v))
    console.print(table)
    folder = file if file.is_dir() and not file.name.endswith(".zarr") else file.parent
    state = results_state(folder)
    if state == "incomplete":
        warn(f"{folder}: the results there are incomplete (a run was stopped while "
             "publishing them); run it again")
        return
    mfile = folder / "metrics.json"
    if mfile.is_file():
        try:
            m = json.loads(mfile.read_text())
        except (OSError, ValueError) as e:
            fail(f"{mfile}: unreadable ({type(e).__name__}: {e})")
        if isinstance(m, dict):
            _print_metrics(m if not isinstance(m.get("mean"), dict) else m["mean"],
                           title="metrics.json")


@app.command("table")
def table_cmd(
    schedule: Annotated[str, typer.Option(help="schedule name")] = "segmented",
    rule: Annotated[str, typer.Option(help="segment rule A-D")] = "A",
    eta0: Annotated[float, typer.Option(help="η_0")] = 1.0,
    d_s: Annotated[float, typer.Option("--d-s", help="d_s [m]")] = 0.3,
    d0: Annotated[float, typer.Option(help="d_0 [m]")] = 14.3,
    n: Annotated[int, typer.Option(help="number of segments")] = 7,
) -> None:
    """Print the segment table (our Table 2) of a coefficient schedule."""
    from pydantic import ValidationError

    from uavswarm.config import FieldConfig, format_validation_error
    from uavswarm.fields import make_schedule

    try:
        fc = FieldConfig(schedule=schedule, rule=rule, eta0=eta0, d_s=d_s, d0=d0, n_segments=n)
    except ValidationError as e:
        fail(format_validation_error(e, "table"))
    sch = make_schedule(fc.schedule, eta0=fc.eta0, d_s=fc.d_s, d0=fc.d0, n=fc.n_segments,
                        rule=fc.rule)
    default = PRESETS["paper-mission"]
    used = Scenario(**default).field
    tab = Table(title=plain(f"repulsion coefficient: {sch.name} ({sch.description})"))
    for col in ("k", "d range [m]", "η at start", "η at end"):
        tab.add_column(col, justify="right")
    for k, (lo, hi, e_lo, e_hi) in enumerate(sch.table()):
        tab.add_row(str(k), f"({lo:g}, {hi:g}]", f"{e_lo:.4f}", f"{e_hi:.4f}")
    tab.add_row("—", f"> {sch.d0:g}", "0", "0")
    console.print(tab)
    same = (used.schedule, used.rule) == (schedule, rule)
    console.print(f"the presets use schedule {used.schedule!r}, rule {used.rule}"
                  + (" (this table)" if same else ""), highlight=False, markup=False)


def schema_markdown() -> str:
    """The Markdown table of every scenario key (the one in docs/cli.md)."""
    lines = ["| key | default | meaning [unit] |", "|---|---|---|"]
    lines += [f"| `{k}` | `{d}` | {desc.replace('|', '&#124;')} |" for k, d, desc in schema_rows()]
    return "\n".join(lines)


@app.command()
def schema(markdown: Annotated[bool, typer.Option(help="print a Markdown table")] = False
           ) -> None:
    """List every scenario key with its default, unit and meaning."""
    if markdown:
        print(schema_markdown())
        return
    tab = Table(title="scenario keys")
    for col in ("key", "default", "meaning [unit]"):
        tab.add_column(col)
    for r in schema_rows():
        tab.add_row(*map(plain, r))
    console.print(tab)


def _register_subcommands() -> None:
    from uavswarm.compare_cli import compare_cmd
    from uavswarm.figures_cli import figures_cmd
    from uavswarm.robustness_cli import robustness_cmd
    from uavswarm.sweep_cli import sweep_app

    app.add_typer(sweep_app, name="sweep")
    app.command("figures")(figures_cmd)
    app.command("compare")(compare_cmd)
    app.command("robustness")(robustness_cmd)
    app.command("realism")(realism_cmd)


def realism_cmd(
    out: Annotated[Path, typer.Option(help="results directory")] = Path("realism"),
    seeds: Annotated[int, typer.Option(min=2, help="paired seeds")] = 30,
    n_agents: Annotated[int, typer.Option(min=2, help="UAVs per swarm")] = 10,
    option_seeds: Annotated[int | None, typer.Option(min=2, help="seeds of the option runs "
                                                     "(default: --seeds)")] = None,
    cruise_duration: Annotated[float, typer.Option(min=4.0, help="cruise-stage runs [s]")]
    = 40.0,
    docs: Annotated[Path | None, typer.Option(help="also write the section into "
                                              "DOCS/results.md (between its markers)")] = None,
) -> None:
    """Claims 1 and 4 on the quad plant vs the point mass, and the real-vehicle effects
    (realism.json, realism.md, realism-signals.png; see docs/realism.md)."""
    from uavswarm.vehicles.realism import main as realism_main

    if out.exists() and not out.is_dir():
        fail(f"--out {str(out)!r} is a file; give a directory")
    out.mkdir(parents=True, exist_ok=True)
    argv = ["--out", str(out), "--seeds", str(seeds), "--n-agents", str(n_agents),
            "--cruise-duration", str(cruise_duration)]
    if option_seeds is not None:
        argv += ["--option-seeds", str(option_seeds)]
    if docs is not None:
        if not docs.is_dir():
            fail(f"--docs {str(docs)!r} is not a directory")
        argv += ["--docs", str(docs)]
    realism_main(argv)


_register_subcommands()


def main() -> None:
    """Console entry point."""
    _run_app(app)


if __name__ == "__main__":
    main()
