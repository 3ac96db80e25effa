"""The plant contract: :class:`Plant` (the protocol), :class:`PlantBase` (its defaults), the
:data:`plants` registry of :class:`PlantEntry` (a factory and its parameter model).

A plant owns its state layout and its integration.  The engine asks it for everything it needs
(positions for the pair queries, velocities for the record, the number of disturbance channels)
and never writes the state itself: gusts, sensor noise and stage hand-offs go through
:meth:`Plant.apply_edit`.

Add a plant: subclass :class:`PlantBase` (it gives the edits, positions, velocities, headings
from the column slices, ``actuate`` and ``for_command``), write ``init``, ``rhs`` (or
``advance``), and register a factory ``make(dim, n_sub, **params) -> Plant`` with its
parameter model: ``plants.register("name", make, params=MyParams)``.  Scenarios pick it with
``[plant] name = "name"``; ``[plant] params`` are validated against ``MyParams`` when the
scenario is loaded (and when a sweep expands), so a typo is a one-line error naming the key.

Compiled fast path (:data:`COMPILED_PLANT_UAVS`): a plant class may define
``compiled_substeps(x, u, d, h, n_sub)``, a compiled equivalent of ``n_sub`` RK4 steps of its
``rhs``.  It serves only a class whose ``rhs`` it computes: the class that defines the kernel
must be the class that defines the ``rhs`` in use, or a subclass of it
(:func:`kernel_serves`).  A subclass that overrides ``rhs`` therefore integrates its own
``rhs`` in NumPy at every size, unless it opts in by defining ``compiled_substeps`` itself.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from pydantic import BaseModel

from uavswarm.models import rk4_substeps, saturate_norm
from uavswarm.params import resolve_params
from uavswarm.registry import Registry

Array = np.ndarray

COMPILED_PLANT_UAVS = 4096
"""From this many UAVs in a batch (``B·N``) a plant whose compiled kernel serves it
(:func:`kernel_serves`) integrates with that kernel (:mod:`uavswarm.kernels`); below, the
NumPy :func:`~uavswarm.models.rk4_substeps` (the reference)."""

COMMANDS = ("acceleration", "unicycle", "hybrid")
"""The kinds of command a stage gives: ``a (B, N, dim)``; ``(v, ω)`` as ``(B, N, 2)``;
``(a, vω, stage (B,))`` for the mission."""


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
    """Everything the engine, the stages and the faults ask of a vehicle model, on state arrays
    ``x (B, N, n_x)``.

    * ``name``; ``dim`` (dimension of the positions the controllers see); ``n_x``; ``n_d``
      (disturbance channels per UAV); ``command`` (one of :data:`COMMANDS`);
      ``position_cols`` / ``velocity_cols`` (slices of ``x``; ``velocity_cols`` ``None``
      when the velocity is not a state); ``heading_col`` (column of ``θ`` or ``None``);
      ``extras`` (``{name: unit}`` of what :meth:`record_extras` returns).
    * ``init(x0)``: the state from ``{"p": (B, N, dim), "v": (B, N, dim), "theta": (B, N)}``.
    * ``advance(x, u, d, Tc)``: one control period with ``u`` and ``d (B, N, n_d)`` held.
    * ``positions``, ``velocities(x, u=None)``, ``headings`` (``None`` without a heading).
    * ``apply_edit(x, edit)``: an engine-side change (:class:`Edit`).
    * ``actuate(u, gain, limit)``: the command after an actuator fault, ``gain (B, N)`` times
      the command with its translational part capped at ``limit (B, N)``; default
      (:class:`PlantBase`) by the kind of command.
    * ``for_command(command)``: this plant taking commands of another kind; default: itself
      for its own kind, else a ``ValueError``.
    * ``record_extras(x, u)``: ``{name: (B, N, ...)}`` written beside the state; default none.
    """

    # read-only members: a plant gives each as a field, a class constant or a property
    @property
    def name(self) -> str: ...
    @property
    def dim(self) -> int: ...
    @property
    def n_x(self) -> int: ...
    @property
    def n_d(self) -> int: ...
    @property
    def command(self) -> str: ...
    @property
    def position_cols(self) -> slice: ...
    @property
    def velocity_cols(self) -> slice | None: ...
    @property
    def heading_col(self) -> int | None: ...
    @property
    def extras(self) -> Mapping[str, str]: ...

    def init(self, x0: Mapping[str, Array]) -> Array: ...
    def advance(self, x: Array, u: Any, d: Array, Tc: float) -> Array: ...
    def positions(self, x: Array) -> Array: ...
    def velocities(self, x: Array, u: Any = None) -> Array: ...
    def headings(self, x: Array) -> Array | None: ...
    def apply_edit(self, x: Array, edit: Edit) -> Array: ...
    def actuate(self, u: Any, gain: Array, limit: Array) -> Any: ...
    def for_command(self, command: str) -> Plant: ...
    def record_extras(self, x: Array, u: Any) -> dict[str, Array]: ...


PLANT_MEMBERS = ("name", "dim", "n_x", "n_d", "command", "position_cols", "velocity_cols",
                 "heading_col", "extras", "init", "advance", "positions", "velocities",
                 "headings", "apply_edit", "actuate", "for_command", "record_extras")
"""The members of :class:`Plant`, checked once when a plant is built (:func:`require_plant`)."""


def require_plant(obj: Any, name: str) -> Plant:
    """``obj`` if it has every member of :class:`Plant`, else a ``TypeError`` listing what it
    lacks (and that :class:`PlantBase` gives the optional ones)."""
    missing = [m for m in PLANT_MEMBERS if not hasattr(obj, m)]
    if missing:
        raise TypeError(f"plant {name!r} ({type(obj).__qualname__}) lacks {', '.join(missing)}"
                        "; subclass uavswarm.PlantBase for the optional members")
    return obj


def owner_of(cls: type, attr: str) -> type | None:
    """The first class in ``cls``'s MRO whose body defines ``attr``."""
    return next((k for k in cls.__mro__ if attr in vars(k)), None)


_SERVES: dict[type, bool] = {}
"""Cache of :func:`kernel_serves` by class (a dict: ``functools.cache`` cannot be typed for a
class argument)."""


def kernel_serves(cls: type) -> bool:
    """Whether ``cls``'s ``compiled_substeps`` computes ``cls``'s ``rhs``: the class that
    defines the kernel is the class that defines the ``rhs`` in use, or a subclass of it
    (cached per class)."""
    if cls not in _SERVES:
        kern, rhs = owner_of(cls, "compiled_substeps"), owner_of(cls, "rhs")
        if kern is None or rhs is None or vars(kern)["compiled_substeps"] is None:
            _SERVES[cls] = False
        else:
            _SERVES[cls] = issubclass(kern, rhs)
    return _SERVES[cls]


class PlantBase:
    """Defaults of the :class:`Plant` members from the column slices (subclasses set the
    attributes and write ``init`` and ``rhs`` or ``advance``)."""

    if TYPE_CHECKING:  # read-only to the checker: a subclass gives each as a dataclass
        # field, a class constant or a property; at runtime only the two defaults below exist
        @property
        def name(self) -> str: ...
        @property
        def dim(self) -> int: ...
        @property
        def n_x(self) -> int: ...
        @property
        def n_d(self) -> int: ...
        @property
        def command(self) -> str: ...
        @property
        def position_cols(self) -> slice: ...
        @property
        def velocity_cols(self) -> slice | None: ...
        @property
        def heading_col(self) -> int | None: ...
    else:
        velocity_cols = None
        heading_col = None
    extras: ClassVar[Mapping[str, str]] = {}
    compiled_substeps: ClassVar[Callable[..., Array] | None] = None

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

    def for_command(self, command: str) -> Plant:
        """This plant if it takes ``command`` commands, else a ``ValueError``."""
        if command != self.command:
            raise ValueError(f"plant {self.name!r} takes {self.command} commands, not "
                             f"{command} commands")
        return self  # type: ignore[return-value]

    def rhs(self, x: Array, u: Any, d: Array) -> Array:
        raise NotImplementedError(f"plant {self.name!r} defines no rhs")

    def advance(self, x: Array, u: Any, d: Array, Tc: float) -> Array:
        """One control period: ``n_sub`` RK4 steps of ``T_c / n_sub``."""
        n_sub = self.n_sub  # type: ignore[attr-defined]
        return self.substeps(x, u, d, Tc / n_sub, n_sub)

    def substeps(self, x: Array, u: Any, d: Array, h: float, n_sub: int) -> Array:
        """``n_sub`` RK4 steps of :meth:`rhs` with ``u``, ``d`` held: the NumPy reference, or
        from :data:`COMPILED_PLANT_UAVS` UAVs ``compiled_substeps`` where it computes this
        class's ``rhs`` (:func:`kernel_serves`)."""
        if x.shape[0] * x.shape[1] >= COMPILED_PLANT_UAVS and kernel_serves(type(self)):
            return self.compiled_substeps(x, u, d, h, n_sub)  # type: ignore[misc]
        return rk4_substeps(self.rhs, x, u, d, h, n_sub)

    def actuate(self, u: Any, gain: Array, limit: Array) -> Any:
        """The command after an actuator change, by the kind of command: an acceleration
        ``sat_{limit}(g a)`` (norm saturation per UAV); ``(v, ω) -> (clip(g v, ±limit), g ω)``;
        the hybrid command both, its stage unchanged."""
        if self.command == "acceleration":
            return saturate_norm(gain[..., None] * u, limit[..., None])
        if self.command == "unicycle":
            return unicycle_actuate(u, gain, limit)
        a, vw, stage = u
        return (saturate_norm(gain[..., None] * a, limit[..., None]),
                unicycle_actuate(vw, gain, limit), stage)


def unicycle_actuate(u: Array, gain: Array, limit: Array) -> Array:
    """``(v, ω) -> (clip(g v, -limit, limit), g ω)`` per UAV."""
    v = np.clip(gain * u[..., 0], -limit, limit)
    return np.stack([v, gain * u[..., 1]], axis=-1)


PlantFactory = Callable[..., Plant]
FIXED_ARGS = ("dim", "n_sub", "name")
"""What the engine passes every plant factory itself, and a plant's name: not ``[plant] params``."""


@dataclass(frozen=True)
class PlantEntry:
    """A registered plant: ``factory(dim, n_sub, **params) -> Plant`` and the pydantic model
    of its ``params`` (``None``: the keyword arguments of ``factory`` are the allowed keys)."""

    name: str
    factory: PlantFactory
    params: type[BaseModel] | None = None

    def resolve(self, raw: Mapping[str, Any] | None) -> dict[str, Any]:
        """The validated keyword arguments of ``raw`` (``[plant] params``), or a one-line
        ``ValueError`` naming ``plant.params.<key>``."""
        raw = dict(raw or {})
        owner = f"plant {self.name!r}"
        if self.params is not None:
            return resolve_params(self.params, raw, "plant.params", owner).model_dump(
                exclude_unset=True)
        sig = inspect.signature(self.factory)
        if any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
            return raw
        allowed = [n for n in sig.parameters if n not in FIXED_ARGS]
        bad = sorted(set(raw) - set(allowed))
        if bad:
            raise ValueError(f"plant.params.{bad[0]}: not a parameter of {owner} (allowed: "
                             f"{', '.join(allowed) or 'none'})")
        return raw

    def __call__(self, dim: int, n_sub: int, **params: Any) -> Plant:
        return require_plant(self.factory(dim=dim, n_sub=n_sub, **params), self.name)


def plant_entry(name: str, factory: PlantFactory, params: type[BaseModel] | None = None
                ) -> PlantEntry:
    """The registry's ``make``: ``plants.register(name, factory, params=Model)``."""
    return PlantEntry(name, factory, params)


plants: Registry[PlantEntry] = Registry("plant", make=plant_entry)
"""Plant entries by name (:class:`PlantEntry`)."""


def make_plant(name: str, dim: int, n_sub: int, params: Mapping[str, Any] | None = None
               ) -> Plant:
    """Build the registered plant ``name`` with validated ``params`` (``KeyError`` listing the
    known plants; ``ValueError`` naming a bad key)."""
    entry = plants[name]
    return entry(dim, n_sub, **entry.resolve(params))
