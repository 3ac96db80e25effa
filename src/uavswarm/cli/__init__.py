"""The ``uavswarm`` command (typer + rich), one module per command group.

:mod:`~uavswarm.cli.root` (the root app), :mod:`~uavswarm.cli.run`, :mod:`~uavswarm.cli.view`
(``show``, ``animate``, ``report``), :mod:`~uavswarm.cli.info` (``presets``, ``table``,
``schema``), :mod:`~uavswarm.cli.sweep`, :mod:`~uavswarm.cli.compare`,
:mod:`~uavswarm.cli.robustness`, :mod:`~uavswarm.cli.figures`, :mod:`~uavswarm.cli.realism`;
:mod:`~uavswarm.cli.guard` is the one error path every command goes through (bad input: one
line naming the field, exit 2).

This package imports none of them until asked (``uavswarm --version`` stays fast, and ``python
-m uavswarm.cli.sweep`` runs that module alone): ``uavswarm.cli.app`` is the root app.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_WHERE = {"app": "uavswarm.cli.root", "rerun_config": "uavswarm.cli.run",
          "schema_markdown": "uavswarm.cli.info"}

__all__ = ["app", "main", "rerun_config", "schema_markdown"]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'uavswarm.cli' has no attribute {name!r}")


def main() -> None:
    """Console entry point (``uavswarm --version`` answers before typer and the package load)."""
    import sys

    if sys.argv[1:] == ["--version"]:
        from uavswarm.version import __version__

        print(f"uavswarm {__version__}")
        return
    from uavswarm.cli.guard import run_app
    from uavswarm.cli.root import app

    run_app(app)
