"""The controller contract: what a stage's controller gives the engine and the mission.

A controller is an immutable object; its per-run memory is the ``state`` dict it returns (batch
arrays), so the engine can restart, copy and record it.  :class:`Controller` lists every member
the engine and the mission call; :class:`ControllerBase` gives the optional ones their defaults,
so a plug-in controller that subclasses it writes only ``init`` and ``step``.

On arrays ``p (B, N, dim)`` and ``r`` -- what the stage reads besides the positions: the
velocities ``(B, N, dim)`` (``Stage.reads = "velocity"``) or the headings ``(B, N)``
(``"heading"``):

* ``init(p0, r0) -> state``;
* ``step(state, t, p, r) -> (u, state, signals)``: the command ``u`` of the stage's kind
  (``(B, N, dim)`` accelerations, or ``(B, N, 2)`` unicycle ``(v, ω)``) and the signals the stage
  records (``Stage.signals``);
* ``with_view(view) -> Controller`` (optional): the controller answering its neighbour queries
  from a limited :class:`~uavswarm.sensing.View` (range, noise, delay, losses, faults); default:
  no such controller (a scenario with ``[sensing]`` or ``[faults]`` is refused, naming it);
* ``reset(state, members, speed=None) -> state`` (optional): forget the memory of the batch
  ``members`` (``(B,)`` bool) when they enter the stage mid-run (a mission's hand-off); default:
  the state unchanged;
* ``wants_speed`` (optional): whether :meth:`reset` wants the entering UAVs' speeds
  ``(n_members, N)``; default ``False``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from uavswarm.errors import ConfigError
from uavswarm.sensing import View

Array = np.ndarray


@runtime_checkable
class Controller(Protocol):
    """Every member the engine and the mission use (see the module docstring)."""

    @property
    def wants_speed(self) -> bool: ...
    def init(self, p0: Array, r0: Array) -> dict[str, Array]: ...
    def step(self, state: dict[str, Array], t: float, p: Array, r: Array
             ) -> tuple[Any, dict[str, Array], dict[str, Any]]: ...
    def with_view(self, view: View) -> Controller: ...
    def reset(self, state: dict[str, Array], members: Array, speed: Array | None = None
              ) -> dict[str, Array]: ...


class ControllerBase:
    """Defaults of the optional members of :class:`Controller`."""

    @property
    def wants_speed(self) -> bool:
        """``False``: :meth:`reset` takes no speeds."""
        return False

    def with_view(self, view: View) -> Any:
        """No limited-view variant: refused with a one-line error naming the controller."""
        raise ConfigError(f"controller {type(self).__name__} cannot read a limited view of its "
                          "neighbours (it defines no with_view); drop the [sensing] and "
                          "[faults] tables or give the controller a with_view")

    def reset(self, state: dict[str, Array], members: Array, speed: Array | None = None
              ) -> dict[str, Array]:
        """The state unchanged: the controller keeps no memory to forget."""
        return state


def missing_members(obj: object) -> list[str]:
    """The members of :class:`Controller` that ``obj`` lacks (empty: it is a controller)."""
    names = ("wants_speed", "init", "step", "with_view", "reset")
    return [n for n in names if not hasattr(obj, n)]


def require_controller(obj: Any, stage: str) -> Controller:
    """``obj`` if it has every member of :class:`Controller`, else a :class:`ConfigError`
    naming the stage, the missing members and the fix (checked once, when a run is set up)."""
    missing = missing_members(obj)
    if missing:
        raise ConfigError(f"stage {stage!r}: controller {type(obj).__name__} lacks "
                          f"{', '.join(missing)}; subclass uavswarm.ControllerBase for the "
                          "defaults of the optional members")
    return obj


@dataclass(frozen=True)
class StageContext:
    """What every stage's controller may read from the scenario besides its own table: the
    target ``p_O`` ``(dim,)`` [m], the attraction coefficient ``k_a`` [1/s²], the safety
    distance ``d_s`` and field radius ``d_0`` [m], the control period ``T_c`` [s], the spatial
    dimension and the number of UAVs."""

    p_o: Array
    k_a: float
    d_s: float
    d0: float
    Tc: float
    dim: int
    n_agents: int
