"""Plants: the vehicles the controllers fly, behind one protocol, in the :data:`plants` registry.

A plant owns its state layout and its integration.  The engine asks it for everything it needs
(positions for the pair queries, velocities for the record, the number of disturbance channels)
and never writes the state itself: gusts, sensor noise and stage hand-offs go through
:meth:`Plant.apply_edit`.

Protocol (:class:`Plant`), on state arrays ``x (B, N, n_x)``:

* ``name``; ``dim`` (spatial dimension of the positions the controllers see); ``n_x``;
  ``position_cols`` / ``velocity_cols`` (slices of ``x``, ``velocity_cols`` ``None`` when the
  velocity is not a state); ``heading_col`` (column of ``θ`` or ``None``); ``n_d`` (disturbance
  channels per UAV); ``command`` (what the plant takes: ``"acceleration"`` ``(B, N, dim)``,
  ``"unicycle"`` ``(v, ω)`` as ``(B, N, 2)``, or ``"hybrid"`` ``(a, vω, stage)``);
* ``init(x0) -> x``: the state from ``{"p": (B, N, dim), "v": (B, N, dim), "theta": (B, N)}``;
* ``advance(x, u, d, Tc) -> x``: one control period with the command ``u`` and disturbance ``d
  (B, N, n_d)`` held; the plant chooses its inner steps (the built-ins: ``n_sub`` RK4 steps);
* ``positions(x)``, ``velocities(x, u=None)``, ``headings(x)`` (``None`` without a heading);
* ``apply_edit(x, edit) -> x``: an engine-side change (:class:`Edit`);
* ``actuate(u, gain, limit) -> u`` (used by faults only): the command after an actuator
  change, ``gain (B, N)`` times the command with its translational part capped at ``limit
  (B, N)``;
* ``extras`` (``{name: unit}``) and ``record_extras(x, u) -> {name: (B, N, ...)}``: what the
  plant wants recorded beside its state (written into ``trajectory.nc``); a plant whose
  velocity is not a state records ``"velocity"`` here.

Add a plant: write a class with these members (subclassing :class:`PlantBase` gives the edits,
positions, velocities and headings from the column slices) and register a factory
``make(dim, n_sub, **params) -> Plant`` with ``@plants.register("name")``; scenarios pick it
with ``[plant] name = "name"`` (``params = {...}`` go to the factory).

Built-ins (state layouts, last axis):

* ``double_integrator`` (2-D/3-D): ``[p, v]``; command ``a_cmd``; ``d`` an acceleration;
* ``unicycle`` (2-D): ``[x, y, θ]``; command ``(v, ω)``; ``d`` a drift velocity;
* ``mission_hybrid`` (2-D): ``[x, y, v_x, v_y, θ]``; each batch member's stage selects the
  double integrator (stage 0, ``d[..., :2]``) or the unicycle (stage 1, ``d[..., 2:]``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from uavswarm.models import double_integrator_rhs, rk4_substeps, saturate_norm, unicycle_rhs
from uavswarm.registry import Registry

Array = np.ndarray

COMPILED_PLANT_UAVS = 4096
"""From this many UAVs in a batch (``B·N``) the built-in plants integrate with their compiled
RK4 kernels (:mod:`uavswarm.kernels`); below, the NumPy :func:`~uavswarm.models.rk4_step`
(the reference)."""


@dataclass(frozen=True)
class Edit:
    """An engine-side change of the state, applied by :meth:`Plant.apply_edit`.

    ``dp`` [m] is added to the positions and ``dv`` [m/s] to the velocities (ignored by a plant
    without a velocity state); ``heading`` ``(B, N)`` [rad] replaces the heading; each on the
    batch members ``members`` (``(B,)`` bool, ``None`` = all) and UAVs ``agents`` (``None`` =
    all)."""

    dp: Array | None = None
    dv: Array | None = None
    heading: Array | None = None
    members: Array | None = None
    agents: tuple[int, ...] | None = None


@runtime_checkable
class Plant(Protocol):
    """What the engine and the stages ask of a vehicle model (see the module docstring)."""

    name: str
    dim: int
    n_x: int
    n_d: int
    command: str
    position_cols: slice
    velocity_cols: slice | None
    heading_col: int | None
    extras: Mapping[str, str]

    def init(self, x0: Mapping[str, Array]) -> Array: ...
    def advance(self, x: Array, u: Any, d: Array, Tc: float) -> Array: ...
    def positions(self, x: Array) -> Array: ...
    def velocities(self, x: Array, u: Any = None) -> Array: ...
    def headings(self, x: Array) -> Array | None: ...
    def apply_edit(self, x: Array, edit: Edit) -> Array: ...
    def record_extras(self, x: Array, u: Any) -> dict[str, Array]: ...


class PlantBase:
    """Shared members of a plant from its column slices (subclasses set the attributes)."""

    name: str
    dim: int
    n_x: int
    position_cols: slice
    velocity_cols: slice | None = None
    heading_col: int | None = None
    extras: ClassVar[Mapping[str, str]] = {}

    def positions(self, x: Array) -> Array:
        return x[..., self.position_cols]

    def velocities(self, x: Array, u: Any = None) -> Array:
        if self.velocity_cols is None:
            raise NotImplementedError(f"plant {self.name!r} has no velocity state")
        return x[..., self.velocity_cols]

    def headings(self, x: Array) -> Array | None:
        """Heading ``θ`` ``(B, N)`` from the heading column, else (2-D, velocity state) the
        direction ``atan2(v_y, v_x)`` of the velocity; ``None`` otherwise."""
        if self.heading_col is not None:
            return x[..., self.heading_col]
        if self.dim == 2 and self.velocity_cols is not None:
            v = x[..., self.velocity_cols]
            return np.arctan2(v[..., 1], v[..., 0])
        return None

    def apply_edit(self, x: Array, edit: Edit) -> Array:
        """``x`` with ``edit`` applied (a copy)."""
        x = x.copy()
        rows = slice(None) if edit.members is None else np.asarray(edit.members, bool)
        cols = slice(None) if edit.agents is None else list(edit.agents)
        sub = x[rows]
        if edit.dp is not None:
            sub[:, cols, self.position_cols] += np.asarray(edit.dp, dtype=float)
        if edit.dv is not None and self.velocity_cols is not None:
            sub[:, cols, self.velocity_cols] += np.asarray(edit.dv, dtype=float)
        if edit.heading is not None:
            if self.heading_col is None:
                raise ValueError(f"plant {self.name!r} has no heading state to set")
            sub[:, cols, self.heading_col] = np.asarray(edit.heading, dtype=float)[:, cols] \
                if edit.agents is not None else edit.heading
        x[rows] = sub
        return x

    def record_extras(self, x: Array, u: Any) -> dict[str, Array]:
        return {}

    def rhs(self, x: Array, u: Any, d: Array) -> Array:
        raise NotImplementedError(f"plant {self.name!r} defines no rhs")

    def advance(self, x: Array, u: Any, d: Array, Tc: float) -> Array:
        """One control period: ``n_sub`` RK4 steps of ``T_c / n_sub``."""
        n_sub = self.n_sub  # type: ignore[attr-defined]
        return self.substeps(x, u, d, Tc / n_sub, n_sub)

    def substeps(self, x: Array, u: Any, d: Array, h: float, n_sub: int) -> Array:
        """``n_sub`` RK4 steps of :meth:`rhs` with ``u``, ``d`` held: the NumPy reference, or
        from :data:`COMPILED_PLANT_UAVS` UAVs the plant's compiled kernel (``_compiled``, the
        same stages to rounding) if it has one.  A subclass that changes ``rhs`` must set
        ``_compiled = None`` (or override this)."""
        compiled = getattr(self, "_compiled", None)
        if compiled is None or x.shape[0] * x.shape[1] < COMPILED_PLANT_UAVS:
            return rk4_substeps(self.rhs, x, u, d, h, n_sub)
        return compiled(x, u, d, h, n_sub)

    def actuate(self, u: Any, gain: Array, limit: Array) -> Any:
        """An acceleration command after an actuator change: ``sat_{limit}(gain · a)``
        (norm saturation per UAV)."""
        return saturate_norm(gain[..., None] * u, limit[..., None])


PlantFactory = Callable[..., Plant]
plants: Registry[PlantFactory] = Registry("plant")
"""Plant factories ``make(dim, n_sub, **params) -> Plant`` by name."""


@dataclass(frozen=True)
class DoubleIntegrator(PlantBase):
    """Double integrator in ``dim`` dimensions, Eq. (27): ``[p, v]``, ``v̇ = a_cmd + d``."""

    dim: int = 2
    n_sub: int = 4
    name: str = "double_integrator"
    command: ClassVar[str] = "acceleration"

    @property
    def n_x(self) -> int:  # type: ignore[override]
        return 2 * self.dim

    @property
    def n_d(self) -> int:
        """Disturbance channels: an acceleration per axis."""
        return self.dim

    @property
    def position_cols(self) -> slice:  # type: ignore[override]
        return slice(0, self.dim)

    @property
    def velocity_cols(self) -> slice:  # type: ignore[override]
        return slice(self.dim, 2 * self.dim)

    def init(self, x0: Mapping[str, Array]) -> Array:
        return np.concatenate([x0["p"], x0["v"]], axis=-1)

    def rhs(self, x: Array, u: Array, d: Array) -> Array:
        return double_integrator_rhs(x, u, d)

    def _compiled(self, x: Array, u: Any, d: Array, h: float, n_sub: int) -> Array:
        """:func:`kernels.double_integrator_rk4`: the RK4 stages of :meth:`rhs`, compiled."""
        from uavswarm import kernels

        out = np.empty_like(x)
        kernels.double_integrator_rk4(np.ascontiguousarray(x), np.asarray(u + d, dtype=float),
                                      h, n_sub, out)
        return out


def unicycle_velocity(theta: Array, speed: Array) -> Array:
    """Velocity of a unicycle, ``v (cos θ, sin θ)``, ``(..., 2)``; from
    :data:`COMPILED_PLANT_UAVS` UAVs by the vectorised kernel
    (:func:`kernels.unicycle_velocity_lanes`, ``sin``/``cos`` within 1 ulp of NumPy's)."""
    theta = np.asarray(theta, dtype=float)
    speed = np.asarray(speed, dtype=float)
    if theta.size < COMPILED_PLANT_UAVS or theta.shape != speed.shape:
        return speed[..., None] * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    from uavswarm import kernels

    out = np.empty((*theta.shape, 2))
    kernels.unicycle_velocity_lanes(theta.reshape(-1), speed.reshape(-1),
                                    out.reshape(-1, 2))
    return out


def unicycle_actuate(u: Array, gain: Array, limit: Array) -> Array:
    """``(v, ω) -> (clip(g v, -limit, limit), g ω)`` per UAV."""
    v = np.clip(gain * u[..., 0], -limit, limit)
    return np.stack([v, gain * u[..., 1]], axis=-1)


@dataclass(frozen=True)
class Unicycle(PlantBase):
    """Unicycle (2-D), Eq. (38): ``[x, y, θ]``, command ``(v, ω)``, ``d`` a drift velocity."""

    dim: int = 2
    n_sub: int = 4
    name: str = "unicycle"
    command: ClassVar[str] = "unicycle"
    n_x: ClassVar[int] = 3
    n_d: ClassVar[int] = 2
    position_cols: ClassVar[slice] = slice(0, 2)
    heading_col: ClassVar[int] = 2
    extras: ClassVar[Mapping[str, str]] = {"velocity": "m/s"}

    def init(self, x0: Mapping[str, Array]) -> Array:
        return np.concatenate([x0["p"], x0["theta"][..., None]], axis=-1)

    def rhs(self, x: Array, u: Array, d: Array) -> Array:
        return unicycle_rhs(x, u, d)

    def velocities(self, x: Array, u: Array | None = None) -> Array:
        """``v (cos θ, sin θ)`` under the command ``u = (v, ω)``; zero without one."""
        if u is None:
            return np.zeros_like(x[..., :2])
        return unicycle_velocity(x[..., 2], u[..., 0])

    def record_extras(self, x: Array, u: Array) -> dict[str, Array]:
        return {"velocity": self.velocities(x, u)}

    def actuate(self, u: Array, gain: Array, limit: Array) -> Array:
        """``(v, ω)`` after an actuator change: ``gain`` on both, ``|v| ≤ limit``."""
        return unicycle_actuate(u, gain, limit)

    def _compiled(self, x: Array, u: Any, d: Array, h: float, n_sub: int) -> Array:
        """:func:`kernels.unicycle_rk4_lanes`: the RK4 stages of :meth:`rhs`, compiled, the
        loop over UAVs vectorised (branch-free ``sin``/``cos``, equal to the C library's to
        1 ulp)."""
        from uavswarm import kernels

        out = np.empty_like(x)
        kernels.unicycle_rk4_lanes(np.ascontiguousarray(x), np.ascontiguousarray(u, dtype=float),
                             np.ascontiguousarray(d, dtype=float), h, n_sub, out)
        return out


@dataclass(frozen=True)
class MissionPlant(PlantBase):
    """Hybrid 2-D plant ``[x, y, v_x, v_y, θ]`` of the cruise -> cluster mission.  The command
    is ``(a (B,N,2), vω (B,N,2), stage (B,))``; disturbance channels ``[a_x, a_y]`` (cruise) and
    ``[d_x, d_y]`` (cluster).  The velocity columns hold the double integrator's velocity; in
    the cluster stage they are frozen and the velocity is the unicycle's, recorded as the
    extra ``velocity``."""

    dim: int = 2
    n_sub: int = 4
    name: str = "mission_hybrid"
    command: ClassVar[str] = "hybrid"
    n_x: ClassVar[int] = 5
    n_d: ClassVar[int] = 4
    position_cols: ClassVar[slice] = slice(0, 2)
    velocity_cols: ClassVar[slice] = slice(2, 4)
    heading_col: ClassVar[int] = 4
    extras: ClassVar[Mapping[str, str]] = {"velocity": "m/s"}

    def init(self, x0: Mapping[str, Array]) -> Array:
        """``θ`` starts along the initial velocity (the cruise stage does not move it)."""
        v0 = x0["v"]
        heading0 = np.arctan2(v0[..., 1], v0[..., 0])
        return np.concatenate([x0["p"], v0, heading0[..., None]], axis=-1)

    def rhs(self, x: Array, u: tuple[Array, Array, Array], d: Array) -> Array:
        a, vw, stage = u
        cruise = (stage == 0)[:, None, None]
        di = double_integrator_rhs(x[..., :4], a, d[..., :2])
        uni = unicycle_rhs(x[..., [0, 1, 4]], vw, d[..., 2:])
        out_cruise = np.concatenate([di, np.zeros_like(x[..., :1])], axis=-1)
        out_cluster = np.concatenate([uni[..., :2], np.zeros_like(x[..., 2:4]), uni[..., 2:]],
                                     axis=-1)
        return np.where(cruise, out_cruise, out_cluster)

    def velocities(self, x: Array, u: tuple[Array, Array, Array] | None = None) -> Array:
        """The double integrator's velocity in stage 0, the unicycle's ``v (cos θ, sin θ)``
        in stage 1 (needs the command ``u``)."""
        if u is None:
            return x[..., 2:4]
        _, vw, stage = u
        cruise = stage == 0
        if cruise.all():
            return x[..., 2:4]
        v_cl = unicycle_velocity(x[..., 4], vw[..., 0])
        return np.where(cruise[:, None, None], x[..., 2:4], v_cl)

    def record_extras(self, x: Array, u: tuple[Array, Array, Array]) -> dict[str, Array]:
        return {"velocity": self.velocities(x, u)}

    def actuate(self, u: tuple[Array, Array, Array], gain: Array, limit: Array
                ) -> tuple[Array, Array, Array]:
        """Both stages' commands after an actuator change (the limit caps ``|a|`` and
        ``|v|``)."""
        a, vw, stage = u
        return (saturate_norm(gain[..., None] * a, limit[..., None]),
                unicycle_actuate(vw, gain, limit), stage)

    def _compiled(self, x: Array, u: Any, d: Array, h: float, n_sub: int) -> Array:
        """:func:`kernels.mission_rk4`: the RK4 stages of :meth:`rhs`, compiled."""
        from uavswarm import kernels

        a, vw, stage = u
        out = np.empty_like(x)
        kernels.mission_rk4(np.ascontiguousarray(x), np.asarray(a + d[..., :2], dtype=float),
                            np.ascontiguousarray(vw, dtype=float),
                            np.ascontiguousarray(d[..., 2:], dtype=float),
                            np.ascontiguousarray(stage == 0), h, n_sub, out)
        return out


plants.register("double_integrator", DoubleIntegrator)
plants.register("unicycle", Unicycle)
plants.register("mission_hybrid", MissionPlant)


def make_plant(name: str, dim: int, n_sub: int, params: Mapping[str, Any] | None = None
               ) -> Plant:
    """Build the registered plant ``name`` (raises ``KeyError`` listing the known ones)."""
    return plants[name](dim=dim, n_sub=n_sub, **dict(params or {}))


def _vehicle_factory(kind: str) -> PlantFactory:
    def make(dim: int = 2, n_sub: int = 4, **params: Any) -> Plant:
        from uavswarm.plants.vehicle import make_vehicle_plant

        return make_vehicle_plant(kind, dim, n_sub, **params)

    make.__doc__ = f"The {kind!r} quadrotor plant (:mod:`uavswarm.plants.vehicle`)."
    return make


for _kind in ("quad", "rotorpy", "lagged"):
    plants.register(_kind, _vehicle_factory(_kind))
