"""``uavswarm robustness``: the robustness table of docs/results.md (limited sensing, delays,
lost messages and lost UAVs).  Also runnable alone: ``python -m uavswarm.cli.robustness``."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer

from uavswarm.cli.guard import App, fail, guarded, run_app
from uavswarm.io.sections import quoted_command


@guarded
def robustness_cmd(
    out: Annotated[Path, typer.Option("--out", help="output directory (robustness.md, "
                                      "robustness.json)")],
    seeds: Annotated[int, typer.Option("--seeds", min=2, help="paired seeds per arm and "
                                       "level")] = 30,
    quick: Annotated[bool, typer.Option("--quick", help="4 seeds, two levels per axis, short "
                                        "runs: a check of the pipeline, not evidence")] = False,
    workers: Annotated[int, typer.Option("--workers", min=1, help="worker processes")] = 2,
    docs: Annotated[Path | None, typer.Option("--docs", help="also write the section into "
                                              "DOCS/results.md (between its markers) and "
                                              "DOCS/robustness.md")] = None,
) -> None:
    """Run every claim's arms at every level of sensing range, noise, delay, drop rate and
    lost UAVs, and write the verdict table."""
    from rich.console import Console

    from uavswarm.studies.robustness import report as RR
    from uavswarm.studies.robustness import study as RB

    console = Console(stderr=True)
    if out.exists() and not out.is_dir():
        fail(f"--out {str(out)!r} is a file; give a directory")
    if docs is not None and not docs.is_dir():
        fail(f"--docs {str(docs)!r} is not a directory")
    prof = RB.Profile.quick() if quick else replace(RB.Profile(), seeds=seeds)
    command = quoted_command(
        ["robustness", "--out", str(out)] + (["--quick"] if quick else [])
        + ([f"--seeds={seeds}"] if seeds != 30 and not quick else [])
        + ([f"--workers={workers}"] if workers != 2 else [])
        + ([f"--docs={docs}"] if docs is not None else []))
    res = RB.run_all(prof, progress=console.print, workers=workers)
    text = RR.report(res, command)
    out.mkdir(parents=True, exist_ok=True)
    (out / "robustness.md").write_text(text)
    (out / "robustness.json").write_text(json.dumps(
        {"command": command, "elapsed_s": res["elapsed_s"], "rows": RR.summary_rows(res)},
        indent=1))
    if docs is not None:
        RR.write_section(docs / "results.md", text)
        (docs / "robustness.md").write_text(
            "# Robustness\n\nThe same section as in `results.md`, from the same run.\n\n"
            + text.split("\n", 1)[1])
    console.print(f"wrote {out / 'robustness.md'} in {res['elapsed_s']} s", markup=False)


def main() -> None:
    app = App(add_completion=False, pretty_exceptions_enable=False)
    app.command()(robustness_cmd)
    run_app(app)


if __name__ == "__main__":
    main()
