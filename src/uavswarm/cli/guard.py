"""One error path for every ``uavswarm`` command: one line, user text never read as markup.

Every command is registered on a :class:`App` (the main app, the ``sweep`` sub-app and any
command added later with ``app.command()``), which wraps it in :func:`guarded`:

* :class:`~uavswarm.errors.ConfigError` (bad input) -> ``error: <one line>`` on stderr, exit 2;
* SIGTERM is turned into the same clean-up path as Ctrl-C (``finally`` blocks run, staging is
  removed), exit 143 (130 for Ctrl-C);
* any other exception -> ``error: internal error: <type>: <first line>``, exit 1, without a
  traceback unless ``UAVSWARM_DEBUG=1``.

Messages pass through :func:`one_line` (whitespace collapsed, cut to :data:`MAX_LINE`
characters) and are printed as plain text, so ``[/x]`` in a file name or a scenario name is
shown as typed.  Tables and progress bars that show user text use :func:`plain` /
:func:`escape` the same way.
"""

from __future__ import annotations

import contextlib
import functools
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from typing import Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape as _rich_escape
from rich.text import Text

from uavswarm.errors import ConfigError, one_line

EXIT_INPUT = 2
"""Bad input: config, flags, files, ``--out``."""
EXIT_FAILED = 1
"""The work itself failed (a diverged simulation, failed sweep cases, an internal error)."""
EXIT_STRICT = 3
"""``run --strict``: the run finished and wrote its results, but UAVs collided."""
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143

err_console = Console(stderr=True, highlight=False)
console = Console()


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so clean-up runs as on Ctrl-C."""


def escape(text: object) -> str:
    """``text`` with Rich markup escaped (for format strings that also hold our own markup)."""
    return _rich_escape(str(text))


def plain(text: object, style: str = "") -> Text:
    """``text`` as a Rich :class:`~rich.text.Text`: printed as typed, never parsed as markup."""
    return Text(str(text), style=style)


def warn(msg: str) -> None:
    """One warning line on stderr."""
    err_console.print(Text.assemble(("warning: ", "bold yellow"), one_line(msg)), soft_wrap=True)


def fail(msg: str, code: int = EXIT_INPUT) -> NoReturn:
    """Print ``error: <msg>`` on one line of stderr and exit with ``code`` (2 = bad input)."""
    err_console.print(Text.assemble(("error: ", "bold red"), one_line(msg)), soft_wrap=True)
    raise typer.Exit(code)


_terminating = threading.Event()


def check_terminated() -> None:
    """Raise :class:`Terminated` if a SIGTERM arrived that could not be raised where it landed
    (a checkpoint for long loops, e.g. the progress callback of a run)."""
    if _terminating.is_set():
        raise Terminated()


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """While inside, SIGTERM raises :class:`Terminated` in the main thread (no-op elsewhere).

    A signal that lands in a finalizer (a weakref callback, ``__del__``) cannot propagate from
    there: Python would print "Exception ignored" and go on.  It is kept instead (no message)
    and raised at the next :func:`check_terminated`, or when the command returns."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        _terminating.set()
        raise Terminated()

    previous_hook = sys.unraisablehook

    def unraisable(u: Any) -> None:
        if not isinstance(u.exc_value, Terminated):
            previous_hook(u)

    previous = signal.signal(signal.SIGTERM, handler)
    sys.unraisablehook = unraisable
    _terminating.clear()
    try:
        yield
        check_terminated()
    finally:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = previous_hook
        _terminating.clear()


def guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Wrap a command: the one error path described in the module docstring.  Idempotent:
    a command function defined with ``@guarded`` (to work on any Typer app) is not wrapped
    again by :class:`App`."""

    if getattr(fn, "__uavswarm_guarded__", False):
        return fn

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            with sigterm_as_interrupt():
                return fn(*args, **kwargs)
        except ConfigError as e:
            fail(str(e))
        except Terminated:
            err_console.print("terminated; nothing half-written was left in --out")
            raise typer.Exit(EXIT_TERMINATED) from None
        except KeyboardInterrupt:
            err_console.print("interrupted; nothing half-written was left in --out")
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except (typer.Exit, typer.Abort, SystemExit):
            raise
        except Exception as e:
            import click

            if isinstance(e, click.ClickException) or os.environ.get("UAVSWARM_DEBUG"):
                raise
            first = (str(e).strip().splitlines() or [""])[0]
            fail(f"internal error: {type(e).__name__}: {first} (a bug: please report it; "
                 "UAVSWARM_DEBUG=1 shows the traceback)", code=EXIT_FAILED)

    wrapper.__uavswarm_guarded__ = True  # type: ignore[attr-defined]
    return wrapper


class App(typer.Typer):
    """A Typer app whose every command goes through :func:`guarded`."""

    def command(self, *args: Any, **kwargs: Any) -> Callable[[Callable[..., Any]], Any]:
        register = super().command(*args, **kwargs)

        def decorator(fn: Callable[..., Any]) -> Any:
            register(guarded(fn))
            return fn

        return decorator


def run_app(app: typer.Typer, **kwargs: Any) -> None:
    """Console entry: run ``app``; a signal before a command started exits quietly too."""
    try:
        app(**kwargs)
    except KeyboardInterrupt:
        err_console.print("interrupted; nothing half-written was left in --out")
        sys.exit(EXIT_INTERRUPTED)
