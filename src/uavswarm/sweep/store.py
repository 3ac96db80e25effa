"""Sweep results on disk: Parquet parts and trajectories written atomically, the manifest and
its lock, status and grouped tables."""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uavswarm.errors import shorten
from uavswarm.stats import mean_ci
from uavswarm.sweep.spec import (
    LOCK,
    MANIFEST,
    METRIC_PREFIX,
    PARAM_PREFIX,
    RESULTS,
    TRAJECTORIES,
    Sweep,
    SweepError,
)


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
        man = json.loads(p.read_text())
    except (OSError, ValueError) as e:
        raise SweepError(f"{p}: unreadable manifest ({type(e).__name__}: {e})") from None
    if not isinstance(man, dict) or not isinstance(man.get("cases"), list):
        raise SweepError(f"{p}: not a sweep manifest; run `uavswarm sweep SWEEP.toml --out "
                         f"{out}` into a new directory")
    return man


SWEEP_ENTRIES = (MANIFEST, RESULTS, TRAJECTORIES, LOCK)
"""What a sweep writes into its directory."""


def check_sweep_dir(out: Path, sweep: Sweep, force: bool = False) -> None:
    """Refuse ``out`` (one line) when it is a file, holds another sweep (another name), or holds
    files that no sweep wrote (unless ``force``; sweep files never replace them)."""
    q = shorten(str(out))
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {q} is a file; give a directory")
    if not out.is_dir():
        return
    if (out / MANIFEST).is_file():
        name = read_manifest(out).get("name")
        if name != sweep.spec.name:
            raise SweepError(f"--out {q} holds the results of sweep {shorten(name)}, not of "
                             f"{shorten(sweep.spec.name)}; give another --out (or rename the "
                             "sweep back)")
    clash = [n for n in SWEEP_ENTRIES if (out / n).is_symlink()
             or (n in (RESULTS, TRAJECTORIES) and (out / n).exists() and not (out / n).is_dir())]
    if clash:
        raise SweepError(f"--out {q}: {clash[0]!r} there is not a sweep's; move it away or "
                         "choose another --out")
    foreign = sorted(p.name for p in out.iterdir() if p.name not in SWEEP_ENTRIES)
    if foreign and not (out / MANIFEST).is_file() and not force:
        raise SweepError(f"--out {q} holds files that no sweep wrote ("
                         + ", ".join(repr(n) for n in foreign[:3])
                         + (" ..." if len(foreign) > 3 else "") + "); give a new or empty "
                         "directory, or --force to write beside them (they are never replaced)")


def remove_stale_temporaries(out: Path) -> None:
    """Hidden ``.*.tmp`` files of killed sweeps (the caller holds the directory's lock)."""
    for sub in (RESULTS, TRAJECTORIES):
        d = out / sub
        if d.is_dir() and not d.is_symlink():
            for stale in d.glob(".*.tmp"):
                stale.unlink(missing_ok=True)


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
def lock_dir(out: Path) -> Iterator[None]:
    """Hold ``out``'s lock file for the context: one sweep process per output directory.

    The lock file holds ``"host pid"``; a lock left by a process of this host that is gone is
    taken over, a live one (or one of another host) raises :class:`SweepError`."""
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
            raise SweepError(f"--group-by {shorten(k)}: not an axis of this sweep (axes: "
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
            raise SweepError(f"--metric {shorten(bad[0][len(METRIC_PREFIX):])}: unknown metric "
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
