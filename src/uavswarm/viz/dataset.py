"""What the plots read from a run's trajectory Dataset: one seed of a batch, the run's config
and the seed note of a title (:func:`uavswarm.io.trajectory.to_dataset` writes the attributes).
"""

from __future__ import annotations

import json
from typing import Any

import xarray as xr


def one_seed(ds: xr.Dataset) -> xr.Dataset:
    """The first seed of a batch, with ``attrs["seed_note"]`` saying which seed is drawn (a
    Dataset without a ``seed`` dimension is returned as it is)."""
    if "seed" not in ds.dims:
        return ds
    n = ds.sizes["seed"]
    one = ds.isel(seed=0)
    sw = json.loads(ds.attrs.get("switch_time", "[]"))
    one.attrs = {**ds.attrs, "switch_time": json.dumps(sw[:1]),
                 "seed_note": f"seed {int(ds['seed'].values[0])} (1 of {n} seeds)"}
    return one


def run_config(ds: xr.Dataset) -> dict[str, Any]:
    """The run's config, as the JSON dict stored in ``attrs["config"]``."""
    cfg: dict[str, Any] = json.loads(ds.attrs["config"])
    return cfg


def seed_suffix(ds: xr.Dataset) -> str:
    """``", seed K (1 of M seeds)"`` for a multi-seed result (after :func:`one_seed`), else
    ``""``: the tail of a plot title."""
    note = ds.attrs.get("seed_note")
    return f", {note}" if note else ""
