"""The report page and its HTML: tables, sections, figures as HTML fragments, rendered by the
Jinja2 template ``templates/report.html.j2`` (the run, sweep and compare pages all use it).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.version import __version__
from uavswarm.viz.outfile import MARKER


@dataclass
class Table:
    """A table of a section: a header row and the body rows, cells already formatted."""

    header: list[str]
    rows: list[list[str]]


@dataclass
class Section:
    """One section of a page: an anchor ``id``, a heading and what it holds (a figure's HTML and
    its frame count, a table, preformatted text, a note)."""

    id: str
    heading: str
    figure: str = ""
    frames: int = 0
    table: Table | None = None
    pre: str = ""
    note: str = ""


@dataclass
class Page:
    """A report page: title, lead sentences, sections and ``(key, value)`` provenance rows."""

    title: str
    lead: list[str]
    sections: list[Section]
    provenance: list[tuple[str, str]] = field(default_factory=list)


def fmt(x: Any) -> str:
    """A number for a table cell (``—`` for missing or non-finite)."""
    if x is None:
        return "—"
    if isinstance(x, bool | str):
        return str(x)
    if isinstance(x, int | np.integer):
        return str(int(x))
    x = float(x)
    if not np.isfinite(x):
        return "—"
    return f"{x:.4g}"


class FigureHtml:
    """Figures as HTML fragments; plotly.js inlined with the first one only."""

    def __init__(self) -> None:
        self.first = True

    def __call__(self, fig: Any, div_id: str) -> str:
        html = fig.to_html(full_html=False, include_plotlyjs=self.first, div_id=div_id,
                           auto_play=False, default_height=f"{fig.layout.height or 450}px",
                           default_width=f"{fig.layout.width}px" if fig.layout.width else "100%",
                           config={"displaylogo": False})
        self.first = False
        return html


def render(page: Page) -> str:
    """The page as HTML (Jinja2 template ``templates/report.html.j2``, autoescaped)."""
    import jinja2
    import plotly

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
        autoescape=True, trim_blocks=True, lstrip_blocks=True)
    made = [("report written", datetime.now(UTC).isoformat(timespec="seconds")),
            ("report by", f"uavswarm {__version__}")]
    return env.get_template("report.html.j2").render(
        title=page.title, lead=page.lead, sections=page.sections,
        provenance=[*page.provenance, *made], marker=MARKER, version=__version__,
        plotly_version=plotly.__version__)
