"""Input guards shared by the scenario and sweep schemas: safe TOML reading, nesting and size
limits, no type punning (``true`` is not a number, ``"yes"`` is not a boolean), and the
memory/step-count estimate checked at load.

Each guard raises :class:`~uavswarm.config.ConfigError`-compatible ``ValueError`` text that
names the field and the fix, on one line; none of them lets a Python error (``UnicodeDecodeError``,
``RecursionError``, ``MemoryError``, ``OverflowError``) reach the user.
"""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path
from typing import Any

from uavswarm.errors import one_line

MAX_FILE_BYTES = 4 * 1024 * 1024
"""Largest scenario or sweep file read (a scenario is a few hundred bytes)."""
MAX_DEPTH = 16
"""Deepest nesting of tables and lists accepted (the schema needs 4)."""
MAX_KEY_PARTS = 8
"""Most dotted parts in a ``--set`` or axis key."""
MAX_STEPS = 20_000_000
"""Most control periods of one run (``time.duration / time.Tc``)."""
MEMORY_FRACTION = 0.8
"""Share of the machine's physical memory one run's record may take."""


class InputError(ValueError):
    """Unreadable input: the message is one line meant for the user."""


def parse_toml(text: str, what: str) -> dict[str, Any]:
    """Parse TOML text; bad TOML, too deep nesting or a huge integer is one line."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{what}: not valid TOML: {one_line(e, 160)}") from None
    except RecursionError:
        raise InputError(f"{what}: nested too deeply (at most {MAX_DEPTH} levels of tables and "
                         "lists)") from None
    except (ValueError, MemoryError, OverflowError) as e:
        if "digits" in str(e):  # Python's limit on int() of long digit strings
            raise InputError(f"{what}: a number has more than 4300 digits; give a value in "
                             "range") from None
        raise InputError(f"{what}: not valid TOML: {one_line(e, 160)}") from None
    check_depth(data, what)
    return data


def read_text_file(path: Path, what: str) -> str:
    """The UTF-8 text of ``path``: a missing file, a directory, an unreadable, huge or
    non-UTF-8 file is one :class:`InputError` line starting with ``what``."""
    try:
        if path.is_dir():
            raise InputError(f"{what} is a directory; give a TOML file")
        if not path.is_file():
            raise InputError(f"{what} not found")
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise InputError(f"{what} is {size} bytes; a scenario or sweep file is at most "
                             f"{MAX_FILE_BYTES} bytes")
        data = path.read_bytes()
    except OSError as e:
        raise InputError(f"{what}: cannot read it ({e.strerror or type(e).__name__})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(f"{what}: not UTF-8 text (byte {e.start} is {data[e.start]:#04x}); "
                         "save it as UTF-8 TOML") from None


def read_toml_file(path: Path, what: str) -> dict[str, Any]:
    """The TOML table in ``path`` (:func:`read_text_file`, then :func:`parse_toml`)."""
    return parse_toml(read_text_file(path, what), what)


def check_depth(obj: Any, what: str, limit: int = MAX_DEPTH) -> None:
    """Refuse tables/lists nested deeper than ``limit`` (iteratively: no recursion)."""
    stack: list[tuple[Any, int]] = [(obj, 0)]
    while stack:
        o, d = stack.pop()
        if d > limit:
            raise InputError(f"{what}: nested too deeply (at most {limit} levels of tables "
                             "and lists)")
        if isinstance(o, dict):
            stack.extend((v, d + 1) for v in o.values())
        elif isinstance(o, list | tuple):
            stack.extend((v, d + 1) for v in o)


def finite_error(value: Any) -> str | None:
    """Why a resolved parameter dict value is not a finite number (``None`` if it is)."""
    if isinstance(value, float) and not math.isfinite(value):
        return "must be a finite number"
    return None


# ------------------------------------------------------------------------------ resources
def physical_memory() -> int:
    """Bytes of physical memory of this machine (``UAVSWARM_MEMORY_BYTES`` overrides)."""
    env = os.environ.get("UAVSWARM_MEMORY_BYTES")
    if env:
        return int(env)
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - no sysconf
        return 16 * 2**30


def _gib(n: float) -> str:
    return f"{n / 2**30:.3g} GiB"


def resource_error(n_steps: float, record_values: float, n_agents: int, n_seeds: int,
                   record_every: int, keep_every: int | None) -> str | None:
    """Why a run cannot fit (one line naming the estimate and the key that fixes it), or None.

    The in-memory record holds ``record_values`` float64 values (only every ``keep_every``-th
    sample when streamed; twice during assembly) plus the per-step minimum distance."""
    if not math.isfinite(n_steps) or n_steps > MAX_STEPS:
        return (f"time.duration / time.Tc = {n_steps:.3g} control periods; at most "
                f"{MAX_STEPS:.0e}: raise time.Tc or shorten time.duration")
    kept = record_values / keep_every if keep_every else record_values
    need = 8 * (2 * kept + 2 * n_seeds * (n_steps + 1) + 64 * n_seeds * n_agents)
    have = MEMORY_FRACTION * physical_memory()
    if need <= have:
        return None
    fix = [f"raise time.record_every (now {record_every})"]
    if keep_every is None:
        fix.append('set output.stream = "on"')
    else:
        fix.append(f"raise output.keep_every (now {keep_every})")
    fix.append("lower n_agents or the seeds")
    return (f"the run's record needs about {_gib(need)} of memory, more than "
            f"{MEMORY_FRACTION:.0%} of this machine's {_gib(physical_memory())}: "
            + ", ".join(fix))
