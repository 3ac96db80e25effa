"""Plug-ins on an external Dask cluster (`dask scheduler` + two `dask worker` processes started
in an empty directory, with an import path that does not hold the plug-ins): `uavswarm sweep
--scheduler` ships them, Dask's own upload_file re-imports them without a registry error, and
a worker that cannot import one stops the sweep with exit 2 naming it."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from tests.dask_cluster import external_cluster

import uavswarm
from uavswarm import sweep as sw

PY = sys.executable
SRC = str(Path(uavswarm.__file__).resolve().parents[1])  # the package under test, nothing else
REFUSE = "UAVSWARM_TEST_REFUSE_PLUGIN"

# a single-file plug-in: a snapshot metric with a summary (a column of every case's results);
# it refuses to import where REFUSE is set
FILE_PLUGIN = f"""
import os
import numpy as np
from uavswarm.metrics import metric_functions

if os.environ.get({REFUSE!r}):
    raise RuntimeError("this worker refuses the plug-in")

@metric_functions.register("cluster_test_speed", of="v", summary="final_cluster_test_speed")
def cluster_test_speed(v):
    return np.mean(np.linalg.norm(v, axis=-1), axis=-1)
"""
# a package plug-in (a dotted module): a summary entry
PACKAGE_INIT = '"""A plug-in package."""\n'
PACKAGE_MODULE = """
import numpy as np
from uavswarm.sim.summary import register_summary

@register_summary
def cluster_test_peak(ctx):
    return {"cluster_test_peak": np.nanmax(np.linalg.norm(ctx.v, axis=-1), axis=(-1, -2))}
"""


@contextlib.contextmanager
def plugin_cluster(tmp: Path, worker_env: list[dict[str, str]]) -> Iterator[dict[str, str]]:
    """A scheduler and one worker per ``worker_env`` (its extra variables), all started in an
    empty directory with ``PYTHONPATH`` = the package's source only; yields worker name ->
    address ("w0", "w1", ...) and "scheduler" -> its address.  Killed on exit."""
    run_dir = tmp / "cluster-cwd"
    run_dir.mkdir()
    env = {**os.environ, "PYTHONPATH": SRC}
    env.pop(REFUSE, None)
    with external_cluster(tmp, worker_env, cwd=run_dir, env=env) as c:
        yield {"scheduler": c.scheduler, **c.workers}


@pytest.fixture
def plugins(tmp_path: Path) -> dict[str, str]:
    """A plug-in directory (not on any import path) with a single-file plug-in and a package
    plug-in, under fresh names; returns their module names and the directory."""
    tag = uuid.uuid4().hex[:8]
    d = tmp_path / "user"
    d.mkdir()
    file_mod, pkg = f"cluster_plugin_{tag}", f"cluster_pkg_{tag}"
    (d / f"{file_mod}.py").write_text(FILE_PLUGIN)
    (d / pkg).mkdir()
    (d / pkg / "__init__.py").write_text(PACKAGE_INIT)
    (d / pkg / "summaries.py").write_text(PACKAGE_MODULE)
    (d / pkg / "notes.txt").write_text("package data travels too\n")
    return {"file": file_mod, "package": f"{pkg}.summaries", "dir": str(d)}


def sweep_file(plugins: dict[str, str], seeds: int = 8) -> Path:
    p = Path(plugins["dir"]) / "sweep.toml"
    p.write_text(f"""
name = "cluster-plugins"
plugins = [{plugins["file"]!r}, {plugins["package"]!r}]
seeds = {seeds}
[base]
preset = "paper-cluster"
set = ["n_agents=5", "time.duration=2"]
[grid]
"field.schedule" = ["segmented", "fixed"]
""")
    return p


def run_cli(plugins: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    """`uavswarm sweep ...` from the plug-in directory (the driver imports the plug-ins from
    its current directory, as a user would)."""
    env = {**os.environ, "PYTHONPATH": SRC}
    env.pop(REFUSE, None)
    return subprocess.run([PY, "-m", "uavswarm.cli", "sweep", *args], cwd=plugins["dir"],
                          env=env, capture_output=True, text=True, timeout=300)


def test_sweep_ships_file_and_package_plugins(tmp_path: Path, plugins) -> None:
    f = sweep_file(plugins)
    out = tmp_path / "out"
    with plugin_cluster(tmp_path, [{}, {}]) as cluster:
        r = run_cli(plugins, str(f), "--out", str(out), "--scheduler", cluster["scheduler"],
                    "--no-progress")
    assert r.returncode == 0, r.stdout + r.stderr
    df = sw.load_results(out)
    assert len(df) == 16 and set(df["status"]) == {"done"}, df[["status", "error"]]
    assert df["metric.final_cluster_test_speed"].notna().all()
    assert df["metric.cluster_test_peak"].notna().all()
    assert (df["worker"] != "").all()
    # nothing was written beside the user's files
    assert sorted(p.name for p in Path(plugins["dir"]).iterdir()) == sorted(
        [f"{plugins['file']}.py", plugins["package"].split(".")[0], "sweep.toml"])


def test_upload_file_reimport_registers_again(tmp_path: Path, plugins) -> None:
    """Dask's Client.upload_file imports the file and then reloads it: no "already registered"
    on the workers, and uploading an edited copy replaces the entry."""
    from distributed import Client

    path = Path(plugins["dir"]) / f"{plugins['file']}.py"

    def speed_scale() -> float:
        from uavswarm.metrics import metric_functions

        return float(metric_functions["cluster_test_speed"].fn(np.ones((2, 2))))

    with plugin_cluster(tmp_path, [{}, {}]) as cluster, \
            Client(cluster["scheduler"], timeout=30) as c:
        c.upload_file(str(path))
        assert list(c.run(speed_scale).values()) == pytest.approx([np.sqrt(2)] * 2)
        path.write_text(FILE_PLUGIN.replace("np.mean(", "2 * np.mean("))
        c.upload_file(str(path))
        assert list(c.run(speed_scale).values()) == pytest.approx([2 * np.sqrt(2)] * 2)


def test_worker_that_cannot_import_a_plugin_exit_2(tmp_path: Path, plugins) -> None:
    f = sweep_file(plugins, seeds=2)
    out = tmp_path / "out"
    with plugin_cluster(tmp_path, [{}, {REFUSE: "1"}]) as cluster:
        r = run_cli(plugins, str(f), "--out", str(out), "--scheduler", cluster["scheduler"],
                    "--no-progress")
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    line = lines[0]
    assert "1 of 2 workers" in line and cluster["w1"] in line and cluster["w0"] not in line
    assert plugins["file"] in line and "RuntimeError: this worker refuses the plug-in" in line
    assert not out.exists()



def test_the_example_plugin_on_an_external_cluster(tmp_path: Path) -> None:
    """The repository's example plug-in (a plant with its params model, a stage with its own
    table, a baseline, a metric), copied under a fresh package name into a directory no worker
    can import from, swept on the external cluster: every case done."""
    import shutil

    tag = uuid.uuid4().hex[:8]
    d = tmp_path / "user"
    d.mkdir()
    pkg = f"example_plugin_{tag}"
    shutil.copytree(Path(__file__).resolve().parents[1] / "examples" / "plugin", d / pkg,
                    ignore=shutil.ignore_patterns("__pycache__"))
    (d / "sweep.toml").write_text(f"""
name = "example-plugin"
plugins = [{pkg!r}]
seeds = 2
[base]
preset = "paper-cruise"
set = ["n_agents=5", "time.duration=2", "initial.side=20", 'plant.name="quadratic_drag"',
       'baseline.name="apf_alignment"', "aligned.gamma=2.0"]
[grid]
stage = ["aligned", "baseline"]
"plant.params.drag" = [0.0, 0.05]
""")
    out = tmp_path / "out"
    with plugin_cluster(tmp_path, [{}, {}]) as cluster:
        r = run_cli({"dir": str(d)}, str(d / "sweep.toml"), "--out", str(out),
                    "--scheduler", cluster["scheduler"], "--no-progress")
    assert r.returncode == 0, r.stdout + r.stderr
    df = sw.load_results(out)
    assert len(df) == 8 and set(df["status"]) == {"done"}, df[["status", "error"]]
    assert df["metric.final_mean_speed"].notna().all() and df["metric.peak_speed"].notna().all()
    # the drag is felt: the same stage flies slower with it
    by = df.groupby(["param.stage", "param.plant.params.drag"])["metric.peak_speed"].mean()
    assert (by.xs(0.05, level=1) < by.xs(0.0, level=1)).all(), by
