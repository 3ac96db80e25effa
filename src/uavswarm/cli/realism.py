"""``uavswarm realism``: claims 1 and 4 on the quadrotor plant against the point mass."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from uavswarm.cli.guard import fail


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
    from uavswarm.studies.realism import main as realism_main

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

