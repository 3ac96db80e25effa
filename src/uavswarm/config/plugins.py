"""Plug-ins: user modules that register reaching laws, schedules, baselines, plants, stages,
metrics and summary entries with the package's public registries.

A plug-in is an importable module; importing it registers its entries.  Three ways to load one:

* ``--plugin MODULE`` (repeatable) on ``uavswarm run``, ``sweep``, ``compare`` and ``figures``;
* ``plugins = ["module", ...]`` in a scenario or sweep file (loaded before it is validated);
* the entry-point group ``uavswarm.plugins`` of an installed distribution (loaded by
  :func:`load_entry_points`, which the command line calls once at start).

A sweep imports the same modules on every Dask worker before it runs a case
(every task carries the driver's :func:`loaded` list and ``uavswarm.sweep.tasks.run_task``
imports it before it validates the case), so a sweep over a user's law runs on workers that
never saw the command line.  On a cluster given by ``--scheduler`` (or a client connected
to an address), the sweep first ships each plug-in's source (:func:`plugin_source`: a ``.py``
file or its top-level package directory) to the workers and checks that it imports on every
one of them (:mod:`uavswarm.sweep.upload`); an installed plug-in (under site-packages) is not
shipped, it must be installed on the workers too.  A local cluster's workers share this
machine's files and import path: nothing is shipped there.
"""

from __future__ import annotations

import importlib
import site
import sys
import sysconfig
from collections.abc import Iterable
from importlib.metadata import entry_points
from pathlib import Path
from typing import Literal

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


def installed_roots() -> list[Path]:
    """Directories of installed code: the standard library and every site-packages."""
    paths = sysconfig.get_paths()
    roots = {paths[k] for k in ("stdlib", "platstdlib", "purelib", "platlib") if k in paths}
    roots.update(site.getsitepackages())
    roots.add(site.getusersitepackages())
    return sorted(Path(r).resolve() for r in roots if r)


SourceKind = Literal["file", "package"]


def plugin_source(name: str) -> tuple[SourceKind, Path] | None:
    """What to ship to the workers for the imported plug-in module ``name``.

    ``("file", path)``: a top-level module that is one ``.py`` file; ``("package", dir)``:
    the directory of the top-level package holding ``name`` (for ``examples.plugin``, the
    ``examples`` directory: a dotted module needs its parents on the workers too).  ``None``:
    nothing to ship, because the module is installed (under :func:`installed_roots`) or part of
    ``uavswarm``; the workers must have it already.  Raises :class:`PluginError` for a module
    with no source file to ship (a compiled extension, a module inside an archive)."""
    top = name.partition(".")[0]
    if top == "uavswarm":
        return None
    spec = importlib.import_module(name).__spec__
    top_spec = importlib.import_module(top).__spec__
    if spec is None or top_spec is None or not spec.has_location or spec.origin is None:
        raise PluginError(f"plugin {name!r} has no source file to send to the workers; "
                          "install it on the workers")
    path = Path(spec.origin).resolve()
    if any(path.is_relative_to(root) for root in installed_roots()):
        return None
    if top_spec.submodule_search_locations is None:  # a top-level module
        if path.suffix != ".py" or not path.is_file():
            raise PluginError(f"plugin {name!r} comes from {str(path)!r}, not a .py file: "
                              "cannot send it to the workers; install it on the workers")
        return "file", path
    for entry in top_spec.submodule_search_locations:
        d = Path(entry).resolve()
        if path.is_relative_to(d) and d.is_dir():
            return "package", d
    raise PluginError(f"plugin {name!r}: package {top!r} has no directory holding "
                      f"{str(path)!r}: cannot send it to the workers; install it on the workers")
