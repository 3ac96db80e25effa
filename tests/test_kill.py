"""Kill tests (slow suite, `make test-slow`): `uavswarm run` killed by SIGKILL or SIGTERM at
random moments, ten times each, into a directory that also holds a user's own files.

After every kill: no result reads as complete unless it is one run's complete result (its
metrics.json, config.toml and trajectory agree on the seed, the manifest lists exactly the files
there); the user's files are intact; SIGTERM leaves no staging.  After the next run that
finishes: no staging of any killed run is left.
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from uavswarm.io import outdir

RUN = [sys.executable, "-m", "uavswarm.cli", "run", "--preset", "paper-cluster", "--set",
       "n_agents=8", "--set", "time.duration=10", "--quiet", "--force"]
ENV = {**os.environ, "MPLBACKEND": "Agg",
       "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}


def user_files(d: Path) -> dict[str, str]:
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(d.rglob("*"))
            if p.is_file() and str(p.relative_to(d)).startswith("mine")}


def staging(d: Path) -> list[str]:
    return [p.name for p in d.iterdir() if p.name.startswith(outdir.STAGING_PREFIX)]


def check_results(d: Path, mine: dict[str, str]) -> str:
    """The invariants of the module docstring; returns the results state."""
    assert user_files(d) == mine
    state = outdir.results_state(d)
    if not (d / "metrics.json").exists():
        assert state != "complete"
        return state
    assert state == "complete"
    man = json.loads((d / outdir.MANIFEST).read_text())
    visible = {p.name for p in d.iterdir() if not p.name.startswith(".")} - {"mine.txt",
                                                                             "mine"}
    assert set(man["files"]) == visible
    seed = json.loads((d / "metrics.json").read_text())["seed"]
    assert tomllib.loads((d / "config.toml").read_text())["seed"] == seed
    import xarray as xr

    with xr.open_dataset(d / "trajectory.nc", engine="h5netcdf") as ds:
        assert json.loads(ds.attrs["seeds"]) == [seed]
    return state


def run_to_end(d: Path, seed: int) -> float:
    t0 = time.monotonic()
    p = subprocess.run([*RUN, "--set", f"seed={seed}", "--out", str(d)], env=ENV,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return time.monotonic() - t0


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_killed_runs_leave_no_complete_looking_result(tmp_path: Path, sig: int) -> None:
    d = tmp_path / "out"
    d.mkdir()
    (d / "mine.txt").write_text("the user's own notes\n")
    (d / "mine").mkdir()
    (d / "mine" / "data.csv").write_text("1,2,3\n")
    mine = user_files(d)
    assert len(mine) == 2
    duration = run_to_end(d, seed=100)
    rng = random.Random(13 + sig)
    states = []
    killed: list[int] = []
    for i in range(10):
        p = subprocess.Popen([*RUN, "--set", f"seed={i}", "--out", str(d)], env=ENV,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        time.sleep(rng.uniform(0.2, 1.1 * duration))
        p.send_signal(sig)
        _, err = p.communicate(timeout=120)
        killed.append(p.pid)
        assert "Traceback" not in err, err
        states.append(f"{check_results(d, mine)}/rc={p.returncode}")
        if sig == signal.SIGTERM:
            assert p.returncode in (0, 143, -signal.SIGTERM), (p.returncode, err)
            assert staging(d) == [], "SIGTERM cleans up like Ctrl-C"
        else:
            left = staging(d)
            assert all(any(f".{pid}." in n for pid in killed) for n in left), left
            if any(f".{p.pid}." in n for n in left):  # it got as far as staging: it removed
                assert len(left) == 1, left  # the staging of every run killed before
    run_to_end(d, seed=200)
    assert staging(d) == []
    assert check_results(d, mine) == "complete"
    assert json.loads((d / "metrics.json").read_text())["seed"] == 200
    print(f"{signal.Signals(sig).name}: results after each kill: {states}")
