"""Faults: lost, frozen and degraded UAVs, as timed events the engine applies through the plant
protocol (a core module; pure functions of ``(B, N)`` status arrays).

Each UAV of each batch member has a status (:data:`ACTIVE`, :data:`FROZEN`, :data:`OBSTACLE`,
:data:`REMOVED`), a command gain and a command limit.  At an event's time (*ours*):

* ``lose``: the UAVs stop (their velocity state is zeroed through :meth:`Plant.apply_edit`, their
  command is zero from then on) and, by ``faults.mode``, are *removed* (they send no messages,
  so nobody sees them, and no longer count in collisions or swarm metrics) or stay as *static
  obstacles* (seen and counted in collisions, but not swarm members);
* ``freeze``: the UAVs stop responding (zero command; a double integrator coasts on, a
  unicycle, whose speed is commanded, stops) but stay in the swarm, seen by the others;
* ``actuator``: the command is multiplied by ``gain`` and its norm capped at ``saturation``
  (:meth:`PlantBase.actuate`).

``count = n`` picks ``n`` distinct UAVs per batch member from the member's own fault stream
(drawn at the start, event by event), so a member's faults do not depend on its batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from uavswarm.plants import Edit, Plant

Array = np.ndarray

ACTIVE, FROZEN, OBSTACLE, REMOVED = 0, 1, 2, 3
STATUS_NAMES = ("active", "frozen", "obstacle", "removed")


@dataclass(frozen=True)
class FaultEvent:
    """One event: at ``t`` the UAVs ``hit (B, N)`` get ``status`` (``None`` for an actuator
    change) and/or the command ``gain`` and ``limit``."""

    t: float
    hit: Array
    status: int | None = None
    gain: float = 1.0
    limit: float = np.inf


@dataclass(frozen=True)
class FaultState:
    """Per-UAV ``status``, command ``gain`` and ``limit``, ``(B, N)`` each."""

    status: Array
    gain: Array
    limit: Array

    @property
    def present(self) -> Array:
        """UAVs that are physically there (everything but removed)."""
        return self.status != REMOVED

    @property
    def member(self) -> Array:
        """UAVs of the swarm (active or frozen; lost ones are not)."""
        return self.status <= FROZEN


def initial_fault_state(b: int, n: int) -> FaultState:
    return FaultState(np.zeros((b, n), dtype=np.int8), np.ones((b, n)), np.full((b, n), np.inf))


def _hit(ev: Any, b: int, n: int, rngs: Sequence[np.random.Generator]) -> Array:
    hit = np.zeros((b, n), dtype=bool)
    if ev.agents is not None:
        hit[:, list(ev.agents)] = True
    else:
        for k, r in enumerate(rngs):
            hit[k, r.choice(n, ev.count, replace=False)] = True
    return hit


def fault_events(faults: Any, b: int, n: int, rngs: Sequence[np.random.Generator]
                 ) -> tuple[FaultEvent, ...]:
    """The events of a ``[faults]`` table (:class:`uavswarm.config.tables.FaultsConfig`) for
    ``b`` members of ``n`` UAVs, in time order (stable: lose, freeze, actuator); ``rngs`` one
    fault stream per member, drawn from for ``count`` events in that order."""
    lost = REMOVED if faults.mode == "remove" else OBSTACLE
    evs = [FaultEvent(e.t, _hit(e, b, n, rngs), lost) for e in faults.lose]
    evs += [FaultEvent(e.t, _hit(e, b, n, rngs), FROZEN) for e in faults.freeze]
    evs += [FaultEvent(e.t, _hit(e, b, n, rngs), None, e.gain,
                       np.inf if e.saturation is None else e.saturation)
            for e in faults.actuator]
    return tuple(sorted(evs, key=lambda e: e.t))


def apply_event(state: FaultState, ev: FaultEvent) -> tuple[FaultState, Array]:
    """The state after ``ev`` and the ``(B, N)`` mask of UAVs that stopped at it (newly lost).
    A status only gets worse (a lost UAV stays lost)."""
    status = state.status
    stopped = np.zeros_like(ev.hit)
    if ev.status is not None:
        new = np.where(ev.hit, np.maximum(status, ev.status), status).astype(np.int8)
        stopped = ev.hit & (new >= OBSTACLE) & (status < OBSTACLE)
        status = new
    gain = np.where(ev.hit, state.gain * ev.gain, state.gain)
    limit = np.where(ev.hit, np.minimum(state.limit, ev.limit), state.limit)
    return FaultState(status, gain, limit), stopped


def stop_edit(plant: Plant, x: Array, stopped: Array) -> Array:
    """``x`` with the velocity state of the ``stopped (B, N)`` UAVs zeroed, through
    :meth:`Plant.apply_edit` (one edit per member; a plant without a velocity state is left as
    it is: its speed is commanded)."""
    if plant.velocity_cols is None:
        return x
    for k in np.flatnonzero(stopped.any(axis=-1)):
        agents = tuple(int(a) for a in np.flatnonzero(stopped[k]))
        members = np.zeros(x.shape[0], dtype=bool)
        members[k] = True
        dv = -plant.velocities(x[k:k + 1])[:, list(agents)]
        x = plant.apply_edit(x, Edit(dv=dv, members=members, agents=agents))
    return x


def command_gain(state: FaultState) -> Array:
    """Per-UAV gain on the command: the actuator gain for swarm members, 0 for frozen and lost
    UAVs."""
    return np.where(state.status == ACTIVE, state.gain, 0.0)


def present_min_distance(p: Array, present: Array, min_distance: Any) -> Array:
    """``min_{i<j} d_ij`` per member over the present UAVs only (``min_distance(p)`` where
    every UAV is present; a k-d tree per member with removed UAVs)."""
    out = np.array(min_distance(p), dtype=float)
    for k in np.flatnonzero(~present.all(axis=-1)):
        q = p[k][present[k]]
        if q.shape[0] < 2:
            out[k] = np.inf
        elif np.isfinite(q).all():
            out[k] = float(cKDTree(q).query(q, k=2)[0][:, 1].min())
    return out


__all__ = ["ACTIVE", "FROZEN", "OBSTACLE", "REMOVED", "STATUS_NAMES", "FaultEvent",
           "FaultState", "apply_event", "command_gain", "fault_events", "initial_fault_state",
           "present_min_distance", "stop_edit"]
