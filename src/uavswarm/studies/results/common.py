"""What every experiment of the results pipeline shares: the size profile, scenario runs and
the sweep-engine plumbing (a sweep file from a grid, a fresh run, per-seed columns)."""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.config import load_scenario
from uavswarm.fields import pair_geometry

Array = np.ndarray

CRUISE_LAWS = ("exponential", "clrco", "sat", "super_twisting")
SCHEDULES = ("fixed", "segmented", "continuous")


@dataclass
class Profile:
    """Sizes of every experiment (``full``: the documented run; ``quick``; ``tiny``: tests)."""

    name: str = "full"
    seeds: int = 30
    map_seeds: int = 8
    n_agents: int | None = None  # None: the presets' N
    cruise_duration: float = 60.0
    cluster_duration: float = 120.0
    mission_duration: float = 150.0  # the paper-mission preset
    kick_duration: float = 60.0
    kick_std: float = 0.005
    map_cruise_duration: float = 40.0
    map_cluster_duration: float = 120.0
    map_mission_duration: float = 150.0
    map1_tc: list[float] = field(default_factory=lambda: [0.01, 0.02, 0.05, 0.1, 0.2])
    map1_eps: list[float] = field(default_factory=lambda: [0.25, 0.5, 1.0, 2.0, 4.0])
    map3_tc: list[float] = field(default_factory=lambda: [0.02, 0.05, 0.1, 0.2])
    map3_k: list[float] = field(default_factory=lambda: [0.5, 1.0, 2.0, 5.0, 10.0])
    map2_damping: list[float] = field(default_factory=lambda: [0.1, 0.25, 0.5, 1.0])
    map2_kick: list[float] = field(default_factory=lambda: [0.005, 0.02, 0.05, 0.2])
    map2_seeds: int = 6
    map4_n: list[int] = field(default_factory=lambda: [10, 20, 40])
    map4_tc: list[float] = field(default_factory=lambda: [0.05, 0.1])
    map4_seeds: int = 6
    fig5_s0: list[float] = field(default_factory=lambda: [0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0])
    dt_check: bool = True

    @classmethod
    def make(cls, name: str, seeds: int | None = None) -> Profile:
        if name == "full":
            p = cls()
        elif name == "quick":
            p = cls(name="quick", seeds=4, map_seeds=3, n_agents=10, cruise_duration=30.0,
                    cluster_duration=60.0, mission_duration=60.0, kick_duration=30.0,
                    map_cruise_duration=20.0, map_cluster_duration=60.0,
                    map_mission_duration=60.0,
                    map1_tc=[0.02, 0.1], map1_eps=[0.5, 2.0], map3_tc=[0.05, 0.2],
                    map3_k=[1.0, 5.0], map2_damping=[0.25, 1.0], map2_kick=[0.005, 0.05],
                    map2_seeds=2, map4_n=[5, 10], map4_tc=[0.05], map4_seeds=2, dt_check=True)
        elif name == "tiny":
            p = cls(name="tiny", seeds=2, map_seeds=2, n_agents=5, cruise_duration=10.0,
                    cluster_duration=30.0, mission_duration=40.0, kick_duration=10.0,
                    map_cruise_duration=8.0, map_cluster_duration=20.0,
                    map_mission_duration=40.0,
                    map1_tc=[0.05, 0.1], map1_eps=[1.0], map3_tc=[0.1], map3_k=[5.0],
                    map2_damping=[0.5], map2_kick=[0.005], map2_seeds=2, map4_n=[5],
                    map4_tc=[0.1], map4_seeds=2, fig5_s0=[0.1, 3.0], dt_check=False)
        else:
            raise ValueError(f"unknown profile {name!r}; allowed: full, quick, tiny")
        if seeds is not None and name == "full":
            p.seeds = seeds
        return p

    def base_sets(self, duration: float) -> list[str]:
        out = [f"time.duration={duration}"]
        if self.n_agents is not None:
            out.append(f"n_agents={self.n_agents}")
        return out


def run_preset(preset: str, sets: list[str], seeds: list[int]) -> Any:
    """One batched run of ``preset`` with the ``key=value`` overrides ``sets``."""
    from uavswarm.sim.mission import run_scenario

    return run_scenario(load_scenario(preset=preset, overrides=sets), seeds=seeds)


def compactness(p: Array) -> tuple[Array, Array]:
    """``C = 1/Σ_{i<j} d_ij`` and ``C̄ = 1/mean_{i<j} d_ij`` of ``p (..., N, dim)``."""
    _, d = pair_geometry(p)
    iu = np.triu_indices(p.shape[-2], 1)
    pd_ = d[..., iu[0], iu[1]]
    return 1.0 / pd_.sum(-1), 1.0 / pd_.mean(-1)


# ------------------------------------------------------------------------- sweep engine
def _toml_value(v: Any) -> str:
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return json.dumps(v)


def sweep_toml(name: str, preset: str, sets: list[str], grid: dict[str, list[Any]],
               seeds: int) -> str:
    """Text of a sweep file (:mod:`uavswarm.sweep.run` schema)."""
    lines = [f'name = "{name}"', f"seeds = {seeds}", "", "[base]", f'preset = "{preset}"',
             f"set = {_toml_value(sets)}", "", "[grid]"]
    lines += [f'"{k}" = {_toml_value(v)}' for k, v in grid.items()]
    return "\n".join(lines) + "\n"


def run_sweep_df(client: Any, out: Path, name: str, text: str) -> Any:
    """Run one sweep on ``client`` into ``out/name`` (fresh) and return its results table."""
    from uavswarm.sweep.run import run_sweep
    from uavswarm.sweep.spec import parse_sweep
    from uavswarm.sweep.store import load_results

    d = out / name
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    (d / "sweep.toml").write_text(text)
    sw = parse_sweep(text, source=str(d / "sweep.toml"), base_dir=d)
    rep = run_sweep(sw, d, client=client, progress=False)
    if rep.failed:
        df = load_results(d)
        bad = df[df["status"] != "done"]
        raise RuntimeError(f"sweep {name}: {rep.failed} failed cases, first error: "
                           f"{bad['error'].iloc[0]}")
    return load_results(d)


def by_seed(df: Any, where: dict[str, Any], metric: str) -> Array:
    """Column ``metric.<metric>`` of the rows matching ``where`` (``param.<key>`` values),
    ordered by seed."""
    m = np.ones(len(df), bool)
    for k, v in where.items():
        col = df[f"param.{k}"]
        m &= np.isclose(col.astype(float), v) if isinstance(v, float) else (col == v).to_numpy()
    sub = df[m].sort_values("seed")
    return sub[f"metric.{metric}"].to_numpy(dtype=float)
