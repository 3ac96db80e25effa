"""Trajectories and results on disk: an xarray Dataset per run, atomic writes.

A trajectory has dims ``time``, ``agent``, ``axis`` (and ``seed`` when a run holds a batch of
seeds), units in each variable's attributes, and the full config, seeds, package version and git
revision in the Dataset's attributes.  Every file is written to a temporary name and renamed, so
an interrupted run never leaves a truncated file that looks whole.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
import warnings
from datetime import UTC, datetime
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from uavswarm.sim.mission import Run, velocities_of
from uavswarm.version import __version__

UNITS = {
    "position": "m", "velocity": "m/s", "heading": "rad", "s": "m/s", "a_cmd": "m/s^2",
    "u": "m/s^2", "p_ref": "m", "p_des": "m", "V": "m^2/s^2", "force": "m/s^2",
    "alpha_r": "rad", "v_cmd": "m/s", "omega_cmd": "rad/s", "stage": "1",
    "min_distance": "m", "heading_desired": "rad", "heading_error": "rad",
}
LONG_NAMES = {
    "position": "UAV position", "velocity": "UAV velocity", "heading": "heading angle θ",
    "s": "sliding variable s = c e + ė", "a_cmd": "commanded acceleration (held over T_c)",
    "u": "paper's input u = a_cmd - a_O - a_r (Eq. 34)", "p_ref": "governor reference p_r",
    "p_des": "equilibrium-controller desired position p_d", "V": "Lyapunov V = ½ Σ sᵀs",
    "force": "net virtual force F_i", "alpha_r": "angle error α_r", "v_cmd": "speed command v",
    "omega_cmd": "turn-rate command ω", "stage": "stage (0 cruise, 1 cluster)",
    "min_distance": "minimum pairwise distance",
}
ZARR_THRESHOLD = 50_000_000  # values; above this "auto" streams to Zarr


def _default_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@lru_cache(maxsize=1)
def git_revision() -> str:
    """Git revision of the source tree the package runs from, or ``"unknown"``."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, capture_output=True, text=True, timeout=5).stdout
        return out + ("-dirty" if dirty.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def full_record(run: Run) -> Run:
    """``run`` with its full-resolution record read lazily (dask) from the Zarr group it was
    streamed to; ``run`` itself when it was not streamed."""
    if run.result.stream is None:
        return run
    import dataclasses

    import dask.array as da
    import zarr

    g = zarr.open_group(run.result.stream, mode="r")
    signals = {name[len("signal_"):]: da.from_zarr(g[name]) for name in g.array_keys()
               if name.startswith("signal_")}
    t = g["t"]
    assert isinstance(t, zarr.Array)  # the stream recorder writes arrays only
    res = dataclasses.replace(run.result, t=np.asarray(t[:]), x=da.from_zarr(g["x"]),
                              signals=signals)
    return dataclasses.replace(run, result=res)


def to_dataset(run: Run) -> xr.Dataset:
    """The recorded trajectory of ``run`` as a labelled Dataset (lazy, dask-backed, when the
    run streamed its record to disk and ``run`` comes from :func:`full_record`)."""
    cfg, res = run.cfg, run.result
    dim = cfg.dim
    axes = ["x", "y", "z"][:dim]
    batch = len(run.seeds) > 1
    lead = ("seed",) if batch else ()

    def sel(a: np.ndarray) -> np.ndarray:
        return a if batch else a[0]

    data: dict[str, Any] = {}
    x = res.x
    data["position"] = ((*lead, "time", "agent", "axis"), sel(run.plant.positions(x)))
    data["velocity"] = ((*lead, "time", "agent", "axis"), sel(velocities_of(run)))
    heading = run.plant.headings(x)
    if heading is not None:
        data["heading"] = ((*lead, "time", "agent"), sel(heading))
    t_idx = np.searchsorted(res.t_samples, res.t - 1e-9)
    data["min_distance"] = ((*lead, "time"), sel(res.min_distance[:, t_idx]))
    n_agents = cfg.n_agents
    for key, val in res.signals.items():
        if key in data:  # the plant's velocity extra is the velocity written above
            continue
        shape = val.shape[2:]
        if shape == (n_agents, dim):
            dims = (*lead, "time", "agent", "axis")
        elif shape == (n_agents,):
            dims = (*lead, "time", "agent")
        elif shape == ():
            dims = (*lead, "time")
        elif len(shape) == 2 and shape[0] == n_agents:  # a plant's vector extra
            dims = (*lead, "time", "agent", f"{key}_index")
        else:
            continue
        data[key] = (dims, sel(val))
    coords: dict[str, Any] = {"time": res.t, "agent": np.arange(n_agents), "axis": axes}
    if batch:
        coords["seed"] = np.asarray(run.seeds)
    ds = xr.Dataset(data, coords=coords)
    for var in ds.data_vars:
        name = str(var)  # the keys of ``data``
        ds[name].attrs["units"] = UNITS.get(name, run.plant.extras.get(name, ""))
        if name in LONG_NAMES:
            ds[name].attrs["long_name"] = LONG_NAMES[name]
    ds["time"].attrs["units"] = "s"
    ds.attrs.update({
        "title": f"uavswarm trajectory: {cfg.name}",
        "config": cfg.model_dump_json(),
        "seeds": json.dumps(run.seeds),
        "stage": cfg.stage,
        "stages": ",".join(run.stage_names),
        "switch_time": json.dumps([None if np.isnan(v) else float(v) for v in run.switch_time]),
        "plant": run.plant.name,
        "backend": run.backend,
        "Tc": cfg.time.Tc,
        "n_sub": cfg.time.n_sub,
        "uavswarm_version": __version__,
        "git_revision": git_revision(),
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
    })
    return ds


def choose_format(ds: xr.Dataset, fmt: str) -> str:
    if fmt != "auto":
        return fmt
    n_values = sum(v.size for v in ds.data_vars.values())
    return "zarr" if n_values > ZARR_THRESHOLD else "netcdf"


def write_dataset(ds: xr.Dataset, directory: Path, fmt: str = "auto") -> Path:
    """Write ``ds`` as ``trajectory.nc`` (NetCDF-4 via h5netcdf) or ``trajectory.zarr``
    into ``directory``, atomically.  Returns the final path."""
    fmt = choose_format(ds, fmt)
    directory.mkdir(parents=True, exist_ok=True)
    if fmt == "netcdf":
        final = directory / "trajectory.nc"
        fd, tmp = tempfile.mkstemp(prefix=".trajectory.", suffix=".nc.partial", dir=directory)
        os.close(fd)
        try:
            ds.to_netcdf(tmp, engine="h5netcdf")
            os.chmod(tmp, _default_mode())
            os.replace(tmp, final)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return final
    final = directory / "trajectory.zarr"
    tmp_dir = Path(tempfile.mkdtemp(prefix=".trajectory.", suffix=".zarr.partial", dir=directory))
    if any(v.chunks is not None for v in ds.variables.values()):
        # dask-backed (a streamed run): uniform chunks along time, written chunk by chunk
        ds = ds.chunk({d: (256 if d == "time" else -1) for d in ds.dims})
    try:
        with warnings.catch_warnings():  # zarr v3: fixed-width strings, consolidated metadata
            warnings.simplefilter("ignore", UserWarning)
            warnings.filterwarnings("ignore", message="The data type")
            ds.to_zarr(tmp_dir / "store.zarr", mode="w")
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp_dir / "store.zarr", final)
    finally:
        shutil.rmtree(tmp_dir, ignore_errors=True)
    return final


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, _default_mode())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def open_trajectory(path: str | Path) -> xr.Dataset:
    """Open a trajectory written by :func:`write_dataset` (a ``.nc`` file or ``.zarr`` store, or
    a results directory holding one)."""
    p = Path(path)
    if p.is_dir() and not p.name.endswith(".zarr"):
        for cand in ("trajectory.nc", "trajectory.zarr"):
            if (p / cand).exists():
                p = p / cand
                break
        else:
            raise FileNotFoundError(f"{path}: no trajectory.nc or trajectory.zarr in it")
    if not p.exists():
        raise FileNotFoundError(f"{path}: no such file")
    if p.name.endswith(".zarr"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return xr.open_zarr(p)
    return xr.open_dataset(p, engine="h5netcdf")
