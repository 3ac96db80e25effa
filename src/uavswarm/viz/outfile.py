"""The one output file of ``uavswarm animate`` / ``uavswarm report``.

Each command writes a single file.  It is written under a hidden temporary name next to the
target and renamed into place when complete, so an interrupted command leaves no half-written
file.  An existing file at the target is replaced only when it carries :data:`MARKER` (a file
these commands wrote before: the MP4 ``comment`` tag, a GIF comment block, the HTML
``generator`` meta tag) or when the user passes ``--force``; anything else is refused.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

MARKER = "written by uavswarm"


class OutputError(ValueError):
    """The output path cannot be written (message names the fix)."""


def ours(path: Path) -> bool:
    """Whether ``path`` is a file carrying :data:`MARKER` (read in 16 MiB blocks)."""
    mark = MARKER.encode()
    tail = b""
    with open(path, "rb") as fh:
        while block := fh.read(1 << 24):
            if mark in tail + block:
                return True
            tail = block[-len(mark):]
    return False


def check_target(path: Path, suffixes: tuple[str, ...], force: bool, option: str = "--out"
                 ) -> Path:
    """Validate the output path before any work: the suffix, the parent directory, and no
    foreign file in the way (unless ``force``)."""
    if path.suffix.lower() not in suffixes:
        raise OutputError(f"{option} {str(path)!r}: the file name must end in "
                          f"{' or '.join(suffixes)}")
    if path.is_dir():
        raise OutputError(f"{option} {str(path)!r} is a directory; give a file name ending in "
                          f"{suffixes[0]}")
    if path.exists() and not force and not ours(path):
        raise OutputError(f"{option} {str(path)!r} exists and was not written by uavswarm; "
                          "choose another name or pass --force to replace it")
    parent = path.parent
    if parent.exists() and not parent.is_dir():
        raise OutputError(f"{option} {str(path)!r}: {str(parent)!r} is not a directory")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise OutputError(f"{option} {str(path)!r}: cannot write in {str(parent)!r} "
                          f"({e.strerror}); choose a writable place") from None
    return path


@contextlib.contextmanager
def staged(path: Path) -> Iterator[Path]:
    """A temporary path next to ``path`` (same suffix) that is renamed to ``path`` when the
    block finishes, and removed when it raises."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".partial{path.suffix}",
                               dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def add_gif_comment(path: Path, text: str) -> None:
    """Insert a GIF Comment Extension block (``0x21 0xFE``) holding ``text`` before the
    trailer byte ``0x3B``."""
    data = path.read_bytes()
    if not data.endswith(b"\x3b"):
        raise ValueError(f"{path}: not a complete GIF file")
    body = text.encode("ascii")[:255]
    path.write_bytes(data[:-1] + b"\x21\xfe" + bytes([len(body)]) + body + b"\x00\x3b")
