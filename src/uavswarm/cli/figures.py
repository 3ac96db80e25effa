"""``uavswarm figures``: regenerate every figure, table and claim verdict of docs/results.md.

Also runnable alone: ``python -m uavswarm.cli.figures --out figs/``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from uavswarm.cli.guard import App, fail, guarded, run_app
from uavswarm.io.sections import quoted_command


@guarded
def figures_cmd(
    out: Annotated[Path, typer.Option("--out", help="output directory (figures, summary.json, "
                                      "results.md, sweeps/)")],
    quick: Annotated[bool, typer.Option("--quick", help="small profile (N = 10, 4 seeds, 2x2 "
                                        "maps): a check of the pipeline, not evidence")] = False,
    seeds: Annotated[int, typer.Option("--seeds", min=2, help="Monte-Carlo seeds per "
                                       "comparison (full profile)")] = 30,
    workers: Annotated[int | None, typer.Option("--workers", min=1, help="Dask local-cluster "
                                                "worker processes (default 2)")] = None,
    docs: Annotated[Path | None, typer.Option("--docs", help="also copy the figures to "
                                              "DOCS/img/results and write DOCS/results.md")
                    ] = None,
    plugin: Annotated[list[str] | None, typer.Option(
        "--plugin", help="import MODULE first, here and on every worker, repeatable")] = None,
    realism: Annotated[bool, typer.Option("--realism", help="also run claims 1 and 4 on the "
                                          "quadrotor plant (`uavswarm realism`, --seeds paired "
                                          "seeds; --quick: 4) into OUT/realism and, with "
                                          "--docs, its section of DOCS/results.md")] = False,
) -> None:
    """Run the paper-reproduction experiments (Figs. 4-5, Table 2, Proposition 1, cruise,
    cluster, mission, Monte-Carlo and regime maps) and write OUT/summary.json."""
    from rich.console import Console

    from uavswarm.config.plugins import PluginError, load_for_cli
    from uavswarm.studies.results.pipeline import run_all, write_docs

    console = Console(stderr=True)
    try:
        load_for_cli(plugin)
    except PluginError as e:
        fail(f"--plugin: {e}")
    if out.exists() and not out.is_dir():
        fail(f"--out {str(out)!r} is a file; give a directory")
    command = quoted_command(
        sys.argv[1:] if sys.argv[0].endswith("uavswarm") else
        ["figures", "--out", str(out)] + (["--quick"] if quick else [])
        + ([f"--seeds={seeds}"] if seeds != 30 else []))
    s = run_all(out, profile="quick" if quick else "full", seeds=seeds, workers=workers,
                console=console, command=command)
    if docs is not None:
        write_docs(out, docs)
    for k, c in s["claims"].items():
        console.print(f"claim {k}: [bold]{c['verdict']}[/]")
    if realism:
        from uavswarm.studies import realism as R

        rs = R.run_study(4 if quick else seeds, 5 if quick else 10, 10.0 if quick else 40.0,
                         progress=lambda m: console.print(m, markup=False))
        R.write(rs, out / "realism", command + " (realism section)", docs)
        for plant in R.PLANTS:
            console.print(f"on {R.LABEL[plant]}: claim 1 {rs['claim1'][plant]['verdict']}, "
                          f"claim 4 {rs['claim4'][plant]['verdict']}", markup=False)
    console.print(f"wrote {out / 'summary.json'} in {s['meta']['elapsed_s']} s", markup=False)


def main() -> None:
    app = App(add_completion=False, pretty_exceptions_enable=False)
    app.command()(figures_cmd)
    run_app(app)


if __name__ == "__main__":
    main()
