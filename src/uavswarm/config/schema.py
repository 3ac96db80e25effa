"""The scenario schema: one pydantic model per scenario table and :class:`Scenario`, the whole.

Every field carries its unit and default in its description; ``docs/cli.md`` lists them all
(generated from this schema by ``uavswarm schema``).  The stage tables (``[cruise]``,
``[cluster]``, ``[apf]``, ``[baseline]``, ``[mission]``) are the registered stages' own parameter
models (:mod:`uavswarm.stages`); a plug-in stage's table joins the schema through
:func:`scenario_model`, and a plant's ``params`` are checked against the model its registry
entry declares (:class:`uavswarm.plants.PlantEntry`).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, Field, create_model, field_validator, model_validator

from uavswarm.config.guards import resource_error
from uavswarm.config.tables import FaultsConfig, SensingConfig, sensing_errors
from uavswarm.control.apf import ApfConfig
from uavswarm.control.base import StageContext
from uavswarm.control.baselines import BaselineConfig
from uavswarm.control.cluster import ClusterConfig
from uavswarm.control.cruise import CruiseConfig
from uavswarm.fields import schedules
from uavswarm.params import Strict
from uavswarm.placement import placement_error
from uavswarm.plants import plants
from uavswarm.rewards import reward_terms
from uavswarm.stages import Mission, MissionConfig, Stage, stage_tables, stages

MAX_LENGTH = 1e9
"""Largest coordinate or side accepted [m] (squared distances stay far from overflow)."""


class InitialConfig(Strict):
    """Initial conditions, drawn from the run's seed."""

    center: list[Annotated[float, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)]] = Field(
        [150.0, 0.0], description="centre of the start square/cube [m]")
    side: float = Field(60.0, gt=0, le=MAX_LENGTH, description="side of the start square/cube "
                        "[m]")
    min_spacing: float = Field(2.0, ge=0, description="minimum start distance between UAVs [m]")
    speed: float = Field(2.0, ge=0, description="initial speed, random directions [m/s]")
    heading: Literal["random", "velocity", "target"] = Field(
        "velocity", description="unicycle start heading: random, along the velocity, or to p_O")


class FieldConfig(Strict):
    """Artificial potential field."""

    p_o: list[Annotated[float, Field(ge=-MAX_LENGTH, le=MAX_LENGTH)]] = Field(
        [0.0, 0.0], description="target point p_O [m]")
    k_a: float = Field(0.01, gt=0, description="attraction coefficient k_a [1/s²]")
    eta0: float = Field(1.0, gt=0, description="base repulsion coefficient η_0 [m³/s²]")
    d_s: float = Field(0.3, gt=0, description="safety distance d_s [m]")
    d0: float = Field(14.3, gt=0, description="repulsion range d_0 = d_n [m]")
    schedule: str = Field("segmented", description="coefficient schedule: fixed, segmented, "
                          "continuous, or a registered name")
    rule: Literal["A", "B", "C", "D"] = Field("A", description="segment rule of Eq. 44 "
                                              "(docs/theory.md)")
    n_segments: int = Field(7, ge=1, description="number of segments n in (d_s, d_0]")
    table: list[tuple[float, float]] | None = Field(
        None, description="user segment table [(d_k [m], η_k), ...], last d_k = d_0")
    backend: Literal["auto", "allpairs", "celllist", "compiled_allpairs"] = Field(
        "auto", description="neighbour search backend")

    @field_validator("schedule")
    @classmethod
    def _known_schedule(cls, v: str) -> str:
        if v not in schedules:
            raise ValueError(f"unknown schedule; allowed: {', '.join(schedules.names())}")
        return v

    @model_validator(mode="after")
    def _ranges(self) -> FieldConfig:
        if self.d0 <= self.d_s:
            raise ValueError(f"d0 = {self.d0} must exceed d_s = {self.d_s}")
        if self.table is not None:
            if not self.table:
                raise ValueError("field.table is empty; give rows [d_k, η_k] ending at d0, or "
                                 "leave it out")
            dk = [r[0] for r in self.table]
            if any(b <= a for a, b in zip([self.d_s, *dk], dk, strict=False)):
                raise ValueError("table distances must increase strictly from d_s")
            if not math.isclose(dk[-1], self.d0):
                raise ValueError(f"the last table distance must equal d0 = {self.d0}")
            if any(r[1] < 0 for r in self.table):
                raise ValueError("table coefficients must be >= 0")
        return self


class PlantConfig(Strict):
    """The vehicle model (registry ``uavswarm.plants.plants``)."""

    name: str = Field("auto", description="plant: auto (the stage's own: double_integrator, "
                      "unicycle, mission_hybrid) or a registered name")
    params: dict[str, Any] = Field(default_factory=dict, description="the plant's parameters")

    @field_validator("name")
    @classmethod
    def _known_plant(cls, v: str) -> str:
        if v != "auto" and v not in plants:
            raise ValueError(f"unknown plant; allowed: auto, {', '.join(plants.names())}")
        return v


class TimeConfig(Strict):
    """Sampled-data time base."""

    duration: float = Field(120.0, gt=0, description="simulated time [s]")
    Tc: float = Field(0.05, gt=0, description="control period T_c [s]")
    n_sub: int = Field(4, ge=1, description="RK4 plant substeps per control period")
    record_every: int = Field(1, ge=1, description="record every n-th control sample")


class GustConfig(Strict):
    t: float = Field(..., ge=0, description="time of the impulse [s]")
    dv: list[float] | None = Field(None, description="velocity change [m/s] (double integrator)")
    dp: list[float] | None = Field(None, description="position kick [m]")
    agents: list[int] | None = Field(None, description="UAV indices (default: all)")


class DisturbanceConfig(Strict):
    """Seeded disturbances; each stage uses the one in its plant's units."""

    wind_accel: list[float] | None = Field(None, description="constant wind on the double "
                                           "integrator [m/s²]")
    wind_drift: list[float] | None = Field(None, description="constant drift on the unicycle "
                                           "[m/s]")
    accel_noise_std: float = Field(0.0, ge=0, description="acceleration noise, held per T_c "
                                   "[m/s²]")
    drift_noise_std: float = Field(0.0, ge=0, description="unicycle drift noise per T_c [m/s]")
    gusts: list[GustConfig] = Field(default_factory=list, description="impulses")
    position_noise_std: float = Field(0.0, ge=0, description="position sensor noise [m]")


class MetricsConfig(Strict):
    """Windows and bands of the metrics."""

    cluster_radius: float = Field(10.0, gt=0, description="'clustered' radius about p_O [m]")
    tail_fraction: float = Field(0.5, gt=0, le=1, description="post-reaching / post-settling "
                                 "window: last fraction of a stage")
    settle_band: float = Field(0.5, gt=0, description="settling band on positions [m]")
    s_band: float = Field(0.05, gt=0, description="reaching band on |s| [m/s]")
    hf_cutoff: float = Field(5.0, gt=0, description="high-frequency cut-off [Hz]")


class OutputConfig(Strict):
    """What ``uavswarm run`` writes."""

    format: Literal["auto", "netcdf", "zarr"] = Field(
        "auto", description="trajectory format (auto: zarr above 50 M values)")
    stream: Literal["auto", "on", "off"] = Field(
        "auto", description="stream the record to Zarr during the run (auto: above 50 M "
        "values); summary and plots then use every keep_every-th sample")
    keep_every: int = Field(10, ge=1, description="recorded samples kept in memory when "
                            "streaming: every n-th")
    plots: bool = Field(True, description="write plots")




class RLConfig(Strict):
    """The reinforcement-learning environment (``uavswarm.rl``): what each agent senses and the
    reward terms (``uavswarm run`` ignores this section)."""

    k_neighbours: int = Field(8, ge=0, description="neighbours in each agent's observation K "
                              "(nearest first; padded and masked)")
    sensing_range: float | None = Field(None, gt=0, description="sensing range of the "
                                        "neighbour observation [m] (default: field.d0)")
    reward: dict[str, float] = Field(
        default_factory=lambda: {"progress": 1.0, "compactness": 1.0, "collision": 10.0,
                                 "effort": 0.01, "chatter": 0.01},
        description="reward weights by term (uavswarm.rewards: progress, compactness, "
        "collision, effort, chatter, or a registered name)")
    terminate_on_collision: bool = Field(True, description="end the episode when two UAVs "
                                         "come closer than field.d_s")

    @field_validator("reward")
    @classmethod
    def _known_terms(cls, v: dict[str, float]) -> dict[str, float]:
        for name, w in v.items():
            if name not in reward_terms:
                raise ValueError(f"unknown reward term {name!r}; allowed: "
                                 f"{', '.join(reward_terms.names())}")
            if not math.isfinite(w):
                raise ValueError(f"weight of {name!r} must be finite, got {w}")
        return v


class Scenario(Strict):
    """A whole scenario."""

    name: str = Field("custom", description="scenario name")
    description: str = Field("", description="free text")
    stage: str = Field("mission", description="what to run: mission, cruise, cluster, apf, "
                       "baseline, or a registered stage (uavswarm.stages)")
    dim: Literal[2, 3] = Field(2, description="spatial dimension (3 for cruise/apf only)")
    n_agents: int = Field(20, ge=1, le=10_000_000, description="number of UAVs N")
    seed: int = Field(0, ge=0, description="random seed of the run")
    precision: Literal["float64", "float32"] = Field(
        "float64", description="arithmetic of the 2-D pair kernels (and, for batches of "
        "small swarms in the clustering stage, of the control laws): float64 (default, the "
        "reference) or float32 (large swarms and batches; the state stays float64; error "
        "stated in docs/performance.md)")
    plugins: list[str] = Field(default_factory=list, description="modules to import first "
                               "(they register laws, plants, baselines, metrics, ...)")
    plant: PlantConfig = Field(default_factory=PlantConfig)
    initial: InitialConfig = Field(default_factory=InitialConfig)
    field: FieldConfig = Field(default_factory=FieldConfig)
    cruise: CruiseConfig = Field(default_factory=CruiseConfig)
    cluster: ClusterConfig = Field(default_factory=ClusterConfig)
    apf: ApfConfig = Field(default_factory=ApfConfig)
    baseline: BaselineConfig = Field(default_factory=BaselineConfig)
    mission: MissionConfig = Field(default_factory=MissionConfig)
    time: TimeConfig = Field(default_factory=TimeConfig)
    disturbance: DisturbanceConfig = Field(default_factory=DisturbanceConfig)
    sensing: SensingConfig = Field(default_factory=SensingConfig)
    faults: FaultsConfig = Field(default_factory=FaultsConfig)
    metrics: MetricsConfig = Field(default_factory=MetricsConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    rl: RLConfig = Field(default_factory=RLConfig)

    @field_validator("stage")
    @classmethod
    def _known_stage(cls, v: str) -> str:
        if v not in stages:
            raise ValueError(f"unknown stage; allowed: {', '.join(stages.names())}") from None
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        entry = stages[self.stage]
        dims = entry.dims
        if self.dim not in dims:
            raise ValueError(f"dim = {self.dim} is not available for stage {self.stage!r} "
                             f"(it supports dim {', '.join(map(str, dims))})")
        for name, vec in (("initial.center", self.initial.center), ("field.p_o", self.field.p_o)):
            if len(vec) != self.dim:
                raise ValueError(f"{name} has {len(vec)} components; dim = {self.dim} needs "
                                 f"{self.dim}")
        for name in ("wind_accel", "wind_drift"):
            vec = getattr(self.disturbance, name)
            want = self.dim if name == "wind_accel" else 2
            if vec is not None and len(vec) != want:
                raise ValueError(f"disturbance.{name} needs {want} components, got {len(vec)}")
        for i, g in enumerate(self.disturbance.gusts):
            for nm in ("dv", "dp"):
                vec = getattr(g, nm)
                if vec is not None and len(vec) != self.dim:
                    raise ValueError(f"disturbance.gusts.{i}.{nm} needs {self.dim} components")
            if g.agents is not None and any(not 0 <= a < self.n_agents for a in g.agents):
                raise ValueError(f"disturbance.gusts.{i}.agents must lie in [0, {self.n_agents})")
        plant = entry.plant if self.plant.name == "auto" else self.plant.name
        plants[plant].resolve(self.plant.params)
        if self.time.Tc * 2 > self.time.duration:
            raise ValueError("time.duration must cover at least two control periods")
        if (msg := sensing_errors(self)) is not None:
            raise ValueError(msg)
        msg = placement_error(self.n_agents, self.dim, self.initial.side, self.initial.min_spacing)
        if msg is None:
            msg = self.resource_error()
        if msg is not None:
            raise ValueError(msg)
        return self

    def resource_error(self, n_seeds: int = 1, stream: bool | None = None) -> str | None:
        """Why a run of ``n_seeds`` seeds cannot fit this machine (steps, memory), or None;
        ``stream``: whether the record streams to disk (default: :meth:`streams`)."""
        stream = self.streams(n_seeds) if stream is None else stream
        return resource_error(self.time.duration / self.time.Tc, self.record_values(n_seeds),
                              self.n_agents, n_seeds, self.time.record_every,
                              self.output.keep_every if stream else None)

    @property
    def r_switch(self) -> float:
        return self.mission.r_switch if self.mission.r_switch is not None else self.field.d0

    @property
    def n_steps(self) -> int:
        return round(self.time.duration / self.time.Tc)

    def record_values(self, n_seeds: int = 1) -> int:
        """Rough number of values a full record holds (state + signals per UAV and sample)."""
        samples = self.n_steps // self.time.record_every + 2
        return n_seeds * self.n_agents * samples * (4 * self.dim + 8)

    def streams(self, n_seeds: int = 1) -> bool:
        """Whether ``uavswarm run`` streams this scenario's record to disk."""
        if self.output.stream != "auto":
            return self.output.stream == "on"
        return self.record_values(n_seeds) > 50_000_000

    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]:
        """Pickled as its data (a scenario with plug-in tables is an instance of a class made
        at run time, :func:`scenario_model`): rebuilt by :func:`rebuild_scenario`."""
        return rebuild_scenario, (self.model_dump(),)

    def stage_entry(self) -> Stage | Mission:
        """The registered stage (or mission) :attr:`stage` names."""
        return stages[self.stage]

    def stage_params(self, entry: Stage | Mission | None = None) -> Any:
        """The validated table of ``entry`` (default: this scenario's stage), or ``None``."""
        entry = self.stage_entry() if entry is None else entry
        return None if entry.table is None else getattr(self, entry.table)

    def stage_context(self) -> StageContext:
        """What every stage's controller reads besides its own table
        (:class:`~uavswarm.control.base.StageContext`)."""
        f = self.field
        return StageContext(p_o=np.asarray(f.p_o, float), k_a=f.k_a, d_s=f.d_s, d0=f.d0,
                            Tc=self.time.Tc, dim=self.dim, n_agents=self.n_agents)


@lru_cache(maxsize=32)
def _extended(tables: tuple[tuple[str, type[BaseModel]], ...]) -> type[Scenario]:
    fields: dict[str, Any] = {
        t: (m, Field(default_factory=m, description=f"parameters of the plug-in stage "
                     f"reading [{t}] ({m.__name__})"))
        for t, m in tables}
    return create_model("Scenario", __base__=Scenario, __module__=__name__, **fields)


def scenario_model() -> type[Scenario]:
    """:class:`Scenario` with a table for every registered stage whose parameter table is not
    a built-in one (a plug-in stage's ``[mystage]``); :class:`Scenario` itself when there is
    none.  Looked up when a scenario is validated, so plug-ins loaded first are known."""
    extra = []
    for table, model in stage_tables().items():
        have = Scenario.model_fields.get(table)
        if have is None:
            extra.append((table, model))
        elif have.annotation is not model:
            raise ValueError(f"a registered stage reads the table [{table}] with its own model, "
                             f"but [{table}] is a built-in table of the scenario; rename it")
    return _extended(tuple(sorted(extra, key=lambda tm: tm[0]))) if extra else Scenario


def rebuild_scenario(data: dict[str, Any]) -> Scenario:
    """A scenario from :meth:`Scenario.model_dump` data (its plug-ins imported first)."""
    from uavswarm.config.plugins import load_plugins

    load_plugins(data.get("plugins", []))
    return scenario_model()(**data)
