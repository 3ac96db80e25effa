"""``results.md`` rendered from ``summary.json`` by the Jinja2 template
``templates/results.md.j2``: numbers come from the summary, parameters from its ``setup``
(the configuration as run), and every comparison or conclusion from :func:`.prose.facts`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jinja2

from uavswarm.studies.results.prose import facts

TEMPLATES = Path(__file__).parent / "templates"


def fmt(x: Any, nd: int = 3) -> str:
    """A number in ``nd`` significant digits (scientific outside ``[1e-3, 1e4)``)."""
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, str):
        return x
    x = float(x)
    if x != x:
        return "n/a"
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-3:
        return f"{x:.{nd - 1}e}"
    return f"{x:.{nd}g}"


def fmt_ci(r: dict[str, Any] | None, nd: int = 3) -> str:
    """``mean [lo, hi]`` of an interval dict."""
    if not r:
        return "n/a"
    return f"{fmt(r.get('mean'), nd)} [{fmt(r.get('lo'), nd)}, {fmt(r.get('hi'), nd)}]"


def pct(x: Any, nd: int = 3) -> str:
    return "n/a" if x is None else f"{fmt(100 * float(x), nd)} %"


def environment() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES),
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
                             trim_blocks=True, lstrip_blocks=True, autoescape=False)
    env.filters.update(g=fmt, ci=fmt_ci, pct=pct)
    return env


def render_results(s: dict[str, Any], img_prefix: str = "") -> str:
    """``results.md`` from a summary: every number is read from ``s``."""
    fig = {k: img_prefix + v for k, v in s["meta"]["figures"].items()}
    return environment().get_template("results.md.j2").render(
        s=s, f=facts(s), fig=fig, th=s["meta"]["thresholds"], prof=s["meta"]["profile"],
        setup=s["setup"], claims=s["claims"])
