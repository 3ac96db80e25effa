"""Generated sections of a docs page that another command owns: a page rewritten by one
command (``uavswarm figures --docs`` writes ``docs/results.md``) keeps the sections written
by others (``uavswarm robustness --docs``), each between its own markers::

    <!-- NAME:begin (uavswarm NAME --docs) -->
    ...
    <!-- NAME:end -->
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

_SECTION = re.compile(r"<!-- (\w+):begin[^\n]*-->\n.*?<!-- \1:end -->\n", re.S)


def begin(name: str) -> str:
    return f"<!-- {name}:begin (uavswarm {name} --docs) -->"


def end(name: str) -> str:
    return f"<!-- {name}:end -->"


def sections(text: str) -> list[str]:
    """The marked sections of ``text``, in order (each with its markers)."""
    return [m.group(0) for m in _SECTION.finditer(text)]


def compose(body: str, blocks: list[str]) -> str:
    """``body`` followed by the sections ``blocks``, one blank line before each."""
    return body.rstrip("\n") + "\n" + "".join("\n" + b for b in blocks)


def write_section(path: Path, name: str, text: str) -> None:
    """Put ``text`` into ``path`` as the section ``name`` (replacing an older one; the page's
    other text and sections are kept)."""
    old = path.read_text() if path.exists() else ""
    blocks = [b for b in sections(old) if not b.startswith(f"<!-- {name}:begin")]
    body = _SECTION.sub("", old)
    path.write_text(compose(body, [*blocks, f"{begin(name)}\n{text}{end(name)}\n"]))


def portable_arg(arg: str) -> str:
    """A command-line argument as a generated page quotes it: an absolute path (also in
    ``--opt=PATH``) relative to the current directory when it lies inside it, else only its
    last component -- the page is read on other machines, where the writer's paths mean
    nothing (the results directory's name does not change the results)."""
    key, eq, value = arg.partition("=") if arg.startswith("--") else ("", "", arg)
    path = Path(value)
    if not path.is_absolute():
        return arg
    try:
        rel = str(path.relative_to(Path.cwd()))
    except ValueError:
        rel = path.name
    return f"{key}{eq}{rel}"


def quoted_command(args: list[str]) -> str:
    """``uavswarm ARGS`` as a generated page quotes the command that wrote it
    (:func:`portable_arg` on each argument, shell-quoted)."""
    return shlex.join(["uavswarm", *(portable_arg(a) for a in args)])
