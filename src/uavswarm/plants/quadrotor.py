"""The ``quad`` and ``rotorpy`` plants (and the base of ``lagged``): swarm commands flown by a
vehicle model.

Each plant takes the same commands as the idealised plant of its stage (``a`` for the cruise,
``(v, ω)`` for the cluster stage, ``(a, (v, ω), stage)`` for the mission), turns them into flat
outputs (:mod:`uavswarm.vehicles.adapters`) and advances one control period ``T_c`` in
``T_c · inner_rate`` inner steps (rotorpy's default rate, 100 Hz): controller, then dynamics with
its command held.  The state keeps the idealised plant's first columns, so the swarm controllers
read it unchanged:

``[x, y, v_x, v_y, θ | z, v_z, q (4), ω (3), Ω (4) | sat, d_nn]`` (``quad``, ``rotorpy``) and
``[x, y, v_x, v_y, θ | a_x, a_y | sat, d_nn]`` (``lagged``), where ``θ`` is the heading the
unicycle law sees (:func:`adapters.heading_from_velocity`), ``sat`` the fraction of the last
period's inner steps with a saturated actuator and ``d_nn`` each UAV's smallest 3-D
nearest-neighbour distance over the last period's inner steps (collision checks at the inner
rate).  Disturbance channels: ``[a_x, a_y]`` an external acceleration, ``[d_x, d_y]`` (cluster
stage) a horizontal wind velocity (it acts through the drag terms).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import Field, field_validator

from uavswarm.params import Strict
from uavswarm.plants.base import COMMANDS, PlantBase, plants
from uavswarm.vehicles import adapters
from uavswarm.vehicles.params import VEHICLES, Vehicle, pack, vehicle

Array = np.ndarray

HEAD = 5  # [x, y, v_x, v_y, θ]
NO_NEIGHBOUR = 1e300
"""``d_nn`` of a UAV without neighbours (the state must stay finite for the engine's check)."""


def split_command(command: str, u: Any, shape: tuple[int, int]) -> tuple[Array, Array, Array]:
    """``(a (B,N,2), vw (B,N,2), cruise (B,) bool)`` of a command of kind ``command``."""
    b, n = shape
    if command == "hybrid":
        a, vw, st = u
        return a, vw, np.asarray(st) == 0
    if command == "acceleration":
        return u, np.zeros((b, n, 2)), np.ones(b, bool)
    return np.zeros((b, n, 2)), u, np.zeros(b, bool)


def split_disturbance(command: str, d: Array) -> tuple[Array, Array]:
    """``(external acceleration (B,N,2), wind velocity (B,N,2))`` from the channels."""
    zero = np.zeros((*d.shape[:-1], 2))
    if command == "hybrid":
        return d[..., :2], d[..., 2:4]
    if command == "acceleration":
        return d[..., :2], zero
    return zero, d[..., :2]


def nn_distances(p3: Array) -> Array:
    """Each UAV's nearest-neighbour distance in its batch member, ``(B, N, 3) -> (B, N)``."""
    b, n, _ = p3.shape
    if n <= 4096:
        from uavswarm.vehicles.dynamics import nn_distance

        out = np.empty((b, n))
        nn_distance(np.ascontiguousarray(p3), out)
        return out
    from scipy.spatial import cKDTree

    return np.stack([cKDTree(p3[k]).query(p3[k], k=2)[0][:, 1] for k in range(b)])


@dataclass(frozen=True)
class VehiclePlant(PlantBase):
    """What the three plants share: command kind, vehicle, altitude, inner rate, the loop.

    ``command`` is the kind of command it takes (``hybrid`` for the mission, ``acceleration``
    for the cruise stage, ``unicycle`` for the cluster stage; :meth:`for_command` switches)."""

    command: str = "hybrid"
    vehicle: str = "crazyflie"
    z0: float = 10.0
    inner_rate: float = 100.0
    n_rk4: int = 2
    radius: float | None = None
    heading_speed_min: float = 0.2
    drag_feedforward: bool = False
    dim: int = 2
    position_cols: ClassVar[slice] = slice(0, 2)
    velocity_cols: ClassVar[slice] = slice(2, 4)
    heading_col: ClassVar[int] = 4
    veh: Vehicle = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, kind in (("z0", float), ("inner_rate", float), ("heading_speed_min", float),
                           ("radius", float), ("n_rk4", int), ("dim", int)):
            v = getattr(self, name)
            if v is None and name == "radius":
                continue
            ok = (isinstance(v, int | float) and not isinstance(v, bool)
                  and (kind is float or isinstance(v, int)) and math.isfinite(v))
            if not ok:
                raise ValueError(f"{name} = {v!r}: must be a finite "
                                 f"{'number' if kind is float else 'integer'}")
        if not isinstance(self.drag_feedforward, bool):
            raise ValueError(f"drag_feedforward = {self.drag_feedforward!r}: must be true or "
                             "false")
        if self.command not in COMMANDS:
            raise ValueError(f"command = {self.command!r}: allowed {', '.join(COMMANDS)}")
        if self.dim != 2:
            raise ValueError(f"plant {self.name!r} flies the planar swarm (dim = 2) at "
                             "altitude plant.params.z0; dim = 3 is not available")
        if self.inner_rate <= 0 or self.n_rk4 < 1:
            raise ValueError("inner_rate must be > 0 [Hz] and n_rk4 >= 1")
        try:
            object.__setattr__(self, "veh", vehicle(self.vehicle))
        except KeyError as e:
            raise ValueError(f"vehicle: {e.args[0]}") from None
        if self.radius is None:
            object.__setattr__(self, "radius", self.veh.radius)

    def for_command(self, command: str) -> VehiclePlant:
        """This plant taking commands of kind ``command`` (the stage's)."""
        return dataclasses.replace(self, command=command)

    @property
    def n_d(self) -> int:
        return 4 if self.command == "hybrid" else 2

    def n_inner(self, Tc: float) -> int:
        return max(1, round(Tc * self.inner_rate))

    if TYPE_CHECKING:  # the state layout and inner step, given by each subclass
        def init_state(self, p0: Array, v0: Array, theta0: Array) -> Array: ...
        def body_of(self, x: Array) -> Array: ...
        def state_of(self, body: Array, x: Array) -> Array: ...
        def positions3(self, body: Array) -> Array: ...
        def inner(self, body: Array, ref: Array, wind: Array, acc: Array, dt: float
                  ) -> tuple[Array, Array]: ...

    def init(self, x0: Mapping[str, Array]) -> Array:
        """At altitude ``z_0``, level, at rest vertically, with the horizontal velocity and
        ``θ`` along it (the idealised mission plant's start)."""
        v0 = x0["v"]
        theta = (np.arctan2(v0[..., 1], v0[..., 0]) if self.command != "unicycle"
                 else x0["theta"])
        return self.init_state(x0["p"], v0, theta)

    # -- the loop: reference, inner step, collision check --------------------------------
    def advance(self, x: Array, u: Any, d: Array, Tc: float) -> Array:
        """One control period: ``n_inner`` steps of controller + held-command dynamics."""
        b, n, _ = x.shape
        a, vw, cruise = split_command(self.command, u, (b, n))
        acc, wind = split_disturbance(self.command, d)
        k = self.n_inner(Tc)
        dt = Tc / k
        p0, v0, th0 = x[..., :2].copy(), x[..., 2:4].copy(), x[..., 4].copy()
        body = self.body_of(x)
        sat = np.zeros((b, n))
        d_nn = np.full((b, n), NO_NEIGHBOUR)
        for j in range(k):
            ref = adapters.mission_flat_output(p0, v0, th0, a, vw, cruise, j * dt, self.z0)
            if self.drag_feedforward:
                ref[..., 6:8] += self.veh.hover_drag_rate * ref[..., 3:5]
            body, s = self.inner(body, ref, wind, acc, dt)
            sat += s
            d_nn = np.minimum(d_nn, np.minimum(nn_distances(self.positions3(body)),
                                               NO_NEIGHBOUR))
        out = self.state_of(body, x)
        speed_cmd = np.where(cruise[:, None], 1.0, vw[..., 0])
        th_virtual = np.where(cruise[:, None], th0, th0 + vw[..., 1] * Tc)
        out[..., 4] = adapters.heading_from_velocity(out[..., 2:4], th_virtual, speed_cmd,
                                                     self.heading_speed_min)
        out[..., -2] = sat / k
        out[..., -1] = d_nn
        return out


@dataclass(frozen=True)
class RigidBodyPlant(VehiclePlant):
    """State handling of the rigid-body plants (``quad``, ``rotorpy``)."""

    n_x: ClassVar[int] = HEAD + 15 + 2
    extras: ClassVar[Mapping[str, str]] = {
        "altitude": "m", "tilt": "rad", "body_rates": "rad/s", "rotor_speeds": "rad/s",
        "motor_saturated": "1", "nn_distance_3d": "m"}

    def init_state(self, p0: Array, v0: Array, theta0: Array) -> Array:
        """Rotors at hover speed, quaternion level."""
        b, n, _ = p0.shape
        x = np.zeros((b, n, self.n_x))
        x[..., :2], x[..., 2:4], x[..., 4] = p0, v0, theta0
        x[..., 5] = self.z0
        x[..., 10] = 1.0
        x[..., 14:18] = self.veh.hover_speed
        x[..., -1] = NO_NEIGHBOUR
        return x

    def body_of(self, x: Array) -> Array:
        """``(B, N, 17)`` rigid-body state ``[p, v, q, ω, Ω]``."""
        return np.concatenate([x[..., 0:2], x[..., 5:6], x[..., 2:4], x[..., 6:7],
                               x[..., 7:18]], axis=-1)

    def state_of(self, body: Array, x: Array) -> Array:
        out = x.copy()
        out[..., 0:2], out[..., 5] = body[..., 0:2], body[..., 2]
        out[..., 2:4], out[..., 6] = body[..., 3:5], body[..., 5]
        out[..., 7:18] = body[..., 6:17]
        return out

    def positions3(self, body: Array) -> Array:
        return body[..., 0:3]

    def record_extras(self, x: Array, u: Any = None) -> dict[str, Array]:
        """Altitude, tilt, body rates, rotor speeds, the saturated fraction of the last
        period's inner steps and the smallest 3-D nearest-neighbour distance over it."""
        from uavswarm.vehicles.dynamics import tilt

        return {"altitude": x[..., 5], "tilt": tilt(x[..., 7:11]), "body_rates": x[..., 11:14],
                "rotor_speeds": x[..., 14:18], "motor_saturated": x[..., -2],
                "nn_distance_3d": x[..., -1]}


@dataclass(frozen=True)
class QuadPlant(RigidBodyPlant):
    """Native compiled rigid body + SE(3) control (:mod:`uavswarm.vehicles.dynamics`)."""

    name: str = "quad"
    aero: bool = True

    @property
    def packed(self) -> Array:
        """The kernels' parameter vector (:func:`vehicle_params.pack`), computed once."""
        p = self.__dict__.get("_packed")
        if p is None:
            p = pack(self.veh, self.aero)
            object.__setattr__(self, "_packed", p)
        return p

    def inner(self, body: Array, ref: Array, wind: Array, acc: Array, dt: float
              ) -> tuple[Array, Array]:
        from uavswarm.vehicles.dynamics import inner_step

        b, n, _ = body.shape
        m = b * n
        out = np.empty((m, 17))
        sat = np.empty(m, dtype=np.bool_)
        w3 = np.zeros((m, 3))
        w3[:, :2] = wind.reshape(m, 2)
        a3 = np.zeros((m, 3))
        a3[:, :2] = acc.reshape(m, 2)
        inner_step(np.ascontiguousarray(body.reshape(m, 17)), np.ascontiguousarray(
            ref.reshape(m, -1)), w3, a3, self.packed, dt, self.n_rk4, out, sat)
        return out.reshape(b, n, 17), sat.reshape(b, n)


def rotorpy_available() -> bool:
    try:
        import rotorpy  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class RotorpyPlant(RigidBodyPlant):
    """The reference: rotorpy's own ``Multirotor`` and ``SE3Control`` per UAV (both hold no
    flight state, so one instance of each serves every UAV), stepped like rotorpy's
    ``simulate``: ``controller.update`` then ``vehicle.step`` (``solve_ivp``, RK45)."""

    name: str = "rotorpy"
    rtol: float | None = None
    atol: float | None = None

    def _objects(self) -> tuple[Any, Any]:
        cache = self.__dict__.get("_rp")
        if cache is None:
            try:
                from rotorpy.controllers.quadrotor_control import SE3Control
                from rotorpy.vehicles.multirotor import Multirotor
            except ImportError as e:
                raise ImportError("plant 'rotorpy' needs rotorpy: pip install "
                                  "'uavswarm[quad]' (rotorpy==3.0.0)") from e
            kw: dict[str, Any] = {"method": "RK45"}
            if self.rtol is not None:
                kw["rtol"] = self.rtol
            if self.atol is not None:
                kw["atol"] = self.atol
            cache = (Multirotor(self.veh.params, integrator_kwargs=kw),
                     SE3Control(self.veh.params))
            object.__setattr__(self, "_rp", cache)
        return cache

    def inner(self, body: Array, ref: Array, wind: Array, acc: Array, dt: float
              ) -> tuple[Array, Array]:
        if np.any(acc != 0):
            raise ValueError("plant 'rotorpy' takes no external acceleration disturbance "
                             "(rotorpy has no such input); use wind or plant 'quad'")
        mr, ctl = self._objects()
        b, n, _ = body.shape
        out = np.empty_like(body)
        sat = np.zeros((b, n), dtype=bool)
        lo, hi = mr.rotor_speed_min, mr.rotor_speed_max
        for i in range(b):
            for j in range(n):
                s = body[i, j]
                state = {"x": s[0:3].copy(), "v": s[3:6].copy(), "q": s[6:10].copy(),
                         "w": s[10:13].copy(), "wind": np.array([*wind[i, j], 0.0]),
                         "rotor_speeds": s[13:17].copy()}
                r = ref[i, j]
                flat = {"x": r[0:3], "x_dot": r[3:6], "x_ddot": r[6:9], "x_dddot": np.zeros(3),
                        "x_ddddot": np.zeros(3), "yaw": r[9], "yaw_dot": r[10]}
                control = ctl.update(0.0, state, flat)
                cmd = control["cmd_motor_speeds"]
                sat[i, j] = bool(np.any((cmd < lo) | (cmd > hi)))
                new = mr.step(state, control, dt)
                out[i, j] = np.concatenate([new["x"], new["v"], new["q"], new["w"],
                                            new["rotor_speeds"]])
        return out, sat


class VehicleParams(Strict):
    """``[plant] params`` every vehicle plant takes (``quad``, ``rotorpy``, ``lagged``)."""

    vehicle: str = Field("crazyflie", description="airframe: " + ", ".join(VEHICLES))
    z0: float = Field(10.0, description="flight altitude [m]")
    inner_rate: float = Field(100.0, gt=0, description="inner-loop rate [Hz]")
    n_rk4: int = Field(2, ge=1, description="RK4 steps per inner step")
    radius: float | None = Field(None, gt=0, description="collision radius [m] (default: "
                                 "the vehicle's)")
    heading_speed_min: float = Field(0.2, ge=0, description="speed [m/s] below which the "
                                     "heading follows the command, not the velocity")
    drag_feedforward: bool = Field(False, description="add the hover drag to the reference")

    @field_validator("vehicle")
    @classmethod
    def _known_vehicle(cls, v: str) -> str:
        if v not in VEHICLES:
            raise ValueError(f"unknown vehicle; allowed: {', '.join(VEHICLES)}")
        return v


class QuadParams(VehicleParams):
    """``[plant] params`` of ``quad``."""

    aero: bool = Field(True, description="rotor drag and induced-velocity terms")


class RotorpyParams(VehicleParams):
    """``[plant] params`` of ``rotorpy``."""

    rtol: float | None = Field(None, gt=0, description="solve_ivp rtol (rotorpy's default)")
    atol: float | None = Field(None, gt=0, description="solve_ivp atol (rotorpy's default)")


def vehicle_factory(cls: type[VehiclePlant]) -> Any:
    """The registry factory of a vehicle plant class: ``make(dim, n_sub, **params)`` (``n_sub``
    is not used: these plants step at ``inner_rate``)."""

    def make(dim: int = 2, n_sub: int = 4, **params: Any) -> VehiclePlant:
        return cls(dim=dim, **params)

    make.__doc__ = f"The {cls.name!r} plant (:class:`{cls.__qualname__}`)."
    return make


plants.register("quad", vehicle_factory(QuadPlant), params=QuadParams)
plants.register("rotorpy", vehicle_factory(RotorpyPlant), params=RotorpyParams)
