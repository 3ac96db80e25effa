"""The ``[sensing]`` and ``[faults]`` tables of a scenario (pydantic models, imported by
:mod:`uavswarm.config`).  The model behind them: :mod:`uavswarm.sensing` and
:mod:`uavswarm.faults`."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from uavswarm.params import Strict as _Strict


class SensingConfig(_Strict):
    """What each controller sees of its neighbours (limited, noisy, late, lossy sensing)."""

    range: float | None = Field(None, gt=0, description="sensing range: neighbours farther "
                                "are not seen [m] (default field.d0)")
    max_neighbours: int | None = Field(None, ge=1, description="see only the K nearest "
                                       "neighbours in range (default: all)")
    noise_std: float = Field(0.0, ge=0, description="relative-position noise, std per axis, "
                             "drawn per neighbour and period [m]")
    delay_steps: int = Field(0, ge=0, le=10_000, description="latency of neighbour data "
                             "[control periods]")
    drop_prob: float = Field(0.0, ge=0, lt=1, description="probability that a neighbour's "
                             "message is lost in a period (independent, seeded)")


class FaultEvent(_Strict):
    """UAVs hit at time ``t``: the listed ``agents`` or ``count`` UAVs drawn per seed."""

    t: float = Field(..., ge=0, description="time of the fault [s]")
    agents: list[int] | None = Field(None, description="UAV indices")
    count: int | None = Field(None, ge=1, description="number of UAVs, drawn per seed")

    @model_validator(mode="after")
    def _one_of(self) -> FaultEvent:
        if (self.agents is None) == (self.count is None):
            raise ValueError("give exactly one of agents = [...] or count = n")
        return self


class ActuatorEvent(FaultEvent):
    """An actuator change: the command is multiplied by ``gain`` and its norm capped at
    ``saturation`` (acceleration [m/s²] on a double integrator, speed [m/s] on a unicycle)."""

    gain: float = Field(1.0, ge=0, description="command gain (1 = unchanged, 0 = dead)")
    saturation: float | None = Field(None, gt=0, description="new command limit "
                                     "(default: unchanged)")


class FaultsConfig(_Strict):
    """Lost, frozen and degraded UAVs."""

    mode: Literal["remove", "obstacle"] = Field(
        "remove", description="a lost UAV is removed (neither seen nor counted) or stays "
        "where it stopped as a static obstacle")
    lose: list[FaultEvent] = Field(default_factory=list, description="UAVs lost: "
                                   "[{t = s, agents = [...] or count = n}, ...]")
    freeze: list[FaultEvent] = Field(default_factory=list, description="UAVs that stop "
                                     "responding (zero command) but stay in the swarm")
    actuator: list[ActuatorEvent] = Field(default_factory=list, description="actuator "
                                          "changes: [{t, agents or count, gain, saturation}]")

    @property
    def any(self) -> bool:
        return bool(self.lose or self.freeze or self.actuator)


def sensing_errors(cfg: Any) -> str | None:
    """The first cross-key error of a scenario's sensing and faults tables (``None`` if none):
    UAV indices and counts against ``n_agents``, and the controller forms that cannot read a
    limited view."""
    n = cfg.n_agents
    for kind in ("lose", "freeze", "actuator"):
        for i, ev in enumerate(getattr(cfg.faults, kind)):
            if ev.agents is not None and any(not 0 <= a < n for a in ev.agents):
                return f"faults.{kind}.{i}.agents must lie in [0, {n}) (n_agents = {n})"
            if ev.count is not None and ev.count > n:
                return f"faults.{kind}.{i}.count = {ev.count} exceeds n_agents = {n}"
    s = cfg.sensing
    limited = (s.range not in (None, cfg.field.d0) or s.max_neighbours is not None
               or s.noise_std > 0 or s.delay_steps > 0 or s.drop_prob > 0 or cfg.faults.any)
    if limited and cfg.stage in ("mission", "cluster") and cfg.cluster.theta_rate == "analytic":
        return ("cluster.theta_rate = 'analytic' differentiates the exact pair field and "
                "cannot use limited sensing or faults; use theta_rate = 'previous'")
    return None
