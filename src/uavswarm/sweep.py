"""Parameter sweeps and Monte-Carlo on Dask distributed.

A sweep file (TOML) names a base scenario (a preset or a scenario file, plus ``key=value``
overrides), axes to vary and seeds::

    name = "laws-x-schedules"
    seeds = 50                           # or [0, 3, 7], or {start = 100, count = 50}

    [base]
    preset = "paper-mission"             # or file = "scenario.toml" (relative to this file)
    set = ["time.duration=60"]

    [grid]                               # cartesian product
    "cruise.law" = ["clrco", "power"]
    "field.schedule" = ["segmented", "fixed"]

    [[zip]]                              # varied together (equal lengths); one more factor
    "cluster.k" = [1.0, 5.0]
    "cluster.k_omega" = [0.5, 2.0]

    [execution]
    batch_size = 0                       # 0: automatic; seeds of one config per task
    retries = 1                          # extra attempts of a case that raises
    trajectories = false                 # save decimated per-case trajectories
    decimate = 10

Every case is one resolved :class:`~uavswarm.config.Scenario` and a seed.  Its ID hashes the
resolved config JSON, the seed and the package version, so a rerun of the same command skips
what is finished and a changed config or version runs again.  Cases that differ only by seed are
batched into one task and simulated as one vectorised batch by
:func:`~uavswarm.mission.run_scenario`.

Results are written by the driver only (never by workers): every finished task's rows go to
Parquet part files under ``DIR/results`` written to a hidden temporary name and renamed, so a
killed sweep never leaves a file that reads as complete, and a task that Dask reran after a
worker died is recorded once.  ``DIR/sweep.json`` (the manifest) lists every case.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import socket
import sys
import time
import tomllib
import traceback
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from uavswarm.config import (
    PRESETS,
    ConfigError,
    Scenario,
    apply_overrides,
    build_scenario,
    first_error,
    read_toml,
)
from uavswarm.plugins import loaded
from uavswarm.stats import mean_ci

MANIFEST = "sweep.json"
RESULTS = "results"
TRAJECTORIES = "trajectories"
LOCK = ".sweep.lock"
THREAD_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}
METRIC_PREFIX = "metric."
PARAM_PREFIX = "param."


class SweepError(ConfigError):
    """Invalid sweep input; the message is one line meant for the user."""


def package_version() -> str:
    import uavswarm

    v = getattr(uavswarm, "__version__", None)
    if v is None:
        from importlib.metadata import PackageNotFoundError, version

        try:
            v = version("uavswarm")
        except PackageNotFoundError:  # pragma: no cover - source tree without metadata
            v = "0+unknown"
    return str(v)


# ------------------------------------------------------------------------------ sweep schema
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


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
            raise ValueError(f"base.preset {self.preset!r} is unknown; allowed: "
                             f"{', '.join(PRESETS)}")
        return self


class SeedRange(_Strict):
    start: int = Field(0, ge=0)
    count: int = Field(..., ge=1)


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
    seeds: int | list[int] | SeedRange = Field(1, description="count, list, or {start, count}")
    execution: ExecutionSpec = Field(default_factory=ExecutionSpec)

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: int | list[int] | SeedRange) -> int | list[int] | SeedRange:
        if isinstance(v, int) and v < 1:
            raise ValueError("seeds must be a positive count, a list, or {start, count}")
        if isinstance(v, list):
            if not v:
                raise ValueError("the seed list is empty")
            if any(s < 0 for s in v):
                raise ValueError("seeds must be >= 0")
            dup = sorted({s for s in v if v.count(s) > 1})
            if dup:
                raise ValueError(f"duplicate seeds {dup}")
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
            f = model.model_fields.get(str(part)) if isinstance(model, type) else None
            model = f.annotation if f is not None else None
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            model = SweepSpec
        allowed = ", ".join(f.alias or n for n, f in model.model_fields.items())
        last = str(err["loc"][-1])
        top = {f.alias or n for n, f in SweepSpec.model_fields.items()}
        if len(err["loc"]) > 1 and last in top:
            allowed += (f"; top-level keys such as {last!r} go before the first [table]")
        return f"{source}: unknown key {loc!r} (allowed here: {allowed})"
    if err["type"] == "missing":
        return f"{source}: {loc} is missing (e.g. [base] preset = \"paper-mission\")"
    if "input" in err and err["type"] not in ("value_error", "assertion_error") and loc:
        return f"{source}: {loc} = {err['input']!r}: {msg.lower()}"
    return f"{source}: {loc + ': ' if loc else ''}{msg}"


def _check_key(key: str, source: str, where: str) -> list[str]:
    """Path of a config key, checked against the Scenario schema."""
    path = key.split(".")
    if any(not p for p in path):
        raise SweepError(f"{source}: {where} key {key!r} is empty in part")
    if path == ["seed"]:
        raise SweepError(f"{source}: {where} key 'seed': vary seeds with the top-level `seeds`")
    model: Any = Scenario
    for i, part in enumerate(path):
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            # a free-form dict (cruise.law_params, baseline.params): any sub-key
            if model is dict or getattr(model, "__origin__", None) is dict:
                return path
            raise SweepError(f"{source}: {where} key {key!r}: "
                             f"{'.'.join(path[:i])!r} has no sub-keys")
        if part not in model.model_fields:
            prefix = ".".join(path[:i])
            raise SweepError(f"{source}: {where} key {key!r}: unknown key {part!r}"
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
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{source}: not valid TOML: {e}") from None
    try:
        spec = SweepSpec.model_validate(raw)
    except ValidationError as e:
        raise SweepError(_format_sweep_error(e, source)) from None
    return expand(spec, source, base_dir, text)


def load_sweep(path: str | Path) -> Sweep:
    p = Path(path)
    if not p.is_file():
        raise SweepError(f"sweep file {str(p)!r} not found")
    return parse_sweep(p.read_text(), str(p), p.parent)


def _base_data(spec: SweepSpec, source: str, base_dir: Path) -> tuple[dict[str, Any], str]:
    b = spec.base
    if b.preset is not None:
        data, where = dict(PRESETS[b.preset]), f"preset {b.preset}"
    else:
        p = Path(b.file) if Path(b.file).is_absolute() else base_dir / b.file  # type: ignore[arg-type]
        try:
            data = read_toml(p, f"{source}: base.file {str(p)!r}")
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
    from uavswarm.plugins import PluginError, load_plugins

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
                raise SweepError(f"{source}: {where} key {key!r} is already an axis in "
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
        label = ", ".join(f"{k}={v!r}" for k, v in params.items()) or "base"
        try:
            cfg = build_scenario(data, f"{source}: case {label}")
        except ConfigError as e:
            raise SweepError(str(e)) from None
        resolved = cfg.model_dump(mode="json")
        resolved["seed"] = 0
        gid = _digest({"config": resolved, "version": version})
        if gid in groups:
            other = ", ".join(f"{k}={v!r}" for k, v in group_params[gid].items())
            raise SweepError(f"{source}: cases {label} and {other} resolve to the same "
                             "configuration; remove the duplicate axis value")
        groups[gid] = resolved
        group_params[gid] = params
        for s in seeds:
            cases.append(Case(case_id(resolved, s, version), gid, s, params))
    return Sweep(spec, source, text, version, list(seen_keys), groups, group_params, cases)


# ------------------------------------------------------------------------------ tasks
def plan_tasks(sweep: Sweep, cases: list[Case], n_workers: int) -> list[dict[str, Any]]:
    """Group ``cases`` into tasks: seeds of one config, ``batch_size`` (or automatic) per task.
    Each task carries the plug-in modules loaded here, for the worker to import.

    Automatic: aim at four tasks per worker for load balance, at most ``max_batch`` seeds."""
    ex = sweep.spec.execution
    if ex.batch_size > 0:
        bs = ex.batch_size
    else:
        bs = max(1, min(ex.max_batch, math.ceil(len(cases) / max(1, 4 * n_workers))))
    by_group: dict[str, list[Case]] = {}
    for c in cases:
        by_group.setdefault(c.group_id, []).append(c)
    tasks = []
    for gid, members in by_group.items():
        k = math.ceil(len(members) / bs)
        q, r = divmod(len(members), k)
        start = 0
        for j in range(k):
            chunk = members[start:start + q + (1 if j < r else 0)]
            start += len(chunk)
            tasks.append({
                "config": sweep.groups[gid],
                "group_id": gid,
                "params": sweep.group_params[gid],
                "cases": [(c.case_id, c.seed) for c in chunk],
                "retries": ex.retries,
                "trajectories": ex.trajectories,
                "decimate": ex.decimate,
                "plugins": loaded(),
            })
    return tasks


def pin_threads() -> None:
    """One numerical thread per worker process (env set before spawn; numba if loaded).

    Once numba is imported its thread pool may already run with more threads, and numba then
    refuses a changed ``NUMBA_NUM_THREADS`` at its next compilation; so in that case only the
    runtime setting ``numba.set_num_threads(1)`` is used (this also happens when a worker
    function runs in the calling process, as in tests)."""
    numba_loaded = "numba" in sys.modules
    for k, v in THREAD_ENV.items():
        if not (numba_loaded and k == "NUMBA_NUM_THREADS"):
            os.environ.setdefault(k, v)
    if numba_loaded:
        with contextlib.suppress(Exception):
            sys.modules["numba"].set_num_threads(1)


def _simulate(cfg: Scenario, seeds: list[int], want_traj: bool, decimate: int
              ) -> tuple[list[dict[str, float]], list[dict[str, Any] | None], list[str]]:
    """Summaries, decimated trajectories and failure reasons (``""`` for a member that
    finished) of one batch."""
    from uavswarm.mission import run_scenario, velocities_of
    from uavswarm.summary import summarize

    run = run_scenario(cfg, seeds=seeds)
    summaries = summarize(run)
    reasons = list(run.result.events["failure_reason"])
    trajs: list[dict[str, Any] | None] = [None] * len(seeds)
    if want_traj:
        res = run.result
        idx = list(range(0, len(res.t), decimate))
        if idx[-1] != len(res.t) - 1:
            idx.append(len(res.t) - 1)
        pos = run.plant.positions(res.x[:, idx])
        vel = velocities_of(run)[:, idx]
        trajs = [{"t": res.t[idx], "position": pos[b], "velocity": vel[b]}
                 for b in range(len(seeds))]
    return summaries, trajs, reasons


def _error_text(e: BaseException) -> tuple[str, str]:
    first = (str(e).strip().splitlines() or [""])[0]
    msg = f"{type(e).__name__}: {first}" if first else type(e).__name__
    return msg[:500], "".join(traceback.format_exception(e))[-4000:]


def _ok_row(cid: str, seed: int, summary: dict[str, float], attempts: int, reason: str = ""
            ) -> dict[str, Any]:
    """The row of a case that ran: ``failed`` with its reason if the member diverged."""
    row = {"case_id": cid, "seed": seed, "status": "failed" if reason else "done",
           "error": reason, "traceback": "", "attempts": attempts}
    row.update({METRIC_PREFIX + k: float(v) for k, v in summary.items() if k != "seed"})
    return row


def _failed_row(cid: str, seed: int, err: BaseException, attempts: int) -> dict[str, Any]:
    msg, tb = _error_text(err)
    return {"case_id": cid, "seed": seed, "status": "failed", "error": msg,
            "traceback": tb, "attempts": attempts}


def _run_cases(cfg: Scenario, cases: list[tuple[str, int]], want: bool, dec: int, retries: int,
               out: dict[str, dict[str, Any]], trajs: dict[str, Any]) -> None:
    """The batch at once; if it raised, each seed alone with retries (a member that diverges
    does not raise: it comes back failed with its reason)."""
    seeds = [s for _, s in cases]
    try:
        summaries, tr, reasons = _simulate(cfg, seeds, want, dec)
        for (cid, seed), sm, tj, why in zip(cases, summaries, tr, reasons, strict=True):
            out[cid] = _ok_row(cid, seed, sm, 1, why)
            if tj is not None:
                trajs[cid] = tj
        return
    except Exception as first_error:
        batch_error: BaseException = first_error
    more = retries if len(cases) == 1 else max(1, retries)
    for cid, seed in cases:
        err: BaseException = batch_error
        attempts = 1
        for _ in range(more):
            attempts += 1
            try:
                (sm,), (tj,), (why,) = _simulate(cfg, [seed], want, dec)
            except Exception as e:
                err = e
                continue
            out[cid] = _ok_row(cid, seed, sm, attempts, why)
            if tj is not None:
                trajs[cid] = tj
            break
        else:
            out[cid] = _failed_row(cid, seed, err, attempts)


def run_task(task: dict[str, Any] | str) -> dict[str, Any]:
    """Run one task on a worker: the batch at once, then (if it raised) each seed alone with
    retries, so one failing seed never takes the others down.  Returns rows and trajectories;
    writes nothing.  ``task`` may come as JSON text (opaque to Dask's graph parser)."""
    pin_threads()
    if isinstance(task, str):
        task = json.loads(task)
    t0 = time.perf_counter()
    cases = [tuple(c) for c in task["cases"]]
    want, dec, retries = task["trajectories"], task["decimate"], task["retries"]
    worker = f"{socket.gethostname()}:{os.getpid()}"
    out: dict[str, dict[str, Any]] = {}
    trajs: dict[str, Any] = {}

    cfg: Scenario | None = None
    try:
        from uavswarm.plugins import load_plugins

        load_plugins([*task.get("plugins", []), *task["config"].get("plugins", [])])
        cfg = Scenario.model_validate(task["config"])
    except Exception as e:  # a case that cannot be set up on this worker is a failed row
        for cid, seed in cases:
            out[cid] = _failed_row(cid, seed, e, 1)
    if cfg is not None:
        _run_cases(cfg, cases, want, dec, retries, out, trajs)
    elapsed = time.perf_counter() - t0
    rows = []
    for cid, _ in cases:
        row = out[cid]
        row.update({"group_id": task["group_id"], "elapsed_s": elapsed / len(cases),
                    "worker": worker, "finished_at": time.time()})
        row.update({PARAM_PREFIX + k: v for k, v in task["params"].items()})
        rows.append(row)
    return {"rows": rows, "trajectories": trajs}


def failed_rows(task: dict[str, Any], message: str) -> list[dict[str, Any]]:
    """Rows for a task that never returned (e.g. it killed its workers too often)."""
    return [{"case_id": cid, "seed": seed, "status": "failed", "error": message[:500],
             "traceback": "", "attempts": 0, "group_id": task["group_id"],
             "elapsed_s": float("nan"), "worker": "", "finished_at": time.time(),
             **{PARAM_PREFIX + k: v for k, v in task["params"].items()}}
            for cid, seed in task["cases"]]


# ------------------------------------------------------------------------------ storage
def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_part(out: Path, rows: list[dict[str, Any]]) -> Path:
    """One Parquet part, written to a hidden ``.tmp`` name and renamed."""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    d = out / RESULTS
    d.mkdir(parents=True, exist_ok=True)
    name = f"part-{time.time_ns()}-{uuid.uuid4().hex[:8]}.parquet"
    tmp = d / f".{name}.tmp"
    table = pa.Table.from_pandas(pd.DataFrame(rows), preserve_index=False)
    pq.write_table(table, tmp)
    with open(tmp, "rb+") as f:
        os.fsync(f.fileno())
    os.replace(tmp, d / name)
    return d / name


def write_trajectory(out: Path, cid: str, traj: dict[str, Any], cfg: dict[str, Any],
                     seed: int, version: str) -> Path:
    """Decimated trajectory of one case as NetCDF (dims time, agent, axis), atomically."""
    import xarray as xr

    d = out / TRAJECTORIES
    d.mkdir(parents=True, exist_ok=True)
    axis = ["x", "y", "z"][: traj["position"].shape[-1]]
    ds = xr.Dataset(
        {"position": (("time", "agent", "axis"), traj["position"], {"units": "m"}),
         "velocity": (("time", "agent", "axis"), traj["velocity"], {"units": "m/s"})},
        coords={"time": ("time", traj["t"], {"units": "s"}), "axis": axis},
        attrs={"case_id": cid, "seed": seed, "uavswarm_version": version,
               "config": json.dumps({**cfg, "seed": seed})})
    path = d / f"{cid}.nc"
    tmp = d / f".{cid}.{uuid.uuid4().hex[:8]}.nc.tmp"
    ds.to_netcdf(tmp, engine="h5netcdf")
    os.replace(tmp, path)
    return path


def read_parts(out: str | Path) -> Any:
    """All rows of all complete part files (temporary files are never read)."""
    import pandas as pd
    import pyarrow.parquet as pq

    parts = sorted((Path(out) / RESULTS).glob("part-*.parquet"))
    frames = [pq.read_table(p).to_pandas() for p in parts]
    frames = [f for f in frames if len(f)]
    if not frames:
        return pd.DataFrame(columns=["case_id", "seed", "status", "error", "group_id"])
    return pd.concat(frames, ignore_index=True, sort=False)


def load_results(out: str | Path) -> Any:
    """One row per case ID: a success beats a failure, then the latest record wins."""
    df = read_parts(out)
    if not len(df):
        return df
    df = df.assign(_ok=(df["status"] == "done").astype(int))
    sort = ["_ok", "finished_at"] if "finished_at" in df else ["_ok"]
    df = df.sort_values(sort, kind="stable").drop_duplicates("case_id", keep="last")
    return df.drop(columns="_ok").reset_index(drop=True)


def read_manifest(out: str | Path) -> dict[str, Any]:
    p = Path(out) / MANIFEST
    if not p.is_file():
        raise SweepError(f"{out}: not a sweep output directory (no {MANIFEST}); run "
                         f"`uavswarm sweep SWEEP.toml --out {out}` first")
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise SweepError(f"{p}: unreadable manifest ({e})") from None


def write_manifest(out: Path, sweep: Sweep) -> None:
    man = {
        "name": sweep.spec.name,
        "description": sweep.spec.description,
        "source": sweep.source,
        "sweep_toml": sweep.text,
        "uavswarm_version": sweep.version,
        "axes": sweep.axis_keys,
        "groups": {gid: {"params": sweep.group_params[gid], "config": cfg}
                   for gid, cfg in sweep.groups.items()},
        "cases": [{"case_id": c.case_id, "group_id": c.group_id, "seed": c.seed}
                  for c in sweep.cases],
        "written_at": time.time(),
    }
    _atomic_write_bytes(out / MANIFEST, json.dumps(man, separators=(",", ":")).encode())


@contextlib.contextmanager
def _lock(out: Path) -> Iterator[None]:
    """One sweep process per output directory; a lock left by a killed process is taken."""
    p = out / LOCK
    me = f"{socket.gethostname()} {os.getpid()}"
    for _ in range(2):
        try:
            fd = os.open(p, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            host, _, pid = p.read_text().partition(" ")
            alive = True
            if host == socket.gethostname():
                try:
                    os.kill(int(pid), 0)
                except (ProcessLookupError, ValueError):
                    alive = False
                except PermissionError:
                    pass
            if alive:
                raise SweepError(f"{out}: another sweep (host {host}, pid {pid}) is writing "
                                 f"here; wait for it or remove {p} if it is gone") from None
            p.unlink(missing_ok=True)
            continue
        with os.fdopen(fd, "w") as f:
            f.write(me)
        break
    try:
        yield
    finally:
        p.unlink(missing_ok=True)


# ------------------------------------------------------------------------------ status / table
@dataclass
class Status:
    total: int
    done: int
    failed: int
    pending: int
    other: int  # result records of IDs not in this sweep (e.g. an edited sweep file)
    failures: Any  # DataFrame of failed cases: case_id, seed, params, error

    def line(self) -> str:
        s = f"{self.done}/{self.total} done, {self.failed} failed, {self.pending} pending"
        return s + (f" ({self.other} records of cases not in this sweep)" if self.other else "")


def sweep_status(out: str | Path) -> Status:
    man = read_manifest(out)
    ids = {c["case_id"] for c in man["cases"]}
    df = load_results(out)
    mine = df[df["case_id"].isin(ids)] if len(df) else df
    done = int((mine["status"] == "done").sum()) if len(mine) else 0
    failed = mine[mine["status"] == "failed"] if len(mine) else mine
    return Status(len(ids), done, len(failed), len(ids) - done - len(failed),
                  len(df) - len(mine), failed.reset_index(drop=True))


def sweep_table(out: str | Path, group_by: list[str] | None = None,
                metrics: list[str] | None = None) -> Any:
    """Mean and 95 % confidence interval (Student t) of every metric per group.

    Long format: the group keys, ``metric``, ``n`` (finite values), ``failed`` (failed cases
    of the group), ``mean``, ``std``, ``ci95_lo``, ``ci95_hi``.  Default groups: the axes."""
    import numpy as np
    import pandas as pd

    man = read_manifest(out)
    axes: list[str] = man["axes"]
    keys = list(axes if group_by is None else group_by)
    cols = []
    for k in keys:
        k2 = k[len(PARAM_PREFIX):] if k.startswith(PARAM_PREFIX) else k
        if k2 == "seed":
            cols.append("seed")
        elif k2 in axes:
            cols.append(PARAM_PREFIX + k2)
        else:
            raise SweepError(f"--group-by {k!r}: not an axis of this sweep (axes: "
                             f"{', '.join([*axes, 'seed']) or 'seed'})")
    ids = {c["case_id"] for c in man["cases"]}
    df = load_results(out)
    df = df[df["case_id"].isin(ids)] if len(df) else df
    metric_cols = sorted(c for c in df.columns if c.startswith(METRIC_PREFIX))
    if metrics:
        want = [METRIC_PREFIX + m.removeprefix(METRIC_PREFIX) for m in metrics]
        bad = [m for m in want if m not in metric_cols]
        if bad:
            have = ", ".join(c[len(METRIC_PREFIX):] for c in metric_cols)
            raise SweepError(f"--metric {bad[0][len(METRIC_PREFIX):]!r}: unknown metric "
                             f"(available: {have})")
        metric_cols = want
    out_cols = [*keys, "metric", "n", "failed", "mean", "std", "ci95_lo", "ci95_hi"]
    if not len(df):
        return pd.DataFrame(columns=out_cols)
    records = []
    grouped = df.groupby(cols, dropna=False, sort=True) if cols else [((), df)]
    for gkey, g in grouped:
        gkey = gkey if isinstance(gkey, tuple) else (gkey,)
        n_failed = int((g["status"] == "failed").sum())
        ok = g[g["status"] == "done"]
        for m in metric_cols or [None]:
            if m is None:
                records.append([*gkey, "", 0, n_failed, *([float("nan")] * 4)])
                continue
            v = ok[m].to_numpy(dtype=float) if m in ok else np.array([])
            r = mean_ci(v)
            records.append([*gkey, m[len(METRIC_PREFIX):], r["n"], n_failed, r["mean"],
                            r["std"], r["lo"], r["hi"]])
    return pd.DataFrame(records, columns=out_cols)


# ------------------------------------------------------------------------------ execution
def _local_cluster_kwargs(n: int) -> dict[str, Any]:
    import logging

    return dict(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                silence_logs=logging.ERROR)


@contextlib.contextmanager
def open_client(scheduler: str | None = None, workers: int | None = None,
                timeout: float = 20.0) -> Iterator[Any]:
    """A Dask client: to ``scheduler`` if given, else to a fresh local cluster of ``workers``
    processes (default: one per core) with one thread each and numerical libraries pinned to
    one thread; the local cluster stops with the context."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise SweepError("--workers applies to the local cluster only; with --scheduler "
                             "start workers with `dask worker ADDRESS --nthreads 1`")
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as e:
            raise SweepError(f"--scheduler {scheduler!r}: cannot connect ({type(e).__name__}: "
                             f"{str(e).splitlines()[0] if str(e) else ''}); check the address "
                             "and that `dask scheduler` runs there") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers if workers is not None else default_workers()
    if n < 1:
        raise SweepError(f"--workers {n}: must be >= 1")
    # BLAS/OpenMP limits must be in the environment before the worker interpreter starts
    # ("pre-spawn": the nanny sets them in *this* process, permanently); NUMBA_NUM_THREADS goes
    # to the worker only ("environ", set in the child), because numba in this process refuses a
    # changed value once its threads run.
    pre = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}) or {})
    pre.update({k: v for k, v in THREAD_ENV.items() if k != "NUMBA_NUM_THREADS"})
    child = dict(dask.config.get("distributed.nanny.environ", {}) or {})
    child["NUMBA_NUM_THREADS"] = THREAD_ENV["NUMBA_NUM_THREADS"]
    with dask.config.set({"distributed.nanny.pre-spawn-environ": pre,
                          "distributed.nanny.environ": child}), \
            LocalCluster(**_local_cluster_kwargs(n)) as cluster, Client(cluster) as client:
        yield client


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS
        return os.cpu_count() or 1


@dataclass
class SweepReport:
    total: int
    skipped: int
    ran: int
    done: int
    failed: int
    seconds: float
    tasks: int
    out: Path

    def line(self) -> str:
        return (f"{self.total} cases: {self.ran} ran in {self.seconds:.1f} s ({self.tasks} "
                f"tasks), {self.skipped} already finished; {self.done} done, {self.failed} "
                f"failed this run -> {self.out}")


def _progress(console: Any, enabled: bool) -> Any:
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(TextColumn("[bold]{task.description}"), BarColumn(bar_width=20),
                    MofNCompleteColumn(), TextColumn("[red]{task.fields[failed]} failed"),
                    TextColumn("{task.fields[rate]}"), TimeElapsedColumn(),
                    TextColumn("ETA"), TimeRemainingColumn(), console=console,
                    disable=not enabled, transient=False)


def run_sweep(sweep: Sweep, out: str | Path, *, client: Any = None, scheduler: str | None = None,
              workers: int | None = None, progress: bool = True, retry_failed: bool = False,
              console: Any = None, connect_timeout: float = 20.0) -> SweepReport:
    """Run the unfinished cases of ``sweep`` and record them under ``out``.

    ``client``: an existing :class:`distributed.Client`; else ``scheduler`` (an address), else
    a local cluster of ``workers`` processes.  Finished IDs are skipped (failed ones too unless
    ``retry_failed``).  Validation and the connection happen before anything is written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {str(out)!r} is a file; give a directory")
    finished: set[str] = set()
    if (out / RESULTS).is_dir():
        prev = load_results(out)
        if len(prev):
            keep = prev if retry_failed is False else prev[prev["status"] == "done"]
            finished = set(keep["case_id"])
    pending = [c for c in sweep.cases if c.case_id not in finished]
    if scheduler is not None and workers is not None:
        raise SweepError("--workers applies to the local cluster only; with --scheduler "
                         "start workers with `dask worker ADDRESS --nthreads 1`")
    with contextlib.ExitStack() as stack:
        if client is None and pending:  # nothing to run: no cluster either
            client = stack.enter_context(open_client(scheduler, workers, connect_timeout))
        out.mkdir(parents=True, exist_ok=True)
        stack.enter_context(_lock(out))
        write_manifest(out, sweep)
        for stale in (out / RESULTS).glob(".*.tmp") if (out / RESULTS).is_dir() else []:
            stale.unlink(missing_ok=True)
        if not pending:
            return SweepReport(len(sweep.cases), len(sweep.cases), 0, 0, 0, 0.0, 0, out)
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        return _execute(sweep, pending, out, client, n_workers, progress, console,
                        len(sweep.cases) - len(pending))


def _execute(sweep: Sweep, pending: list[Case], out: Path, client: Any, n_workers: int,
             show: bool, console: Any, skipped: int) -> SweepReport:
    from distributed import KilledWorker, as_completed

    t0 = time.perf_counter()
    tasks = plan_tasks(sweep, pending, n_workers)
    flush_s = sweep.spec.execution.flush_seconds
    tag = uuid.uuid4().hex[:8]
    futures = {}
    for i, task in enumerate(tasks):
        fut = client.submit(run_task, json.dumps(task), key=f"uavswarm-sweep-{tag}-{i}",
                            pure=False)
        futures[fut.key] = (fut, task)
    written: set[str] = set()
    buffer: list[dict[str, Any]] = []
    last_flush = time.monotonic()
    n_done = n_failed = 0

    def flush() -> None:
        nonlocal buffer, last_flush
        if buffer:
            write_part(out, buffer)
            buffer = []
        last_flush = time.monotonic()

    bar = _progress(console, show)
    try:
        with bar:
            tid = bar.add_task(sweep.spec.name[:20], total=len(pending), failed=0,
                               rate="")
            for fut in as_completed([f for f, _ in futures.values()]):
                task = futures.pop(fut.key)[1]
                try:
                    result = fut.result()
                    rows, trajs = result["rows"], result["trajectories"]
                except KilledWorker as e:  # the task took down its workers too often
                    msg, _ = _error_text(e)
                    rows, trajs = failed_rows(task, msg), {}
                # any other error (lost scheduler, cancelled) propagates: what finished is
                # flushed below and the rest stays pending for a rerun
                fut.release()
                fresh = [r for r in rows if r["case_id"] not in written]
                for r in fresh:
                    tj = trajs.get(r["case_id"])
                    if tj is not None:
                        write_trajectory(out, r["case_id"], tj, task["config"], r["seed"],
                                         sweep.version)
                written.update(r["case_id"] for r in fresh)
                buffer.extend(fresh)
                f = sum(r["status"] == "failed" for r in fresh)
                n_failed += f
                n_done += len(fresh) - f
                if time.monotonic() - last_flush >= flush_s:
                    flush()
                el = time.perf_counter() - t0
                bar.update(tid, advance=len(fresh), failed=n_failed,
                           rate=f"{(n_done + n_failed) / el:.1f} cases/s" if el > 0 else "")
            flush()
    finally:
        flush()  # keep what finished, even on Ctrl-C
        for fut, _ in futures.values():
            fut.cancel()
    return SweepReport(len(sweep.cases), skipped, len(pending), n_done, n_failed,
                       time.perf_counter() - t0, len(tasks), out)
