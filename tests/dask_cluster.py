"""A real Dask cluster for the tests: ``dask scheduler`` and ``dask worker`` processes on
127.0.0.1, each in its own session (a test can kill one worker, nanny and process, at once)."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from uavswarm.sweep.spec import THREAD_ENV

PY = sys.executable


def wait_for(pred: Callable[[], bool], timeout: float, what: str) -> None:
    t0 = time.monotonic()
    while not pred():
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f"timed out waiting for {what}")
        time.sleep(0.1)


@dataclass
class Cluster:
    """The running cluster: the scheduler's address, each worker's address by name ("w0",
    "w1", ...) and the worker processes (in the order of ``worker_env``)."""

    scheduler: str
    workers: dict[str, str]
    procs: list[subprocess.Popen]


@contextlib.contextmanager
def external_cluster(tmp: Path, worker_env: list[dict[str, str]], cwd: Path | None = None,
                     env: dict[str, str] | None = None) -> Iterator[Cluster]:
    """A scheduler and one worker per ``worker_env`` (its extra variables), started in ``cwd``
    (default: this process's) with ``env`` (default: this process's, with the sweep's thread
    variables); every process is killed on exit."""
    sched_file = tmp / "scheduler.json"
    base = {**(os.environ if env is None else env), **THREAD_ENV}
    log = open(tmp / "cluster.log", "w")
    procs: list[subprocess.Popen] = []

    def start(args: list[str], extra: dict[str, str]) -> subprocess.Popen:
        procs.append(subprocess.Popen([PY, "-m", *args], cwd=cwd, env={**base, **extra},
                                      stdout=log, stderr=log, start_new_session=True))
        return procs[-1]

    try:
        start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
               "--scheduler-file", str(sched_file), "--no-dashboard"], {})
        wait_for(lambda: sched_file.exists() and sched_file.stat().st_size > 0, 60,
                 "the scheduler file")
        time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        workers = [start(["distributed.cli.dask_worker", address, "--nworkers", "1",
                          "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1",
                          "--name", f"w{i}"], extra) for i, extra in enumerate(worker_env)]
        from distributed import Client

        with Client(address, timeout=30) as c:
            c.wait_for_workers(len(worker_env), timeout=60)
            info = c.scheduler_info()["workers"]
        yield Cluster(address, {w["name"]: a for a, w in info.items()}, workers)
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(5)
        log.close()
