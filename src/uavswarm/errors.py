"""Errors a user sees and the text helpers that make them one line.

:class:`ConfigError` is bad input (a scenario, a sweep file, a flag): its message is one line
naming the field, the value and what is allowed.  :func:`one_line` and :func:`shorten` are how
every message is made one line and how it echoes a user's value.  The command line's error path
(exit codes, SIGTERM, no tracebacks) is :mod:`uavswarm.cli.guard`.
"""

from __future__ import annotations

MAX_LINE = 400
"""Longest error line printed; longer ones are cut (a value can be a million characters)."""


def one_line(msg: object, limit: int = MAX_LINE) -> str:
    """``msg`` on one line (every run of whitespace becomes one space), at most ``limit``
    characters (cut with an ellipsis)."""
    text = " ".join(str(msg).split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


def shorten(value: object, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters: how error lines echo a user's value."""
    r = repr(value)
    return r if len(r) <= limit else f"{r[: limit - 12]}… ({len(r)} chars)"


class ConfigError(ValueError):
    """Invalid input; the message is one line meant for the user (made one line and cut to
    :data:`MAX_LINE` characters here, whoever raises it)."""

    def __init__(self, msg: object = "") -> None:
        super().__init__(one_line(msg))
