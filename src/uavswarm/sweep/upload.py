"""Plug-ins on a cluster given by an address: their source shipped to the workers with Dask's
own ``Client.upload_file``, then imported on every worker before the first case.

A local cluster's workers share this machine's files and import path, so nothing is shipped
there.  For a remote one, :func:`ship_plugins` uploads, for every loaded plug-in that is not
installed (:func:`~uavswarm.config.plugins.plugin_source`), its ``.py`` file, or a zip of its
top-level package built in a temporary directory (never beside the user's files).  Dask writes
the file into each worker's local directory (on the worker's import path; a zip is put on it),
imports it there, and does the same on every worker that joins later, a restarted one too.
Dask imports a shipped module and then reloads it: the registries take that re-registration
(:class:`~uavswarm.registry.Registry`).

Then :func:`import_plugins` runs on every worker (``client.run``); if a worker cannot import a
plug-in the sweep stops with one line naming the workers and the error
(:class:`~uavswarm.sweep.spec.SweepError`), before anything is written."""

from __future__ import annotations

import hashlib
import importlib
import os
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Any

from uavswarm.config.plugins import PluginError, load_plugins, plugin_source
from uavswarm.sweep.spec import SweepError


def package_files(directory: Path) -> list[Path]:
    """Files of the package ``directory`` to ship, sorted: all but hidden entries, byte-code
    and ``__pycache__``."""
    out = []
    for p in sorted(directory.rglob("*")):
        rel = p.relative_to(directory).parts
        if any(part.startswith(".") or part == "__pycache__" for part in rel):
            continue
        if p.is_file() and p.suffix not in (".pyc", ".pyo"):
            out.append(p)
    return out


def zip_package(directory: Path, into: Path) -> Path:
    """``into/<package>-<digest>.zip`` holding the package ``directory`` as ``<package>/...``
    (:func:`package_files`).  The digest (SHA-256 of the paths and contents, 12 hex digits)
    names the archive, so an edited plug-in comes as a new archive: ``zipimport`` caches an
    archive's table of contents by its path."""
    files = package_files(directory)
    digest = hashlib.sha256()
    for p in files:
        digest.update(p.relative_to(directory).as_posix().encode() + b"\0")
        digest.update(p.read_bytes() + b"\0")
    path = into / f"{directory.name}-{digest.hexdigest()[:12]}.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for p in files:
            z.write(p, f"{directory.name}/{p.relative_to(directory).as_posix()}")
    return path


def plugin_uploads(names: list[str], into: Path) -> tuple[list[Path], dict[str, str]]:
    """Files to upload for the plug-in modules ``names`` (packages zipped into ``into``), and
    for each shipped package its top-level name -> archive file name.  Installed plug-ins
    are not shipped.  Raises :class:`SweepError` for a plug-in that cannot be shipped."""
    files: list[Path] = []
    archives: dict[str, str] = {}
    seen: set[Path] = set()
    for name in names:
        try:
            source = plugin_source(name)
        except PluginError as e:
            raise SweepError(f"--scheduler: {e}") from None
        if source is None or source[1] in seen:
            continue
        kind, path = source
        seen.add(path)
        if kind == "file":
            files.append(path)
        else:
            archive = zip_package(path, into)
            files.append(archive)
            archives[path.name] = archive.name
    return files, archives


def refresh(name: str, archive: str) -> None:
    """Reload module ``name`` if it is imported from elsewhere than ``archive`` (an older
    archive of an edited plug-in: Dask reloads a shipped package, not its submodules)."""
    mod = sys.modules.get(name)
    spec = mod.__spec__ if mod is not None else None
    if mod is None or spec is None or spec.origin is None:
        return
    if not os.path.abspath(spec.origin).startswith(os.path.abspath(archive) + os.sep):
        importlib.reload(mod)


def import_plugins(names: list[str], archives: dict[str, str], dask_worker: Any = None
                   ) -> dict[str, str]:
    """Run on a worker: import the plug-ins ``names`` (which registers them) as a case would
    (:func:`~uavswarm.config.plugins.load_plugins`); a module of a shipped package comes from
    its archive (``archives``: top-level name -> file name in the worker's local directory).
    Returns ``{module: one-line error}`` for those that fail (empty: all import)."""
    errors: dict[str, str] = {}
    for name in names:
        archive = archives.get(name.partition(".")[0])
        try:
            if archive is not None and dask_worker is not None:
                refresh(name, os.path.join(dask_worker.local_directory, archive))
            load_plugins([name])
        except PluginError as e:  # the cause, without the advice meant for the driver
            errors[name] = f"plugin {name!r}: {one_line(e.__cause__ or e)}"
        except Exception as e:  # a reload that raised
            errors[name] = f"plugin {name!r}: {one_line(e)}"
    return errors


def one_line(e: BaseException) -> str:
    """``"Type: first line of the message"``."""
    first = (str(e).strip().splitlines() or [""])[0]
    return f"{type(e).__name__}: {first}" if first else type(e).__name__


def failure_line(results: dict[str, Any]) -> str:
    """One line naming the workers whose :func:`import_plugins` failed, grouped by error
    (``results``: worker address -> its errors, or the exception it raised); ``""`` if none
    failed."""
    by_error: dict[str, list[str]] = {}
    for worker, res in sorted(results.items()):
        if isinstance(res, BaseException):
            text = f"cannot run the plug-in check: {one_line(res)}"
        elif res:
            text = "; ".join(res[name] for name in sorted(res))
        else:
            continue
        by_error.setdefault(text, []).append(worker)
    if not by_error:
        return ""
    n_bad = sum(len(w) for w in by_error.values())
    parts = [f"{', '.join(ws)}: {text}" for text, ws in by_error.items()]
    return (f"plug-ins do not import on {n_bad} of {len(results)} workers: "
            + " | ".join(parts) + "; install them there or make them importable")


def ship_plugins(client: Any, names: list[str]) -> None:
    """Upload the plug-ins ``names`` to the cluster of ``client`` (:func:`plugin_uploads`,
    ``client.upload_file``) and check that every worker imports them (:func:`import_plugins`
    through ``client.run``).  Raises :class:`SweepError` (one line) if a worker cannot.

    An upload that raises (Dask imports the file on the scheduler and the workers as it
    uploads) is not an error by itself: the check on the workers decides, and names the
    upload's error too when it fails."""
    if not names:
        return
    upload_error = ""
    with tempfile.TemporaryDirectory(prefix="uavswarm-plugins-") as tmp:
        files, archives = plugin_uploads(names, Path(tmp))
        for f in files:
            try:
                client.upload_file(str(f))
            except Exception as e:  # the plug-in's own import error: reported below
                upload_error = upload_error or f"uploading {f.name}: {one_line(e)}"
    results = client.run(import_plugins, names, archives, on_error="return")
    line = failure_line(results)
    if line:
        cause = upload_error.partition(": ")[2]
        raise SweepError(line + (f" ({upload_error})" if cause and cause not in line else ""))
