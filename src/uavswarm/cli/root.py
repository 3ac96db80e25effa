"""The root ``uavswarm`` command: every command group registered on one
:class:`~uavswarm.cli.guard.App` (so each goes through the one error path)."""

from __future__ import annotations

from typing import Annotated

import typer

from uavswarm.cli import info, run, view
from uavswarm.cli.compare import compare_cmd
from uavswarm.cli.figures import figures_cmd
from uavswarm.cli.guard import App
from uavswarm.cli.realism import realism_cmd
from uavswarm.cli.robustness import robustness_cmd
from uavswarm.cli.sweep import sweep_app
from uavswarm.version import __version__

app = App(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
          help="Simulate UAV swarms that cruise to a target and cluster there "
               "(Li et al., Drones 2025).")


def _version(value: bool) -> None:
    if value:
        print(f"uavswarm {__version__}")
        raise typer.Exit()



@app.callback()
def _root(version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True, help="print the version and exit")]
        = False) -> None:
    """Simulate UAV swarms that cruise to a target and cluster there (Li et al., Drones 2025)."""



app.command("run")(run.run)
app.command("animate")(view.animate)
app.command("report")(view.report_cmd)
app.command("presets")(info.presets)
app.command("show")(view.show)
app.command("table")(info.table_cmd)
app.command("schema")(info.schema)
app.add_typer(sweep_app, name="sweep")
app.command("figures")(figures_cmd)
app.command("compare")(compare_cmd)
app.command("robustness")(robustness_cmd)
app.command("realism")(realism_cmd)
