"""Sweep files: the schema (pydantic), validation and expansion into cases with content
hashed IDs (see :mod:`uavswarm.sweep.run` for the file format)."""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from uavswarm.config import (
    PRESETS,
    ConfigError,
    apply_overrides,
    build_scenario,
    first_error,
    parse_toml_text,
    read_toml,
    scenario_model,
)
from uavswarm.config.guards import MAX_KEY_PARTS, InputError, read_text_file
from uavswarm.errors import shorten
from uavswarm.params import NoPunning

MANIFEST = "sweep.json"
RESULTS = "results"
TRAJECTORIES = "trajectories"
LOCK = ".sweep.lock"
THREAD_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}
METRIC_PREFIX = "metric."
PARAM_PREFIX = "param."
MAX_CASES = 1_000_000
"""Most cases (axis combinations x seeds) one sweep may hold."""


class SweepError(ConfigError):
    """Invalid sweep input; the message is one line meant for the user."""


def package_version() -> str:
    """The installed uavswarm version (recorded with every sweep)."""
    from uavswarm.version import __version__

    return __version__


# ------------------------------------------------------------------------------ sweep schema
class _Strict(NoPunning):
    model_config = ConfigDict(extra="forbid", populate_by_name=True, allow_inf_nan=False)


class BaseSpec(_Strict):
    """The scenario every case starts from."""

    preset: str | None = Field(None, description="preset name (uavswarm.config.PRESETS)")
    file: str | None = Field(None, description="scenario TOML, relative to the sweep file")
    set: list[str] = Field(default_factory=list, description="key=value overrides")

    @model_validator(mode="after")
    def _one(self) -> BaseSpec:
        if (self.preset is None) == (self.file is None):
            raise ValueError("give exactly one of base.preset or base.file")
        if self.preset is not None and self.preset not in PRESETS:
            raise ValueError(f"base.preset {shorten(self.preset)} is unknown; allowed: "
                             f"{', '.join(PRESETS)}")
        return self


class SeedRange(_Strict):
    start: int = Field(0, ge=0, le=2**63 - 1 - MAX_CASES)
    count: int = Field(..., ge=1, le=MAX_CASES)


class ExecutionSpec(_Strict):
    """How cases run; none of it enters the case IDs."""

    batch_size: int = Field(0, ge=0, description="seeds per task (0: automatic)")
    max_batch: int = Field(16, ge=1, description="largest automatic batch")
    retries: int = Field(1, ge=0, description="extra attempts of a case that raises")
    trajectories: bool = Field(False, description="save decimated trajectories per case")
    decimate: int = Field(10, ge=1, description="keep every n-th recorded sample")
    flush_seconds: float = Field(2.0, ge=0, description="write a Parquet part at most this "
                                 "often (0: after every task)")


class SweepSpec(_Strict):
    name: str = Field("sweep", description="sweep name")
    description: str = ""
    plugins: list[str] = Field(default_factory=list, description="modules to import first, "
                               "here and on every worker")
    base: BaseSpec
    grid: dict[str, list[Any]] = Field(default_factory=dict, description="cartesian axes")
    zipped: list[dict[str, list[Any]]] = Field(default_factory=list, alias="zip",
                                               description="zipped axes, one table per group")
    seeds: int | list[int] | SeedRange = Field(1, description="count, list, or {start, count}",
                                                union_mode="left_to_right")
    execution: ExecutionSpec = Field(default_factory=ExecutionSpec)

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: int | list[int] | SeedRange) -> int | list[int] | SeedRange:
        if isinstance(v, int) and v < 1:
            raise ValueError("seeds must be a positive count, a list, or {start, count}")
        if isinstance(v, int) and v > MAX_CASES:
            raise ValueError(f"seeds = {v}: at most {MAX_CASES} seeds per sweep")
        if isinstance(v, list):
            if not v:
                raise ValueError("the seed list is empty")
            if len(v) > MAX_CASES:
                raise ValueError(f"{len(v)} seeds: at most {MAX_CASES} per sweep")
            if any(s < 0 or s >= 2**63 for s in v):
                raise ValueError("seeds must be >= 0 and < 2**63")
            seen: set[int] = set()
            dup = sorted({s for s in v if s in seen or seen.add(s)})  # type: ignore[func-returns-value]
            if dup:
                raise ValueError(f"duplicate seeds {dup[:10]}")
        return v

    def seed_list(self) -> list[int]:
        s = self.seeds
        if isinstance(s, int):
            return list(range(s))
        if isinstance(s, SeedRange):
            return list(range(s.start, s.start + s.count))
        return list(s)

    def axes(self) -> list[dict[str, list[Any]]]:
        """Factors of the product: one per grid key, one per zip table."""
        return [{k: v} for k, v in self.grid.items()] + list(self.zipped)


def _format_sweep_error(e: ValidationError, source: str) -> str:
    err, loc, msg = first_error(e)
    if err["type"] == "extra_forbidden":
        model: Any = SweepSpec
        for part in err["loc"][:-1]:
            is_model = isinstance(model, type) and issubclass(model, BaseModel)
            f = model.model_fields.get(str(part)) if is_model else None
            model = f.annotation if f is not None else None
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            model = SweepSpec
        allowed = ", ".join(f.alias or n for n, f in model.model_fields.items())
        last = str(err["loc"][-1])
        top = {f.alias or n for n, f in SweepSpec.model_fields.items()}
        if len(err["loc"]) > 1 and last in top:
            allowed += (f"; top-level keys such as {shorten(last)} go before the first [table]")
        return f"{source}: unknown key {shorten(loc)} (allowed here: {allowed})"
    if err["type"] == "missing":
        return f"{source}: {loc} is missing (e.g. [base] preset = \"paper-mission\")"
    if "input" in err and err["type"] not in ("value_error", "assertion_error") and loc:
        return f"{source}: {loc} = {shorten(err['input'])}: {msg[:1].lower() + msg[1:]}"
    return f"{source}: {loc + ': ' if loc else ''}{msg}"


def _check_key(key: str, source: str, where: str) -> list[str]:
    """Path of a config key, checked against the Scenario schema."""
    path = key.split(".")
    if any(not p for p in path):
        raise SweepError(f"{source}: {where} key {shorten(key)} is empty in part")
    if len(path) > MAX_KEY_PARTS:
        raise SweepError(f"{source}: {where} key {shorten(key)}: at most {MAX_KEY_PARTS} "
                         "dotted parts")
    if path == ["seed"]:
        raise SweepError(f"{source}: {where} key 'seed': vary seeds with the top-level `seeds`")
    model: Any = scenario_model()  # with the tables of the plug-in stages loaded
    for i, part in enumerate(path):
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            # a free-form dict (cruise.law_params, baseline.params): any sub-key
            if model is dict or getattr(model, "__origin__", None) is dict:
                return path
            raise SweepError(f"{source}: {where} key {shorten(key)}: "
                             f"{shorten('.'.join(path[:i]))} has no sub-keys")
        if part not in model.model_fields:
            prefix = ".".join(path[:i])
            raise SweepError(f"{source}: {where} key {shorten(key)}: unknown key {shorten(part)}"
                             f"{' in ' + repr(prefix) if prefix else ''} (allowed here: "
                             f"{', '.join(model.model_fields)})")
        model = model.model_fields[part].annotation
    return path


def _set_path(data: dict[str, Any], path: list[str], value: Any) -> dict[str, Any]:
    """Copy of ``data`` with ``data[path] = value`` (the leaf replaced, not merged)."""
    out = dict(data)
    if len(path) == 1:
        out[path[0]] = value
        return out
    sub = out.get(path[0])
    out[path[0]] = _set_path(sub if isinstance(sub, dict) else {}, path[1:], value)
    return out


def _display(values: list[Any]) -> list[Any]:
    """Axis values as one Parquet-friendly column type (numbers, bools, str or JSON text)."""
    if all(isinstance(v, bool) for v in values):
        return list(values)
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return [float(v) for v in values] if any(isinstance(v, float) for v in values) \
            else list(values)
    if all(isinstance(v, str) for v in values):
        return list(values)
    return [v if isinstance(v, str) else json.dumps(v, sort_keys=True) for v in values]


def _digest(obj: Any, n: int = 20) -> str:
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:n]


def case_id(config: dict[str, Any], seed: int, version: str) -> str:
    """ID of a case: hash of (resolved config JSON with ``seed`` set, seed, package version)."""
    return _digest({"config": {**config, "seed": seed}, "seed": seed, "version": version})


@dataclass(frozen=True)
class Case:
    case_id: str
    group_id: str
    seed: int
    params: dict[str, Any]


@dataclass
class Sweep:
    """A validated, expanded sweep."""

    spec: SweepSpec
    source: str
    text: str
    version: str
    axis_keys: list[str]
    groups: dict[str, dict[str, Any]]  # group_id -> resolved config (JSON, seed 0)
    group_params: dict[str, dict[str, Any]]
    cases: list[Case] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.cases)


def parse_sweep(text: str, source: str = "sweep", base_dir: str | Path = ".") -> Sweep:
    """Validate and expand a sweep file's text; raises :class:`SweepError` (one line)."""
    try:
        raw = parse_toml_text(text, source)
    except ConfigError as e:
        raise SweepError(str(e)) from None
    try:
        spec = SweepSpec.model_validate(raw)
    except ValidationError as e:
        raise SweepError(_format_sweep_error(e, source)) from None
    return expand(spec, source, base_dir, text)


def load_sweep(path: str | Path) -> Sweep:
    p = Path(path)
    try:
        text = read_text_file(p, f"sweep file {shorten(str(p))}")
    except InputError as e:
        raise SweepError(str(e)) from None
    return parse_sweep(text, str(p), p.parent)


def _base_data(spec: SweepSpec, source: str, base_dir: Path) -> tuple[dict[str, Any], str]:
    b = spec.base
    if b.preset is not None:
        data, where = dict(PRESETS[b.preset]), f"preset {b.preset}"
    else:
        file = Path(str(b.file))  # BaseSpec: a preset or a file
        p = file if file.is_absolute() else base_dir / file
        try:
            data = read_toml(p, f"{source}: base.file {shorten(str(p))}")
        except ConfigError as e:
            raise SweepError(str(e)) from None
        where = str(p)
    if b.set:
        try:
            data = apply_overrides(data, b.set)
        except ConfigError as e:
            raise SweepError(f"{source}: base.set: {e}") from None
    try:
        build_scenario(data, f"{source}: base ({where})")
    except ConfigError as e:
        raise SweepError(str(e)) from None
    return data, where


def expand(spec: SweepSpec, source: str = "sweep", base_dir: str | Path = ".",
           text: str = "") -> Sweep:
    """Cases of ``spec``: the product of its axes times its seeds, each config validated.
    The sweep's ``plugins`` are imported first and join every case's ``plugins``."""
    from uavswarm.config.plugins import PluginError, load_plugins

    n_cases = len(spec.seed_list()) if not isinstance(spec.seeds, int) else spec.seeds
    for table in spec.axes():
        n_cases *= max((len(v) for v in table.values()), default=1)
    if n_cases > MAX_CASES:
        raise SweepError(f"{source}: {n_cases:.3g} cases (axes x seeds); at most {MAX_CASES} "
                         "per sweep: split it into several sweeps or use fewer seeds")
    try:
        load_plugins(spec.plugins)
    except PluginError as e:
        raise SweepError(f"{source}: plugins: {e}") from None
    base, _ = _base_data(spec, source, Path(base_dir))
    if spec.plugins:
        have = list(base.get("plugins", []) or [])
        base = {**base, "plugins": have + [m for m in spec.plugins if m not in have]}
    version = package_version()
    factors: list[list[dict[str, tuple[list[str], Any, Any]]]] = []
    seen_keys: dict[str, str] = {}
    for i, table in enumerate(spec.axes()):
        where = "grid" if i < len(spec.grid) else f"zip[{i - len(spec.grid)}]"
        if not table:
            raise SweepError(f"{source}: {where} is empty; give at least one key = [values]")
        lengths = {k: len(v) for k, v in table.items()}
        for key, values in table.items():
            if key in seen_keys:
                raise SweepError(f"{source}: {where} key {shorten(key)} is already an axis in "
                                 f"{seen_keys[key]}; each key may vary in one place only")
            seen_keys[key] = where
            if not values:
                raise SweepError(f"{source}: {where}.{key} is an empty list; give values")
        if len(set(lengths.values())) > 1:
            raise SweepError(f"{source}: {where}: zipped lists must have equal lengths, got "
                             + ", ".join(f"{k}={n}" for k, n in lengths.items()))
        paths = {k: _check_key(k, source, where) for k in table}
        shown = {k: _display(v) for k, v in table.items()}
        n = next(iter(lengths.values()))
        factors.append([{k: (paths[k], table[k][j], shown[k][j]) for k in table}
                        for j in range(n)])
    seeds = spec.seed_list()
    batch = spec.execution.batch_size or spec.execution.max_batch
    groups: dict[str, dict[str, Any]] = {}
    group_params: dict[str, dict[str, Any]] = {}
    cases: list[Case] = []
    for combo in itertools.product(*factors):
        data = base
        params: dict[str, Any] = {}
        for assign in combo:
            for key, (path, value, shown_v) in assign.items():
                data = _set_path(data, path, value)
                params[key] = shown_v
        label = ", ".join(f"{k}={shorten(v, 40)}" for k, v in params.items()) or "base"
        try:
            cfg = build_scenario(data, f"{source}: case {label}")
        except ConfigError as e:
            raise SweepError(str(e)) from None
        too_big = cfg.resource_error(min(len(seeds), batch), stream=False)
        if too_big is not None:
            raise SweepError(f"{source}: case {label}: {too_big} (a task runs up to {batch} "
                             "seeds at once: lower execution.batch_size or max_batch)")
        resolved = cfg.model_dump(mode="json")
        resolved["seed"] = 0
        gid = _digest({"config": resolved, "version": version})
        if gid in groups:
            other = ", ".join(f"{k}={shorten(v, 40)}" for k, v in group_params[gid].items())
            raise SweepError(f"{source}: cases {label} and {other} resolve to the same "
                             "configuration; remove the duplicate axis value")
        groups[gid] = resolved
        group_params[gid] = params
        for s in seeds:
            cases.append(Case(case_id(resolved, s, version), gid, s, params))
    return Sweep(spec, source, text, version, list(seen_keys), groups, group_params, cases)
