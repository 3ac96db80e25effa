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
:func:`~uavswarm.sim.mission.run_scenario`.

Results are written by the driver only (never by workers): every finished task's rows go to
Parquet part files under ``DIR/results`` written to a hidden temporary name and renamed, so a
killed sweep never leaves a file that reads as complete, and a task that Dask reran after a
worker died is recorded once.  ``DIR/sweep.json`` (the manifest) lists every case.

Modules: :mod:`~uavswarm.sweep.spec` (schema, expansion, case IDs), :mod:`~uavswarm.sweep.tasks`
(what a worker runs), :mod:`~uavswarm.sweep.store` (files on disk, status, tables) and
:mod:`~uavswarm.sweep.run` (the Dask execution) and :mod:`~uavswarm.sweep.upload` (plug-ins
shipped to a remote cluster's workers); this package exports their public names.
"""

from uavswarm.sweep.run import SweepReport, default_workers, open_client, run_sweep
from uavswarm.sweep.spec import (
    MANIFEST,
    RESULTS,
    THREAD_ENV,
    TRAJECTORIES,
    Case,
    Sweep,
    SweepError,
    SweepSpec,
    case_id,
    expand,
    load_sweep,
    package_version,
    parse_sweep,
)
from uavswarm.sweep.store import (
    Status,
    load_results,
    read_manifest,
    read_parts,
    sweep_status,
    sweep_table,
)
from uavswarm.sweep.tasks import failed_rows, pin_threads, plan_tasks, run_task
from uavswarm.sweep.upload import ship_plugins

__all__ = [
    "MANIFEST", "RESULTS", "THREAD_ENV", "TRAJECTORIES", "Case", "Status", "Sweep", "SweepError",
    "SweepReport", "SweepSpec", "case_id", "default_workers", "expand", "failed_rows",
    "load_results", "load_sweep", "open_client", "package_version", "parse_sweep", "pin_threads",
    "plan_tasks", "read_manifest", "read_parts", "run_sweep", "run_task", "ship_plugins",
    "sweep_status", "sweep_table",
]
