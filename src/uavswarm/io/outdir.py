"""The ``--out`` rule of ``uavswarm run``: a run never replaces or deletes a file it did not write.

* A run writes into a new or empty directory, or into one an earlier run wrote (it holds the
  manifest :data:`MANIFEST`, listing the files that run wrote).  A directory holding anything
  else is refused (exit 2) unless ``--force``; even then the run only adds files beside the
  user's, and a user's file (or a symbolic link) with the name of an output is refused.
* Results are computed in a hidden staging directory ``.partial-run.<host>.<pid>.<tag>`` inside
  ``--out`` and published by rename: the previous ``metrics.json`` is removed first, then the
  previous run's other files (all of them listed in its manifest, so no stale trajectory stays
  beside new metrics), then the new files, the manifest marked complete, and ``metrics.json``
  last.  So ``metrics.json`` exists only while every file of the same run is in place: a run
  killed at any moment leaves either the old complete result or none that reads as complete.
  SIGINT/SIGTERM are held back during the renames.
* A staging directory whose process is gone (``kill -9``, power loss) is removed by the next
  run into the same directory.  A run that fails after loading removes its staging directory,
  and ``--out`` too if the run created it.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import socket
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uavswarm.config import ConfigError
from uavswarm.errors import shorten

MANIFEST = ".uavswarm-run.json"
STAGING_PREFIX = ".partial-run."
CORE_OUTPUTS = ("metrics.json", "config.toml", "trajectory.nc", "trajectory.zarr")
"""Outputs every run may write (plots are checked at publication)."""
SENTINEL = "metrics.json"
"""Published last: its presence means the run's results are complete."""


class OutDirError(ConfigError):
    """``--out`` refused; one line naming the directory and the fix."""


def pid_alive(host: str, pid: int) -> bool:
    """Whether process ``pid`` of ``host`` may still run (``True`` for other hosts)."""
    if host != socket.gethostname():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def _staging_owner(name: str) -> tuple[str, int] | None:
    """``(host, pid)`` encoded in a staging directory name, or ``None``."""
    parts = name[len(STAGING_PREFIX):].rsplit(".", 2)
    if len(parts) == 3 and parts[1].isdigit():
        return parts[0], int(parts[1])
    return None


def remove_stale_staging(out: Path) -> list[str]:
    """Remove staging directories of runs whose process is gone; returns their names."""
    gone = []
    for p in out.iterdir():
        if not p.name.startswith(STAGING_PREFIX) or p.is_symlink() or not p.is_dir():
            continue
        owner = _staging_owner(p.name)
        if owner is None or not pid_alive(*owner):
            shutil.rmtree(p, ignore_errors=True)
            gone.append(p.name)
    return gone


def read_run_manifest(out: Path) -> dict[str, Any] | None:
    """The manifest of the run that wrote ``out``, ``None`` if there is none."""
    p = out / MANIFEST
    if not p.exists():
        return None
    try:
        man = json.loads(p.read_text())
        if not (isinstance(man, dict) and man.get("tool") == "uavswarm"
                and isinstance(man.get("files"), list)
                and all(isinstance(f, str) and f and "/" not in f and not f.startswith(".")
                        for f in man["files"])):
            raise ValueError("not a uavswarm manifest")
    except (OSError, ValueError, UnicodeDecodeError):
        raise OutDirError(f"--out {shorten(str(out))}: {MANIFEST} is unreadable; this directory "
                          "was not written by uavswarm as it is now, choose another --out"
                          ) from None
    return man


def _write_manifest(out: Path, staging: Path, files: list[str], complete: bool,
                    run_id: str) -> None:
    """Write the manifest through a temporary file in ``staging`` (so a kill leaves nothing
    beside the results) and a rename."""
    from uavswarm.version import __version__

    body = {"tool": "uavswarm", "version": __version__, "run_id": run_id,
            "complete": complete, "files": sorted(files),
            "written_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    fd, tmp = tempfile.mkstemp(prefix=".manifest.", suffix=".tmp", dir=staging)
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o666 & ~mask)
    with os.fdopen(fd, "w") as f:
        json.dump(body, f, indent=1)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, out / MANIFEST)


@dataclass
class OutDir:
    """A claimed ``--out``: where to stage, what the previous run wrote, what is the user's."""

    path: Path
    created: list[Path]  # directories this run created (removed again if it fails)
    previous: list[str]  # files the previous run's manifest lists
    foreign: set[str]  # entries this run must never touch
    staging: Path | None  # where the results are written before publication
    run_id: str = field(default_factory=lambda: os.urandom(6).hex())

    def abandon(self) -> None:
        """Remove the staging directory, and ``--out`` itself if this run created it and it
        is empty again."""
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            self.staging = None
        _remove_empty(self.created)

    def publish(self) -> list[Path]:
        """Move the staged files into ``--out`` (the order of the module docstring)."""
        assert self.staging is not None
        staging, out = self.staging, self.path
        new = sorted(p.name for p in staging.iterdir() if not p.name.startswith("."))
        clash = [n for n in new if n in self.foreign]
        if clash:
            raise OutDirError(f"--out {shorten(str(out))}: {clash[0]!r} is not a file of an "
                              "earlier uavswarm run; move it away or choose another --out")
        with held_signals():
            if SENTINEL in self.previous:
                _remove(out / SENTINEL)
            _write_manifest(out, staging, sorted(set(self.previous) | set(new)), False,
                            self.run_id)
            trash = staging / ".previous"
            trash.mkdir()
            for name in self.previous:
                if name not in new and (out / name).exists() and not (out / name).is_symlink():
                    os.replace(out / name, trash / name)
            for name in new:
                if name == SENTINEL:
                    continue
                target = out / name
                if target.is_dir() and not target.is_symlink():
                    os.replace(target, trash / name)
                os.replace(staging / name, target)
            _write_manifest(out, staging, new, True, self.run_id)
            if SENTINEL in new:
                os.replace(staging / SENTINEL, out / SENTINEL)
        shutil.rmtree(staging, ignore_errors=True)
        self.staging = None
        return [out / n for n in new]


def _remove_empty(created: list[Path]) -> None:
    """Remove the directories a run created (deepest first), where they are empty again."""
    for d in reversed(created):
        with contextlib.suppress(OSError):
            d.rmdir()


def _remove(p: Path) -> None:
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p)
    else:
        p.unlink(missing_ok=True)


@contextlib.contextmanager
def held_signals() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block is done (the renames of a publication)."""
    sigs = {signal.SIGINT, signal.SIGTERM}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    except (AttributeError, ValueError, OSError):  # pragma: no cover - no pthread_sigmask
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def check_out_text(text: str, option: str = "--out") -> Path:
    """``--out`` as given: an empty or blank value is refused (it would mean the current
    directory)."""
    if not text.strip():
        raise OutDirError(f"{option} is empty; give a directory, e.g. {option} results")
    return Path(text)


def claim(out: Path, force: bool = False) -> OutDir:
    """Check ``out`` against the rule of the module docstring and create it if missing.

    Returns what :meth:`OutDir.publish` needs; raises :class:`OutDirError` (exit 2) before
    anything is written when ``out`` is a file, not writable, or holds another's files."""
    q = shorten(str(out))
    if out.is_symlink() and not out.exists():
        raise OutDirError(f"--out {q} is a broken symbolic link; give a directory")
    if out.exists() and not out.is_dir():
        raise OutDirError(f"--out {q} is an existing file; give a directory")
    created: list[Path] = []
    try:
        missing = [d for d in (out, *out.parents) if not d.exists()]
        out.mkdir(parents=True, exist_ok=True)
        created = list(reversed(missing))
        # the staging directory is the write test: same file system, so publication renames
        tag = f"{socket.gethostname().replace('.', '_')}.{os.getpid()}."
        staging = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX + tag, dir=out))
    except OSError as e:
        _remove_empty(created)
        raise OutDirError(f"--out {q} is not writable ({e.strerror or type(e).__name__}); "
                          "choose a writable directory") from None
    try:
        return _check_claim(out, force, created, staging)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        _remove_empty(created)
        raise


def _check_claim(out: Path, force: bool, created: list[Path], staging: Path) -> OutDir:
    q = shorten(str(out))
    remove_stale_staging(out)
    man = read_run_manifest(out)
    previous = [] if man is None else list(man["files"])
    entries = {p.name for p in out.iterdir()
               if not (p.name == MANIFEST or p.name.startswith(STAGING_PREFIX))}
    links = {n for n in previous if (out / n).is_symlink()}
    foreign = (entries - set(previous)) | links
    if foreign and not force:
        shown = ", ".join(repr(n) for n in sorted(foreign)[:3]) + (" ..." if len(foreign) > 3
                                                                   else "")
        why = ("holds files that no uavswarm run wrote" if man is None else
               "holds files that the earlier uavswarm run there did not write")
        raise OutDirError(f"--out {q} {why} ({shown}); give a new or empty directory, or "
                          "--force to write beside them (they are never replaced)")
    clash = [n for n in CORE_OUTPUTS if n in foreign]
    if clash:
        raise OutDirError(f"--out {q}: {clash[0]!r} is not a file of an earlier uavswarm run; "
                          "move it away or choose another --out")
    return OutDir(out, created, [n for n in previous if n not in links], foreign, staging)


def results_state(directory: Path) -> str:
    """``"complete"``, ``"incomplete"`` (an interrupted publication) or ``"unmanaged"``."""
    try:
        man = read_run_manifest(directory)
    except OutDirError:
        return "unmanaged"
    if man is None:
        return "unmanaged"
    ok = man.get("complete") is True and (directory / SENTINEL).exists() and all(
        (directory / f).exists() for f in man["files"])
    return "complete" if ok else "incomplete"
