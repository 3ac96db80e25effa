"""``uavswarm compare``: every method on the standard scenarios, one table (issue 5).

    uavswarm compare [--plugin P ...] [--methods M ...] [--scenario S ...] [--metrics K ...]
                     [--seeds N] --out DIR [--workers N]
    uavswarm compare [--plugin P ...] --list

Methods, scenarios and metrics come from the registries of :mod:`uavswarm.studies.compare`,
read after the plug-ins are loaded: a plug-in's baseline is a method, its summarised metric a
metric, its registered compare scenario a scenario; ``--list`` prints them all.

``compare_cmd`` is a plain function with Typer annotations, meant for
``app.command("compare")(compare_cmd)``; ``python -m uavswarm.cli.compare ...`` runs it alone.
Bad input prints one line and exits with code 2, before anything is written (the one error
path of :mod:`uavswarm.errors`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from uavswarm.cli.guard import EXIT_INPUT, App, guarded, run_app
from uavswarm.config import ConfigError

__all__ = ["EXIT_INPUT", "compare_cmd", "main", "split"]

def split(items: list[str] | None) -> list[str] | None:
    """Repeated and comma-separated values flattened (``None`` when none is given)."""
    if not items:
        return None
    return [x.strip() for item in items for x in item.split(",") if x.strip()]


def _load_plugins(plugin: list[str] | None) -> None:
    """The entry-point plug-ins, then the ``--plugin`` modules (before any name is checked)."""
    from uavswarm.config.plugins import PluginError, load_for_cli

    try:
        load_for_cli(plugin)
    except PluginError as e:
        raise ConfigError(f"--plugin: {e}") from None


@guarded
def compare_cmd(
    out: Annotated[Path | None, typer.Option("--out", "-o", help="output directory")] = None,
    methods: Annotated[list[str] | None, typer.Option(
        "--methods", "-m", help="method (repeatable, or comma-separated; default: all): "
        "paper, the baselines (a plug-in's too), the cruise laws smc_*")] = None,
    scenario: Annotated[list[str] | None, typer.Option(
        "--scenario", "--scenarios", "-s", help="scenario (repeatable, or comma-separated; "
        "default: all): mission, mission_n10, mission_n50, cluster_start, disturbed, cruise, "
        "a plug-in's")] = None,
    metrics: Annotated[list[str] | None, typer.Option(
        "--metrics", help="table metric (repeatable, or comma-separated; default: all): "
        "the summary metrics, a plug-in metric's summary key")] = None,
    seeds: Annotated[int, typer.Option(help="seeds 0..N-1 per case")] = 30,
    workers: Annotated[int | None, typer.Option(
        help="local Dask worker processes (default: one per core)")] = None,
    progress: Annotated[bool, typer.Option(help="show the progress bar")] = True,
    plugin: Annotated[list[str] | None, typer.Option(
        "--plugin", help="import MODULE first, here and on every worker, repeatable")] = None,
    list_: Annotated[bool, typer.Option(
        "--list", help="print every registered method, scenario and metric (after --plugin) "
        "and exit")] = False,
) -> None:
    """Run every method on the standard scenarios (on the sweep engine) and write the table
    (CSV and Markdown: every summary metric, mean and 95 % interval over seeds, FAIL markers)
    and overlay plots under --out.  --list names every method, scenario and metric."""
    _load_plugins(plugin)
    from uavswarm.studies.compare import catalogue, run_compare, select

    if list_:
        typer.echo(catalogue())
        return
    if workers is not None and workers < 1:
        raise ConfigError(f"--workers {workers}: must be >= 1")
    sel = select(split(methods), split(scenario), seeds, split(metrics))
    if out is None:
        raise ConfigError("--out: missing; give the output directory")
    rep = run_compare(sel, out, workers=workers, progress=progress)
    typer.echo(f"compare: {rep.sweep_line}")
    typer.echo(f"compare: {rep.cases} cases, sweep {rep.seconds_sweep:.1f} s, total "
               f"{rep.seconds_total:.1f} s; wrote {', '.join(str(p) for p in rep.files)}")


def main() -> None:
    app = App(add_completion=False, pretty_exceptions_enable=False)
    app.command("compare")(compare_cmd)
    run_app(app, prog_name="uavswarm compare", args=sys.argv[1:])


if __name__ == "__main__":
    main()
