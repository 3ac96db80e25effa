"""``uavswarm presets``, ``table`` and ``schema``: what the package holds."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.table import Table

from uavswarm.cli.guard import console, fail, plain
from uavswarm.config import PRESETS, Scenario, schema_rows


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

