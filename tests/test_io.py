"""Trajectory files: dims, units, provenance, atomic writes, streaming to Zarr."""

import json

import numpy as np
import pytest

from uavswarm.config import load_scenario
from uavswarm.io.trajectory import full_record, open_trajectory, to_dataset, write_dataset
from uavswarm.sim.mission import run_scenario


@pytest.fixture(scope="module")
def cfg():
    return load_scenario(preset="paper-mission", overrides=["time.duration=25", "n_agents=8"])


def test_dataset_layout_units_and_provenance(cfg, tmp_path):
    ds = to_dataset(run_scenario(cfg))
    assert dict(ds["position"].sizes) == {"time": 501, "agent": 8, "axis": 2}
    assert ds["position"].attrs["units"] == "m" and ds["a_cmd"].attrs["units"] == "m/s^2"
    assert ds["time"].attrs["units"] == "s"
    assert json.loads(ds.attrs["config"])["n_agents"] == 8
    assert ds.attrs["seeds"] == "[0]" and ds.attrs["uavswarm_version"]
    assert ds.attrs["git_revision"]
    path = write_dataset(ds, tmp_path, "netcdf")
    assert [p.name for p in tmp_path.iterdir()] == ["trajectory.nc"]  # no partial left behind
    back = open_trajectory(tmp_path)
    np.testing.assert_array_equal(back["position"].values, ds["position"].values)
    assert path.name == "trajectory.nc"


def test_batch_dataset_has_seed_dimension(cfg):
    ds = to_dataset(run_scenario(cfg, seeds=[3, 4]))
    assert ds["position"].dims == ("seed", "time", "agent", "axis")
    assert list(ds["seed"].values) == [3, 4]


def test_streamed_record_equals_in_memory_record(cfg, tmp_path):
    mem = run_scenario(cfg)
    streamed = run_scenario(cfg.model_copy(update={"output": cfg.output.model_copy(
        update={"keep_every": 7})}), stream_to=tmp_path / "rec.zarr")
    # only every 7th recorded sample (and the last) stays in memory
    assert streamed.result.t.size == len(range(0, mem.result.t.size, 7)) + 1
    assert streamed.result.t[-1] == mem.result.t[-1]
    full = to_dataset(full_record(streamed))
    write_dataset(full, tmp_path / "out", "zarr")
    back = open_trajectory(tmp_path / "out" / "trajectory.zarr")
    ref = to_dataset(mem)
    for name in ref.data_vars:
        np.testing.assert_array_equal(back[name].values, ref[name].values)
