"""``uavswarm sweep``: run a sweep file, tabulate and inspect its results.

    uavswarm sweep SWEEP.toml --out DIR [--scheduler ADDRESS] [--workers N]
    uavswarm sweep table DIR [--group-by KEY ...] [--metric NAME ...] [--out FILE]
    uavswarm sweep status DIR

``sweep_app`` is a Typer sub-app meant for ``app.add_typer(sweep_app, name="sweep")``; a first
argument that is not ``table``, ``status`` or ``run`` is taken as the sweep file (``run`` is
implied).  Also runnable alone: ``python -m uavswarm.cli.sweep SWEEP.toml --out DIR``.
Bad input prints one line naming the field and the fix and exits with code 2.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperGroup

from uavswarm.cli.guard import EXIT_FAILED, EXIT_INPUT, App, fail, plain, run_app
from uavswarm.config import ConfigError

__all__ = ["EXIT_INPUT", "main", "sweep_app"]


class SweepGroup(TyperGroup):
    """Click group where ``sweep FILE ...`` means ``sweep run FILE ...``."""

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
        if args and args[0] not in self.commands and args[0] not in ("--help", "-h"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


sweep_app = App(
    cls=SweepGroup, no_args_is_help=True, add_completion=False,
    help="Parameter sweeps and Monte-Carlo on Dask (local cluster by default). "
         "`sweep SWEEP.toml --out DIR` runs a sweep file; see docs/sweeps.md.")


@sweep_app.command("run")
def run_cmd(
    sweep_file: Annotated[Path, typer.Argument(help="sweep TOML file", show_default=False)],
    out: Annotated[Path, typer.Option("--out", "-o", help="output directory")],
    scheduler: Annotated[str | None, typer.Option(
        help="address of a running Dask scheduler, e.g. tcp://10.0.0.5:8786")] = None,
    workers: Annotated[int | None, typer.Option(
        help="local worker processes (default: one per core)")] = None,
    retry_failed: Annotated[bool, typer.Option(
        "--retry-failed", help="run cases recorded as failed again")] = False,
    progress: Annotated[bool, typer.Option(help="show the progress bar")] = True,
    connect_timeout: Annotated[float, typer.Option(
        min=0.0, max=3600.0, help="seconds to wait for --scheduler")] = 20.0,
    plugin: Annotated[list[str] | None, typer.Option(
        "--plugin", help="import MODULE first, here and on every worker (it registers laws, "
        "plants, ...), repeatable")] = None,
    force: Annotated[bool, typer.Option(help="write into a directory holding files that no "
                                        "sweep wrote (beside them; never replacing them)")]
    = False,
) -> None:
    """Run the unfinished cases of SWEEP_FILE, writing results under --out.

    Exits with code 1 when cases of the sweep are recorded as failed (see `sweep status`)."""
    from uavswarm.config.plugins import PluginError, load_for_cli
    from uavswarm.sweep.run import run_sweep
    from uavswarm.sweep.spec import load_sweep
    from uavswarm.sweep.store import sweep_status

    try:
        load_for_cli(plugin)
    except PluginError as e:
        raise ConfigError(f"--plugin: {e}") from None
    sweep = load_sweep(sweep_file)
    report = run_sweep(sweep, out, scheduler=scheduler, workers=workers, progress=progress,
                       retry_failed=retry_failed, connect_timeout=connect_timeout, force=force)
    typer.echo(f"sweep {sweep.spec.name}: {report.line()}")
    failed = sweep_status(out).failed
    if failed:
        fail(f"{failed} of {report.total} cases failed; see `uavswarm sweep status {out}` "
             "(rerun them with --retry-failed)", code=EXIT_FAILED)


def _check_dir(d: Path) -> None:
    from uavswarm.sweep.store import read_manifest

    read_manifest(d)


@sweep_app.command("table")
def table_cmd(
    directory: Annotated[Path, typer.Argument(help="sweep output directory",
                                              show_default=False)],
    group_by: Annotated[list[str] | None, typer.Option(
        "--group-by", "-g", help="axis key to group by (repeatable; default: all axes)")] = None,
    metric: Annotated[list[str] | None, typer.Option(
        "--metric", "-m", help="metric to show (repeatable; default: all)")] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", help="also write the table (.csv, .parquet or .json)")] = None,
) -> None:
    """Mean and 95 % confidence interval (Student t) of each metric per group."""
    from uavswarm.sweep.store import sweep_status, sweep_table

    if out is not None and out.suffix not in (".csv", ".parquet", ".json"):
        raise ConfigError(f"--out {str(out)!r}: unknown table format {out.suffix!r}; use "
                          ".csv, .parquet or .json")
    if out is not None and out.exists():
        raise ConfigError(f"--out {str(out)!r} exists; give a new file name (an existing file "
                          "is never replaced)")
    _check_dir(directory)
    df = sweep_table(directory, group_by=group_by or None, metrics=metric or None)
    st = sweep_status(directory)
    _print_table(df)
    typer.echo(f"{st.line()}" + ("  (see `uavswarm sweep status`)" if st.failed else ""))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        if out.suffix == ".csv":
            df.to_csv(out, index=False)
        elif out.suffix == ".parquet":
            df.to_parquet(out, index=False)
        else:
            df.to_json(out, orient="records", indent=1)
        typer.echo(f"wrote {out}")


def _print_table(df: Any) -> None:
    from rich.console import Console
    from rich.table import Table

    t = Table(show_lines=False)
    for c in df.columns:
        t.add_column(str(c), justify="right" if df[c].dtype.kind in "fiu" else "left")
    for row in df.itertuples(index=False):
        t.add_row(*[f"{v:.6g}" if isinstance(v, float) else plain(v) for v in row])
    Console(width=max(120, Console().width)).print(t)


@sweep_app.command("status")
def status_cmd(
    directory: Annotated[Path, typer.Argument(help="sweep output directory",
                                              show_default=False)],
    show: Annotated[int, typer.Option(help="failed cases to list")] = 20,
) -> None:
    """Cases done, failed (with their error messages) and pending."""
    import json

    from uavswarm.sweep.store import read_manifest, sweep_status

    man = read_manifest(directory)
    st = sweep_status(directory)
    typer.echo(f"sweep {man['name']}: {st.line()}")
    if st.failed:
        typer.echo("failed:")
        groups = man["groups"]
        for row in st.failures.head(show).itertuples(index=False):
            params = groups.get(row.group_id, {}).get("params", {})
            typer.echo(f"  {row.case_id}  seed={row.seed}  {json.dumps(params)}  {row.error}")
        if st.failed > show:
            typer.echo(f"  ... and {st.failed - show} more")


def main() -> None:
    run_app(sweep_app, prog_name="uavswarm sweep")


if __name__ == "__main__":
    main()
