"""Scenario loading: TOML files and presets, ``--set`` overrides, plug-ins first, and one-line
validation errors (:func:`format_validation_error` names the field, the bad value and what is
allowed)."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError
from pydantic_core import ErrorDetails

from uavswarm.config.guards import (
    MAX_KEY_PARTS,
    InputError,
    check_depth,
    parse_toml,
    read_toml_file,
)
from uavswarm.config.presets import PRESETS
from uavswarm.config.schema import Scenario, scenario_model
from uavswarm.errors import ConfigError, shorten
from uavswarm.params import lower_first


def deep_update(base: dict[str, Any], upd: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in upd.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_update(out[k], v)
        else:
            out[k] = v
    return out


def parse_override(item: str) -> tuple[list[str], Any]:
    """``"a.b.c=value"`` -> (["a", "b", "c"], value parsed as TOML, else a plain string)."""
    if "=" not in item:
        raise ConfigError(f"--set {shorten(item)}: expected key=value, e.g. --set cluster.k=2")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set {shorten(item)}: empty key")
    if key.count(".") >= MAX_KEY_PARTS:
        raise ConfigError(f"--set {shorten(key)}: at most {MAX_KEY_PARTS} dotted parts")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    except (RecursionError, ValueError, MemoryError, OverflowError):
        raise ConfigError(f"--set {shorten(key)}: the value is nested too deeply or is a number "
                          "too large to read") from None
    try:
        check_depth(value, f"--set {shorten(key)}")
    except InputError as e:
        raise ConfigError(str(e)) from None
    return key.split("."), value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    out = dict(data)
    for item in overrides:
        path, value = parse_override(item)
        nested: Any = value
        for part in reversed(path):
            nested = {part: nested}
        out = deep_update(out, nested)
    return out


_TYPE_MESSAGES = {
    "model_type": "must be a table of keys, e.g. [{loc}] or {loc} = {{...}}",
    "model_attributes_type": "must be a table of keys, e.g. [{loc}] or {loc} = {{...}}",
    "dict_type": "must be a table of keys, e.g. {loc} = {{...}}",
    "finite_number": "must be a finite number (not nan or inf)",
}


def first_error(e: ValidationError) -> tuple[ErrorDetails, str, str]:
    """The first error of ``e`` as ``(error, dotted location, message)``, the message without
    pydantic's ``"Value error, "`` prefix and never naming an internal class (shared by the
    scenario and sweep error lines)."""
    err = e.errors()[0]
    loc = ".".join(str(x) for x in err["loc"])
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if err["type"] in _TYPE_MESSAGES:
        msg = _TYPE_MESSAGES[err["type"]].format(loc=loc or "table")
    return err, loc, msg


def format_validation_error(e: ValidationError, source: str = "config") -> str:
    """One line: ``source: field = value: what is allowed``."""
    err, loc, msg = first_error(e)
    if err["type"] == "extra_forbidden":
        parent: Any = scenario_model()
        for part in err["loc"][:-1]:
            ann = parent.model_fields.get(str(part))
            parent = ann.annotation if ann is not None else None
            if not (isinstance(parent, type) and issubclass(parent, BaseModel)):
                break
        allowed = (", ".join(parent.model_fields) if isinstance(parent, type)
                   and issubclass(parent, BaseModel) else "see docs/cli.md")
        return f"{source}: unknown key {shorten(loc)} (allowed here: {allowed})"
    if "input" in err and loc and not isinstance(err["input"], dict | BaseModel):
        if err["type"] not in ("value_error", "assertion_error"):
            msg = lower_first(msg)
        return f"{source}: {loc} = {shorten(err['input'])}: {msg}"
    where = f"{loc}: " if loc else ""
    return f"{source}: {where}{msg}"


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The TOML table in ``path``; a missing, unreadable or bad file is a one-line
    :class:`ConfigError` that starts with ``what`` (e.g. ``"scenario file 'x.toml'"``)."""
    try:
        return read_toml_file(path, what)
    except InputError as e:
        raise ConfigError(str(e)) from None


def parse_toml_text(text: str, what: str) -> dict[str, Any]:
    """TOML text as a table; bad TOML is a one-line :class:`ConfigError`."""
    try:
        return parse_toml(text, what)
    except InputError as e:
        raise ConfigError(str(e)) from None


def build_scenario(data: dict[str, Any], source: str = "config") -> Scenario:
    """Validate ``data`` into a :class:`Scenario`, importing its ``plugins`` first (their laws,
    plants, ... are then known to the validation)."""
    from uavswarm.config.plugins import PluginError, load_plugins

    plugins = data.get("plugins", [])
    if not isinstance(plugins, list) or not all(isinstance(m, str) for m in plugins):
        raise ConfigError(f"{source}: plugins = {plugins!r}: must be a list of module names")
    try:
        load_plugins(plugins)
    except PluginError as e:
        raise ConfigError(f"{source}: plugins: {e}") from None
    try:
        return scenario_model()(**data)
    except ValidationError as e:
        raise ConfigError(format_validation_error(e, source)) from None
    except (RecursionError, MemoryError, OverflowError, ValueError, TypeError) as e:
        raise ConfigError(f"{source}: cannot be read as a scenario ({type(e).__name__}: "
                          f"{shorten(str(e), 120)})") from None


def load_scenario(path: str | Path | None = None, preset: str | None = None,
                  overrides: list[str] | None = None, plugins: list[str] | None = None
                  ) -> Scenario:
    """Scenario from a TOML file or a preset, with ``key=value`` overrides applied on top and
    ``plugins`` (e.g. from ``--plugin``) added to its ``plugins`` list."""
    if path is not None and preset is not None:
        raise ConfigError("give either a scenario FILE or --preset, not both")
    data: dict[str, Any] = {}
    source = "config"
    if preset is not None:
        if preset not in PRESETS:
            raise ConfigError(f"--preset {shorten(preset)}: unknown preset; allowed: "
                              f"{', '.join(PRESETS)}")
        data = PRESETS[preset]
        source = f"preset {preset}"
    elif path is not None:
        p = Path(path)
        data = read_toml(p, f"scenario file {shorten(str(p))}")
        source = str(p)
    if overrides:
        data = apply_overrides(data, overrides)
        source = f"{source} with --set"
    if plugins:
        have = list(data.get("plugins", []) or [])
        data = {**data, "plugins": have + [m for m in plugins if m not in have]}
    return build_scenario(data, source)


def schema_rows(model: type[BaseModel] | None = None, prefix: str = ""
                ) -> list[tuple[str, str, str]]:
    """``(key, default, description)`` for every leaf field of ``model`` (default: the
    scenario with the tables of the stages registered now; docs/cli.md)."""
    model = scenario_model() if model is None else model
    rows: list[tuple[str, str, str]] = []
    for name, f in model.model_fields.items():
        ann = f.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            rows.extend(schema_rows(ann, f"{prefix}{name}."))
            continue
        default = (f.default if f.default_factory is None
                   else f.get_default(call_default_factory=True))
        rows.append((f"{prefix}{name}", repr(default), f.description or ""))
    return rows

