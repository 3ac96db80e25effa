"""The Dask execution of a sweep: a client (local process cluster or ``tcp://...``), tasks
submitted and gathered, each finished task's rows written by the driver."""

from __future__ import annotations

import contextlib
import json
import os
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rich.markup import escape

from uavswarm.config.plugins import loaded
from uavswarm.errors import shorten
from uavswarm.sweep.spec import (
    RESULTS,
    THREAD_ENV,
    Case,
    Sweep,
    SweepError,
)
from uavswarm.sweep.store import (
    check_sweep_dir,
    load_results,
    lock_dir,
    remove_stale_temporaries,
    write_manifest,
    write_part,
    write_trajectory,
)
from uavswarm.sweep.tasks import (
    error_text,
    failed_rows,
    plan_tasks,
    run_task,
)
from uavswarm.sweep.upload import ship_plugins


# ------------------------------------------------------------------------------ execution
def _local_cluster_kwargs(n: int) -> dict[str, Any]:
    import logging

    # the scheduler and dashboard on the loopback interface only: the dashboard shows (and
    # lets anyone stop) the work
    return dict(n_workers=n, threads_per_worker=1, processes=True,
                dashboard_address="127.0.0.1:0", host="127.0.0.1",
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
            raise SweepError(f"--scheduler {shorten(scheduler)}: cannot connect "
                             f"({type(e).__name__}: "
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
              console: Any = None, connect_timeout: float = 20.0, force: bool = True
              ) -> SweepReport:
    """Run the unfinished cases of ``sweep`` and record them under ``out``.

    ``client``: an existing :class:`distributed.Client`; else ``scheduler`` (an address), else
    a local cluster of ``workers`` processes.  Finished IDs are skipped (failed ones too unless
    ``retry_failed``).  Validation, the connection and, on a cluster given by an address, the
    plug-ins' upload and import check (:func:`~uavswarm.sweep.upload.ship_plugins`) happen
    before anything is written.
    ``out`` must not hold another sweep (:func:`check_sweep_dir`); ``force=False`` (the
    command line's default) also refuses a directory holding files that no sweep wrote."""
    out = Path(out)
    check_sweep_dir(out, sweep, force)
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
        if pending and client.cluster is None:  # connected by address: ship the plug-ins
            ship_plugins(client, loaded())
        out.mkdir(parents=True, exist_ok=True)
        stack.enter_context(lock_dir(out))
        write_manifest(out, sweep)
        remove_stale_temporaries(out)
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
            tid = bar.add_task(escape(sweep.spec.name[:20]), total=len(pending), failed=0,
                               rate="")
            for fut in as_completed([f for f, _ in futures.values()]):
                task = futures.pop(fut.key)[1]
                try:
                    result = fut.result()
                    rows, trajs = result["rows"], result["trajectories"]
                except KilledWorker as e:  # the task took down its workers too often
                    msg, _ = error_text(e)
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
