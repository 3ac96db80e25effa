"""Plug-ins: user modules that register reaching laws, schedules, baselines, plants, stages,
metrics and summary entries with the package's public registries.

A plug-in is an importable module; importing it registers its entries.  Three ways to load one:

* ``--plugin MODULE`` (repeatable) on ``uavswarm run``, ``sweep``, ``compare`` and ``figures``;
* ``plugins = ["module", ...]`` in a scenario or sweep file (loaded before it is validated);
* the entry-point group ``uavswarm.plugins`` of an installed distribution (loaded by
  :func:`load_entry_points`, which the command line calls once at start).

A sweep imports the same modules on every Dask worker before it runs a case
(every task carries the driver's :func:`loaded` list and ``uavswarm.sweep.run.run_task`` imports
it before it validates the case), so a sweep over a user's law runs on workers that never saw
the command line.  A module must be importable on the workers: from the working directory (a
local cluster) or installed (a remote one).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterable
from importlib.metadata import entry_points

ENTRY_POINT_GROUP = "uavswarm.plugins"

_loaded: list[str] = []


class PluginError(ImportError):
    """A plug-in module could not be imported; the message is one line for the user."""


def load_plugins(modules: Iterable[str]) -> list[str]:
    """Import every module of ``modules`` once (in order); returns the names loaded so far.

    The current directory is on the import path (as for ``python -m``), so a plug-in package in
    the working directory (e.g. ``examples.plugin`` from the repository root) loads without
    installation.  Raises :class:`PluginError` naming the module and the cause."""
    if "" not in sys.path and "." not in sys.path:
        sys.path.insert(0, "")
    for name in modules:
        if name in _loaded:
            continue
        try:
            importlib.import_module(name)
        except Exception as e:  # any failure inside a user module is the plug-in's error
            raise PluginError(f"plugin {name!r} failed to import: {type(e).__name__}: {e}; "
                              "check the module path (importable from the current directory "
                              "or installed)") from e
        _loaded.append(name)
    return list(_loaded)


def load_entry_points() -> list[str]:
    """Import the modules advertised in the ``uavswarm.plugins`` entry-point group."""
    names = [ep.value.split(":")[0] for ep in entry_points(group=ENTRY_POINT_GROUP)]
    return load_plugins(names)


def load_for_cli(modules: Iterable[str] | None) -> list[str]:
    """What every command does first: the entry-point plug-ins, then ``--plugin`` modules."""
    load_entry_points()
    return load_plugins(modules or [])


def loaded() -> list[str]:
    """Plug-in modules imported so far (in order)."""
    return list(_loaded)
