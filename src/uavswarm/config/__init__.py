"""Scenario configuration: a pydantic schema, TOML loading, ``--set`` overrides and presets.

Every field carries its unit and default in its description; ``docs/cli.md`` lists them all
(generated from this schema by ``uavswarm schema``).  Validation happens here, once: the core
trusts its inputs.  :func:`format_validation_error` turns a pydantic error into one line that
names the field, the bad value and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from uavswarm.config.guards import (
    MAX_KEY_PARTS,
    InputError,
    check_depth,
    parse_toml,
    punning_error,
    read_toml_file,
    resource_error,
)
from uavswarm.config.tables import FaultsConfig, SensingConfig, sensing_errors
from uavswarm.errors import ConfigError, shorten
from uavswarm.fields import schedules
from uavswarm.params import Strict
from uavswarm.placement import placement_error
from uavswarm.reaching import reaching_laws


def params_error(model: type[BaseModel], raw: dict[str, Any]) -> str | None:
    """The first raw parameter of a registered law or baseline that is the wrong kind
    (:func:`uavswarm.config.guards.punning_error`), as ``"name = value: why"``."""
    for name, v in raw.items():
        f = model.model_fields.get(name)
        msg = punning_error(v, f.annotation) if f is not None else None
        if msg is not None:
            return f"{name} = {shorten(v)}: {msg}"
    return None


def nonfinite_error(params: BaseModel) -> str | None:
    """The first parameter of ``params`` that is NaN or ±inf, unless it is ``+inf`` where the
    default is ``+inf`` (\"no limit\")."""
    for name, f in type(params).model_fields.items():
        v = getattr(params, name)
        if isinstance(v, float) and not math.isfinite(v) and not (v == f.default == math.inf):
            return f"{name} = {v}: must be a finite number"
    return None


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


class CruiseConfig(Strict):
    """Cruise stage: equilibrium controller, governor, desired-position SMC."""

    c: float = Field(1.0, gt=0, description="sliding-surface slope c [1/s]")
    law: str = Field("clrco", description="reaching law: " + ", ".join(reaching_laws.names()))
    law_params: dict[str, float] = Field(
        default_factory=dict, description="reaching-law parameters (defaults: the law's)")
    a_max: float = Field(5.0, gt=0, description="acceleration limit |a_cmd| [m/s²]")
    v_cruise: float = Field(10.0, gt=0, description="governor cruise speed [m/s]")
    omega_f: float = Field(0.5, gt=0, description="governor natural frequency ω_f [rad/s]")
    zeta: float = Field(1.0, gt=0, description="governor damping ratio ζ")
    a_ref_fraction: float = Field(0.5, gt=0, le=1, description="governor acceleration limit "
                                  "as a fraction of a_max")
    governor_error_scale: float = Field(
        0.0, ge=0, description="tracking-error governor (option, ours; 0 = off): reference "
        "cruise speed v_cruise / (1 + |p - p_r| / scale) [m]")
    variant: Literal["equilibrium", "C2"] = Field(
        "equilibrium", description="equilibrium controller, or variant C2 (docs/theory.md)")

    @model_validator(mode="after")
    def _law(self) -> CruiseConfig:
        if self.law not in reaching_laws:
            raise ValueError(f"unknown reaching law {shorten(self.law)}; allowed: "
                             f"{', '.join(reaching_laws.names())}")
        bad = params_error(reaching_laws[self.law].params, self.law_params)
        if bad is not None:
            raise ValueError(f"law_params.{bad} (law {self.law!r})")
        try:
            resolved = reaching_laws[self.law].params(**self.law_params)
        except ValidationError as e:
            raise ValueError(_law_error(self.law, e)) from None
        bad = nonfinite_error(resolved)
        if bad is not None:
            raise ValueError(f"law_params.{bad} (law {self.law!r})")
        return self

    def law_kwargs(self) -> dict[str, float]:
        return reaching_laws[self.law].params(**self.law_params).model_dump()


def _law_error(law: str, e: ValidationError) -> str:
    err = e.errors()[0]
    name = ".".join(str(x) for x in err["loc"])
    if err["type"] == "extra_forbidden":
        allowed = ", ".join(reaching_laws[law].params.model_fields)
        return f"law_params.{name}: not a parameter of {law!r} (allowed: {allowed})"
    return f"law_params.{name} = {shorten(err.get('input'))}: {_lower(err['msg'])} (law {law!r})"


class ClusterConfig(Strict):
    """Clustering stage: velocity and angle laws on unicycles."""

    k: float = Field(5.0, gt=0, description="velocity-law gain k [m/s per N/kg]")
    k_omega: float = Field(2.0, gt=0, description="angle-law gain k_ω [1/s]")
    v_max: float = Field(5.0, gt=0, description="speed limit |v| [m/s]")
    omega_max: float = Field(math.pi / 2, gt=0, description="turn-rate limit |ω| [rad/s]")
    v_nonneg: bool = Field(False, description="forbid reversing (fixed-wing): v >= 0")
    form: Literal["P", "centroid", "G"] = Field("P", description="velocity-law form "
                                                "(docs/theory.md)")
    theta_rate: Literal["previous", "analytic"] = Field(
        "previous", description="θ̇_r from the previous sample, or analytic")
    force_deadband: float = Field(1e-3, ge=0, description="|F| below which ω = 0 [m/s²]")
    v_rate_max: float = Field(math.inf, gt=0, allow_inf_nan=True,
                              description="rate-limited hand-off (option, ours;"
                              " inf = off): slew limit of the speed command, starting from the "
                              "UAV's speed at the switch [m/s²]")


class ApfConfig(Strict):
    """Second-order APF swarm, Eq. 6 (stage 'apf')."""

    damping: float = Field(0.5, ge=0, description="viscous damping c [1/s] (unit mass)")
    a_max: float = Field(math.inf, gt=0, allow_inf_nan=True,
                         description="acceleration limit [m/s²] (inf: none)")


class BaselineConfig(Strict):
    """A registered baseline controller on double integrators (stage 'baseline')."""

    name: str = Field("apf", description="baseline name (uavswarm.control.baselines)")
    params: dict[str, Any] = Field(default_factory=dict, description="its parameters")

    @model_validator(mode="after")
    def _known(self) -> BaselineConfig:
        from uavswarm.control.baselines import baselines

        if self.name not in baselines:
            raise ValueError(f"unknown baseline {shorten(self.name)}; allowed: "
                             f"{', '.join(baselines.names())}")
        bad = params_error(baselines[self.name].params, self.params)
        if bad is not None:
            raise ValueError(f"params.{bad} (baseline {self.name!r})")
        try:
            resolved = baselines[self.name].params(**self.params)
        except ValidationError as e:
            err = e.errors()[0]
            loc = ".".join(str(x) for x in err["loc"])
            raise ValueError(f"params.{loc} = {shorten(err.get('input'))}: "
                             f"{_lower(err['msg'])} (baseline {self.name!r})") from None
        bad = nonfinite_error(resolved)
        if bad is not None:
            raise ValueError(f"params.{bad} (baseline {self.name!r})")
        return self


class MissionConfig(Strict):
    """Cruise -> cluster staging."""

    switch: Literal["radius", "sliding", "either"] = Field(
        "radius", description="switch when all UAVs are within r_switch (radius), are in the "
        "|s| < s_threshold band and at rest, speed < s_threshold (sliding), or either")
    r_switch: float | None = Field(None, gt=0, description="switch radius [m] (default: d0)")
    s_threshold: float = Field(0.05, gt=0, description="sliding switch threshold on |s| [m/s]")


class PlantConfig(Strict):
    """The vehicle model (registry ``uavswarm.plants.plants``)."""

    name: str = Field("auto", description="plant: auto (the stage's own: double_integrator, "
                      "unicycle, mission_hybrid) or a registered name")
    params: dict[str, Any] = Field(default_factory=dict, description="the plant's parameters")

    @field_validator("name")
    @classmethod
    def _known_plant(cls, v: str) -> str:
        from uavswarm.plants import plants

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


def _stage_entry(name: str) -> Any:
    import uavswarm.sim.mission  # noqa: F401 - registers the built-in mission
    from uavswarm.stages import stages

    return stages[name]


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
        from uavswarm.rewards import reward_terms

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
        try:
            _stage_entry(v)
        except KeyError:
            from uavswarm.stages import stages

            raise ValueError(f"unknown stage; allowed: {', '.join(stages.names())}") from None
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        dims = _stage_entry(self.stage).dims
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


# ------------------------------------------------------------------------------ presets
PRESETS: dict[str, dict[str, Any]] = {
    "paper-mission": {
        "name": "paper-mission",
        "description": "the paper's setting: N = 20 from a 60 m square 150 m away; cruise with "
                       "CL-RCO, then cluster with segmented coefficients (rule A)",
        "stage": "mission",
        # 150 s: the clustering stage settles with time constant ~1/(k k_a) = 20 s; at 100 s
        # the post-settling window would still hold the final approach
        "time": {"duration": 150.0},
    },
    "paper-cruise": {
        "name": "paper-cruise",
        "description": "the paper's cruise stage alone (double integrators, CL-RCO)",
        "stage": "cruise",
        "time": {"duration": 60.0},
    },
    "paper-cluster": {
        "name": "paper-cluster",
        "description": "the paper's clustering stage alone: unicycles from a 30 m square "
                       "around p_O",
        "stage": "cluster",
        "initial": {"center": [0.0, 0.0], "side": 30.0, "speed": 0.0, "heading": "random"},
        "time": {"duration": 60.0},
    },
}


def deep_update(base: dict[str, Any], upd: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in upd.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_update(out[k], v)
        else:
            out[k] = v
    return out


def parse_override(item: str) -> tuple[list[str], Any]:
    """``"a.b.c=value"`` -> (["a", "b", "c"], value parsed as TOML, else a plain string)."""
    if "=" not in item:
        raise ConfigError(f"--set {shorten(item)}: expected key=value, e.g. --set cluster.k=2")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set {shorten(item)}: empty key")
    if key.count(".") >= MAX_KEY_PARTS:
        raise ConfigError(f"--set {shorten(key)}: at most {MAX_KEY_PARTS} dotted parts")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    except (RecursionError, ValueError, MemoryError, OverflowError):
        raise ConfigError(f"--set {shorten(key)}: the value is nested too deeply or is a number "
                          "too large to read") from None
    try:
        check_depth(value, f"--set {shorten(key)}")
    except InputError as e:
        raise ConfigError(str(e)) from None
    return key.split("."), value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    out = dict(data)
    for item in overrides:
        path, value = parse_override(item)
        nested: Any = value
        for part in reversed(path):
            nested = {part: nested}
        out = deep_update(out, nested)
    return out


def _lower(msg: str) -> str:
    """Pydantic's message with its first letter lowercased (quoted values keep their case)."""
    return msg[:1].lower() + msg[1:]


_TYPE_MESSAGES = {
    "model_type": "must be a table of keys, e.g. [{loc}] or {loc} = {{...}}",
    "model_attributes_type": "must be a table of keys, e.g. [{loc}] or {loc} = {{...}}",
    "dict_type": "must be a table of keys, e.g. {loc} = {{...}}",
    "finite_number": "must be a finite number (not nan or inf)",
}


def first_error(e: ValidationError) -> tuple[dict[str, Any], str, str]:
    """The first error of ``e`` as ``(error, dotted location, message)``, the message without
    pydantic's ``"Value error, "`` prefix and never naming an internal class (shared by the
    scenario and sweep error lines)."""
    err = e.errors()[0]
    loc = ".".join(str(x) for x in err["loc"])
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if err["type"] in _TYPE_MESSAGES:
        msg = _TYPE_MESSAGES[err["type"]].format(loc=loc or "table")
    return err, loc, msg


def format_validation_error(e: ValidationError, source: str = "config") -> str:
    """One line: ``source: field = value: what is allowed``."""
    err, loc, msg = first_error(e)
    if err["type"] == "extra_forbidden":
        parent = Scenario
        for part in err["loc"][:-1]:
            ann = parent.model_fields.get(str(part))
            parent = ann.annotation if ann is not None else None  # type: ignore[assignment]
            if not (isinstance(parent, type) and issubclass(parent, BaseModel)):
                break
        allowed = (", ".join(parent.model_fields) if isinstance(parent, type)
                   and issubclass(parent, BaseModel) else "see docs/cli.md")
        return f"{source}: unknown key {shorten(loc)} (allowed here: {allowed})"
    if "input" in err and loc and not isinstance(err["input"], dict | BaseModel):
        if err["type"] not in ("value_error", "assertion_error"):
            msg = _lower(msg)
        return f"{source}: {loc} = {shorten(err['input'])}: {msg}"
    where = f"{loc}: " if loc else ""
    return f"{source}: {where}{msg}"


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The TOML table in ``path``; a missing, unreadable or bad file is a one-line
    :class:`ConfigError` that starts with ``what`` (e.g. ``"scenario file 'x.toml'"``)."""
    try:
        return read_toml_file(path, what)
    except InputError as e:
        raise ConfigError(str(e)) from None


def parse_toml_text(text: str, what: str) -> dict[str, Any]:
    """TOML text as a table; bad TOML is a one-line :class:`ConfigError`."""
    try:
        return parse_toml(text, what)
    except InputError as e:
        raise ConfigError(str(e)) from None


def build_scenario(data: dict[str, Any], source: str = "config") -> Scenario:
    """Validate ``data`` into a :class:`Scenario`, importing its ``plugins`` first (their laws,
    plants, ... are then known to the validation)."""
    from uavswarm.config.plugins import PluginError, load_plugins

    plugins = data.get("plugins", [])
    if not isinstance(plugins, list) or not all(isinstance(m, str) for m in plugins):
        raise ConfigError(f"{source}: plugins = {plugins!r}: must be a list of module names")
    try:
        load_plugins(plugins)
    except PluginError as e:
        raise ConfigError(f"{source}: plugins: {e}") from None
    try:
        return Scenario(**data)
    except ValidationError as e:
        raise ConfigError(format_validation_error(e, source)) from None
    except (RecursionError, MemoryError, OverflowError, ValueError, TypeError) as e:
        raise ConfigError(f"{source}: cannot be read as a scenario ({type(e).__name__}: "
                          f"{shorten(str(e), 120)})") from None


def load_scenario(path: str | Path | None = None, preset: str | None = None,
                  overrides: list[str] | None = None, plugins: list[str] | None = None
                  ) -> Scenario:
    """Scenario from a TOML file or a preset, with ``key=value`` overrides applied on top and
    ``plugins`` (e.g. from ``--plugin``) added to its ``plugins`` list."""
    if path is not None and preset is not None:
        raise ConfigError("give either a scenario FILE or --preset, not both")
    data: dict[str, Any] = {}
    source = "config"
    if preset is not None:
        if preset not in PRESETS:
            raise ConfigError(f"--preset {shorten(preset)}: unknown preset; allowed: "
                              f"{', '.join(PRESETS)}")
        data = PRESETS[preset]
        source = f"preset {preset}"
    elif path is not None:
        p = Path(path)
        data = read_toml(p, f"scenario file {shorten(str(p))}")
        source = str(p)
    if overrides:
        data = apply_overrides(data, overrides)
        source = f"{source} with --set"
    if plugins:
        have = list(data.get("plugins", []) or [])
        data = {**data, "plugins": have + [m for m in plugins if m not in have]}
    return build_scenario(data, source)


def schema_rows(model: type[BaseModel] = Scenario, prefix: str = "") -> list[tuple[str, str, str]]:
    """``(key, default, description)`` for every leaf field (docs/cli.md)."""
    rows: list[tuple[str, str, str]] = []
    for name, f in model.model_fields.items():
        ann = f.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            rows.extend(schema_rows(ann, f"{prefix}{name}."))
            continue
        default = f.default_factory() if f.default_factory is not None else f.default
        rows.append((f"{prefix}{name}", repr(default), f.description or ""))
    return rows
