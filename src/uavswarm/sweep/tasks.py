"""What a Dask worker runs: tasks of one config's seeds, simulated as one batch; a case that
cannot be set up, raises or diverges becomes a failed row with its error, never an exception."""

from __future__ import annotations

import contextlib
import json
import math
import os
import socket
import sys
import time
import traceback
from typing import Any

from uavswarm.config import Scenario, build_scenario
from uavswarm.config.plugins import loaded
from uavswarm.sweep.spec import METRIC_PREFIX, PARAM_PREFIX, THREAD_ENV, Case, Sweep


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
    from uavswarm.sim.mission import run_scenario, velocities_of
    from uavswarm.sim.summary import summarize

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


def error_text(e: BaseException) -> tuple[str, str]:
    """``(message, traceback)`` of a failed case: ``"Type: first line"`` of ``e`` (at most
    500 characters) and the end of its formatted traceback (at most 4000)."""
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
    msg, tb = error_text(err)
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
        from uavswarm.config.plugins import load_plugins

        load_plugins([*task.get("plugins", []), *task["config"].get("plugins", [])])
        # the model with the plug-in stages' tables, and build_scenario's one-line errors
        cfg = build_scenario(task["config"], source=f"case group {task['group_id']}")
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
