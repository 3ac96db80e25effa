"""``uavswarm show``, ``animate`` and ``report``: a finished run (or sweep, or comparison)
looked at."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from uavswarm.cli.guard import console, err_console, escape, fail, plain, warn
from uavswarm.cli.run import print_metrics
from uavswarm.errors import ConfigError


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


def show(file: Annotated[Path, typer.Argument(help="trajectory (.nc/.zarr) or results dir")]
         ) -> None:
    """Summarise a results file."""
    from uavswarm.io.outdir import results_state
    from uavswarm.io.trajectory import open_trajectory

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
            print_metrics(m if not isinstance(m.get("mean"), dict) else m["mean"],
                           title="metrics.json")

