"""Sampled-data simulation engine.

A controller is sampled every control period ``T_c``; its command is held (zero-order hold)
while the plant (:class:`uavswarm.plants.Plant`) advances one period with its own inner steps
(the built-ins: ``n_sub`` classical RK4 substeps of ``T_c/n_sub``).  The batch
dimension ``B`` (seeds or parameter points) runs through every array; each member draws its
disturbances from its own seeded stream, so a member's result does not depend on the batch it
runs in.

Limited sensing and faults (optional): with a :class:`uavswarm.sensing.SensingModel` the
controller gets, besides the state, a :class:`~uavswarm.sensing.View` of its neighbours
(``step(ctrl_state, t, x, view)``); with fault events (:mod:`uavswarm.faults`) the engine
stops lost UAVs through the plant, scales and caps commands through :meth:`Plant.actuate`,
counts collisions over the UAVs still present and records ``uav_status`` (and, with a view,
``sensing_components``).

Events: the minimum pairwise distance is checked at every control sample and a violation of
``d_s`` is counted (collision).  A batch member whose state goes non-finite is marked failed
(``events["failed"]``, ``"failure_time"``, ``"failure_reason"``) and frozen at its last finite
state while the others run on (every pair backend keeps a member's NaN to that member); only
when every member has failed does the run stop with :class:`SimulationError`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uavswarm import faults as F
from uavswarm.plants import Edit, Plant
from uavswarm.sensing import SensingModel, observe, view_components

Array = np.ndarray


class SimulationError(RuntimeError):
    """The simulation cannot go on (non-finite state)."""


StepFn = Callable[..., tuple[Any, dict, dict[str, Array]]]
"""``step(ctrl_state, t, x_measured[, view]) -> (command, ctrl_state, signals)`` (``view`` only
when the run has a sensing model)."""


@dataclass(frozen=True)
class Gust:
    """An impulse at time ``t``: velocity change ``dv`` [m/s] (double-integrator states) and
    position kick ``dp`` [m] (every state), on ``agents`` (``None`` = all)."""

    t: float
    dv: tuple[float, ...] | None = None
    dp: tuple[float, ...] | None = None
    agents: tuple[int, ...] | None = None


@dataclass(frozen=True)
class Disturbance:
    """Seeded disturbances (theory.md §8).

    ``wind``: constant input disturbance, one value per disturbance channel of the plant
    (``plant.n_d``: acceleration [m/s²] on a double integrator, drift velocity [m/s] on a
    unicycle); ``input_noise_std``: standard deviation (scalar or per channel) of white noise of
    the same units, drawn once per control period and held; ``gusts``: impulses;
    ``position_noise_std`` [m]: sensor noise on the positions the controller sees.
    """

    wind: tuple[float, ...] | None = None
    input_noise_std: float | tuple[float, ...] = 0.0
    gusts: tuple[Gust, ...] = ()
    position_noise_std: float = 0.0

    @property
    def is_random(self) -> bool:
        """True if the run draws from its disturbance streams (input or position noise)."""
        return bool(np.any(np.asarray(self.input_noise_std, float) > 0)
                    or self.position_noise_std > 0)


class MemoryRecorder:
    """Keeps every recorded sample in memory (the default).  With ``capacity`` (the number of
    samples the run will record) each array is allocated once, ``(B, capacity, ...)``, and the
    samples are written into it (no copy at :meth:`close`); a sample whose keys, shapes or
    dtypes differ from the first falls back to keeping copies in lists."""

    def __init__(self, capacity: int | None = None) -> None:
        self.t: list[float] = []
        self.x: list[Array] = []
        self.sig: dict[str, list[Array]] = {}
        self.capacity = capacity
        self._pre: dict[str, Array] | None = None  # preallocated: "x" and every signal

    def append(self, t: float, x: Array, sig: dict[str, Array]) -> None:
        k = len(self.t)
        self.t.append(t)
        if self.capacity is not None and k < self.capacity:
            if self._pre is None and k == 0:
                self._pre = {key: np.empty((np.shape(v)[0], self.capacity, *np.shape(v)[1:]),
                                           dtype=np.asarray(v).dtype)
                             for key, v in {"x": x, **sig}.items() if np.ndim(v) >= 1}
            if self._pre is not None and self._fits(x, sig):
                for key, v in {"x": x, **sig}.items():
                    self._pre[key][:, k] = v
                return
        self._to_lists(k)
        self.x.append(np.array(x, copy=True))
        for key, val in sig.items():
            self.sig.setdefault(key, []).append(np.array(val, copy=True))

    def _fits(self, x: Array, sig: dict[str, Array]) -> bool:
        pre = self._pre
        if pre is None or set(pre) != {"x", *sig}:
            return False
        return all(np.shape(v) == pre[key].shape[:1] + pre[key].shape[2:]
                   and np.asarray(v).dtype == pre[key].dtype
                   for key, v in {"x": x, **sig}.items())

    def _to_lists(self, k: int) -> None:
        """Leave the preallocated mode, keeping the first ``k`` samples."""
        if self._pre is None:
            return
        pre, self._pre, self.capacity = self._pre, None, None
        self.x = [pre["x"][:, j] for j in range(k)]
        self.sig = {key: [v[:, j] for j in range(k)] for key, v in pre.items() if key != "x"}

    def close(self) -> tuple[Array, Array, dict[str, Array]]:
        """The record as ``(t (T,), x (B, T, ...), signals {name: (B, T, ...)})``."""
        if self._pre is not None:
            n = len(self.t)
            pre = {key: v if n == v.shape[1] else v[:, :n] for key, v in self._pre.items()}
            return (np.asarray(self.t), pre["x"],
                    {key: v for key, v in pre.items() if key != "x"})
        return (np.asarray(self.t), np.stack(self.x, axis=1),
                {k: np.stack(v, axis=1) for k, v in self.sig.items()})


class StreamRecorder:
    """Streams every recorded sample to a Zarr group on disk (``t``, ``x`` and one array per
    signal, layout ``(B, T, ...)``, appended every ``flush_every`` samples) and keeps only every
    ``keep_every``-th sample (and the last) in memory, for the summary metrics and plots.
    Memory is then O(B·N) per kept sample however long the run."""

    def __init__(self, path: str | os.PathLike, keep_every: int = 10, flush_every: int = 64
                 ) -> None:
        import zarr

        self.path = str(path)
        self.group = zarr.open_group(self.path, mode="w")
        self.keep_every = keep_every
        self.flush_every = flush_every
        self.kept = MemoryRecorder()
        self.buffer = MemoryRecorder()
        self.n = 0
        self.last: tuple[float, Array, dict[str, Array]] | None = None

    def append(self, t: float, x: Array, sig: dict[str, Array]) -> None:
        self.buffer.append(t, x, sig)
        if self.n % self.keep_every == 0:
            self.kept.append(t, x, sig)
            self.last = None
        else:
            self.last = (t, np.array(x, copy=True), {k: np.array(v, copy=True)
                                                     for k, v in sig.items()})
        self.n += 1
        if len(self.buffer.t) >= self.flush_every:
            self._flush()

    def _flush(self) -> None:
        import zarr

        if not self.buffer.t:
            return
        t, x, sig = self.buffer.close()
        for name, arr, axis in (("t", t, 0), ("x", x, 1), *((f"signal_{k}", v, 1)
                                                         for k, v in sig.items())):
            if name not in self.group:
                chunks = list(arr.shape)
                chunks[axis] = self.flush_every
                self.group.create_array(name, shape=tuple(0 if i == axis else s for i, s in
                                                          enumerate(arr.shape)),
                                        chunks=tuple(chunks), dtype=arr.dtype)
            target = self.group[name]
            assert isinstance(target, zarr.Array)  # the recorder writes only arrays
            target.append(arr, axis=axis)
        self.buffer = MemoryRecorder()

    def close(self) -> tuple[Array, Array, dict[str, Array]]:
        self._flush()
        if self.last is not None:
            self.kept.append(*self.last)
        return self.kept.close()


@dataclass
class SimResult:
    """Recorded samples; arrays are ``(B, T, ...)`` with ``T`` recorded control samples.
    Commands are among the controller's ``signals`` (``a_cmd``, ``v_cmd``, ``omega_cmd``)."""

    t: Array
    x: Array
    signals: dict[str, Array]
    min_distance: Array  # (B, n_samples) at every control sample
    t_samples: Array  # times of min_distance
    events: dict[str, Any] = field(default_factory=dict)
    stream: str | None = None  # Zarr group holding the full-resolution record, if streamed


def gust_edit(g: Gust) -> Edit:
    """The state edit of an impulse (applied by the plant: ``dv`` only where it has a velocity
    state)."""
    return Edit(dp=None if g.dp is None else np.asarray(g.dp, dtype=float),
                dv=None if g.dv is None else np.asarray(g.dv, dtype=float), agents=g.agents)


@dataclass
class Safety:
    """What a run tracks at every control sample: the smallest pair distance ``(B, T)``, the
    samples below ``d_s`` and the first such time per member, and the members whose state went
    non-finite (frozen from then on) with the time and the reason."""

    dmin: Array
    viol: Array
    first_viol: Array
    failed: Array
    failure_time: Array
    failure_reason: list[str]

    @classmethod
    def empty(cls, b: int, n_samples: int) -> Safety:
        return cls(np.empty((b, n_samples)), np.zeros(b, dtype=int), np.full(b, np.nan),
                   np.zeros(b, dtype=bool), np.full(b, np.nan), [""] * b)

    def sample(self, k: int, t: float, dm: Array, d_s: float) -> None:
        """Record the sample ``k``'s smallest distances ``dm (B,)``."""
        self.dmin[:, k] = dm
        bad = dm < d_s
        self.viol += bad
        self.first_viol = np.where(bad & np.isnan(self.first_viol), t, self.first_viol)

    def freeze_failed(self, x: Array, x_next: Array, t_next: float) -> Array:
        """``x_next`` with every failed member kept at its last finite state ``x``; raises
        :class:`SimulationError` when every member has failed."""
        if not np.isfinite(x_next).all():  # rare: find the members that just failed
            finite = np.isfinite(x_next).all(axis=-1)  # (B, N)
            newly = ~finite.all(axis=-1) & ~self.failed
            for bb in np.flatnonzero(newly):
                uavs = np.flatnonzero(~finite[bb])
                self.failure_time[bb] = t_next
                self.failure_reason[bb] = (f"non-finite state at t = {t_next:.3f} s (UAV(s) "
                                           f"{uavs[:5].tolist()}): the closed loop diverged")
            self.failed |= newly
        if self.failed.any():
            if self.failed.all():
                first = int(np.nanargmin(self.failure_time))
                raise SimulationError(
                    f"every batch member diverged (first, member {first}: "
                    f"{self.failure_reason[first]}); lower the gains or Tc, or raise n_sub")
            x_next[self.failed] = x[self.failed]
        return x_next

    def events(self) -> dict[str, Any]:
        return {"violation_samples": self.viol, "first_violation_time": self.first_viol,
                "failed": self.failed, "failure_time": self.failure_time,
                "failure_reason": self.failure_reason}


@dataclass
class Inputs:
    """The disturbance of a run in the plant's channels: the constant part ``(B, N, n_d)``,
    the input-noise standard deviations ``(n_d,)``, the position noise and the streams."""

    d_const: Array
    noise_std: Array
    position_noise_std: float
    rngs: Sequence[np.random.Generator]

    @classmethod
    def of(cls, plant: Plant, disturbance: Disturbance, b: int, n: int,
           rngs: Sequence[np.random.Generator]) -> Inputs:
        n_d = plant.n_d
        wind = np.zeros(n_d) if disturbance.wind is None else np.asarray(disturbance.wind,
                                                                          float)
        noise_std = np.broadcast_to(np.asarray(disturbance.input_noise_std, float), (n_d,))
        return cls(np.ascontiguousarray(np.broadcast_to(wind, (b, n, n_d))), noise_std,
                   disturbance.position_noise_std, rngs)

    def measured(self, plant: Plant, x: Array) -> Array:
        """The state the controllers read: ``x`` with seeded position noise, if any."""
        if self.position_noise_std <= 0:
            return x
        n = x.shape[1]
        noise = np.stack([r.standard_normal((n, plant.dim)) for r in self.rngs])
        x_meas = x.copy()
        x_meas[..., plant.position_cols] += self.position_noise_std * noise
        return x_meas

    def drawn(self, fstate: F.FaultState | None) -> Array:
        """This period's disturbance ``d``: constant + seeded input noise, none on a stopped
        UAV."""
        d = self.d_const
        if np.any(self.noise_std > 0):
            n, n_d = d.shape[1:]
            noise = np.stack([r.standard_normal((n, n_d)) for r in self.rngs])
            d = d + self.noise_std * noise
        if fstate is not None and (fstate.status >= F.OBSTACLE).any():
            d = np.where((fstate.status >= F.OBSTACLE)[..., None], 0.0, d)  # stopped: no drift
        return d


def sensed_step(step: StepFn, plant: Plant, ctrl_state: dict, t: float, x_meas: Array,
                sensing: SensingModel, buffer: Any, fstate: F.FaultState | None,
                sensing_rngs: Sequence[np.random.Generator]) -> tuple[Any, dict, dict, Any]:
    """One controller call through the sensing model: the view of the measured state, the
    step, and the recorded sizes of the sensing graph's components."""
    b, n, _ = x_meas.shape
    vel = (plant.velocities(x_meas) if plant.velocity_cols is not None
           else np.zeros((b, n, plant.dim)))
    view, buffer = observe(sensing, buffer, plant.positions(x_meas), vel,
                           None if fstate is None else fstate.present, sensing_rngs)
    u, ctrl_state, sig = step(ctrl_state, t, x_meas, view)
    sig = {**sig, "sensing_components": view_components(
        view.seen, None if fstate is None else fstate.member)}
    return u, ctrl_state, sig, buffer


def simulate(plant: Plant, step: StepFn, ctrl_state: dict, x0: Array, *, Tc: float,
             n_steps: int, rngs: Sequence[np.random.Generator], disturbance: Disturbance,
             min_distance: Callable[[Array], Array], d_s: float, record_every: int = 1,
             pre_sample: Callable[[int, float, Array, dict], tuple[Array, dict]] | None = None,
             progress: Callable[[int], None] | None = None,
             recorder: MemoryRecorder | StreamRecorder | None = None,
             sensing: SensingModel | None = None,
             sensing_rngs: Sequence[np.random.Generator] = (),
             faults: Sequence[F.FaultEvent] | None = None) -> SimResult:
    """Run ``n_steps`` control periods from ``x0`` (``(B, N, n_x)``) and record every
    ``record_every``-th sample plus the last one (into ``recorder``; default: in memory).

    ``rngs``: one disturbance stream per batch member, drawn from only if
    ``disturbance.is_random`` (may be empty otherwise).  ``pre_sample(k, t, x, ctrl_state) ->
    (x, ctrl_state)`` runs before each sample (stage switches and hand-offs).  A member whose
    state goes non-finite is frozen and reported in ``events``; raises
    :class:`SimulationError` when every member has.

    ``sensing``: the sensing model (``None``: the controller sees the exact state);
    ``sensing_rngs`` one sensing stream per member (drawn from if the model is random);
    ``faults``: fault events in time order (``None``: no faults, nothing recorded for them).
    """
    b, n, _ = x0.shape
    if disturbance.is_random and len(rngs) != b:
        raise ValueError(f"the disturbance has noise, so simulate needs one random stream per "
                         f"batch member: got {len(rngs)} for {b}")
    x = np.array(x0, dtype=float)
    inputs = Inputs.of(plant, disturbance, b, n, rngs)
    gusts = sorted(disturbance.gusts, key=lambda g: g.t)
    gi = fi = 0
    n_records = len(range(0, n_steps + 1, record_every)) + (n_steps % record_every != 0)
    recorder = MemoryRecorder(n_records) if recorder is None else recorder
    safety = Safety.empty(b, n_steps + 1)
    fstate = None if faults is None else F.initial_fault_state(b, n)
    events = list(faults or ())
    buffer = None
    for k in range(n_steps + 1):
        t = k * Tc
        while gi < len(gusts) and gusts[gi].t <= t + 1e-12:
            x = plant.apply_edit(x, gust_edit(gusts[gi]))
            gi += 1
        if pre_sample is not None:
            x, ctrl_state = pre_sample(k, t, x, ctrl_state)
        while fstate is not None and fi < len(events) and events[fi].t <= t + 1e-12:
            fstate, stopped = F.apply_event(fstate, events[fi])
            x = F.stop_edit(plant, x, stopped)
            fi += 1
        x_meas = inputs.measured(plant, x)
        if sensing is None:
            u, ctrl_state, sig = step(ctrl_state, t, x_meas)
        else:
            u, ctrl_state, sig, buffer = sensed_step(step, plant, ctrl_state, t, x_meas,
                                                     sensing, buffer, fstate, sensing_rngs)
        if fstate is None:
            dm = min_distance(plant.positions(x))
        else:
            u = plant.actuate(u, F.command_gain(fstate), fstate.limit)
            sig = {**sig, "uav_status": fstate.status.copy()}
            dm = F.present_min_distance(plant.positions(x), fstate.present, min_distance)
        safety.sample(k, t, dm, d_s)
        if k % record_every == 0 or k == n_steps:
            recorder.append(t, x, {**sig, **plant.record_extras(x, u)} if plant.extras else sig)
        if progress is not None:
            progress(k)
        if k == n_steps:
            break
        x = safety.freeze_failed(x, plant.advance(x, u, inputs.drawn(fstate), Tc), t + Tc)
    rec_t, rec_x, rec_sig = recorder.close()
    return SimResult(t=rec_t, x=rec_x, signals=rec_sig, min_distance=safety.dmin,
                     t_samples=np.arange(n_steps + 1) * Tc, events=safety.events(),
                     stream=recorder.path if isinstance(recorder, StreamRecorder) else None)
