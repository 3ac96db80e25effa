"""Proposition 1 (theory.md §3, Eqs. 7-16): do outer-ring UAVs oscillate more?

Two experiments on the second-order APF swarm of Eq. (6) (double integrators, unit mass,
``a = F_att + Σ_j F_rep,ij - c ṗ``), each for a named coefficient schedule:

(a) :func:`linear_analysis` -- settle the swarm (minimum of the swarm potential ``U``), linearise
    (Eqs. 13-14), and report the modes, the damping ratios, the number of unstable modes, each
    UAV's share of the least-damped modes against its radius from ``p_O`` (Spearman ``ρ``), the
    per-UAV stiffness blocks ``K_i`` Proposition 1 argues from, and the linear amplitude
    predictions of :func:`uavswarm.stability.linear_amplitudes`.
(b) :func:`kick_experiment` -- settle, give every UAV a small seeded random velocity (or
    position) kick, simulate with the engine (sampled data, ZOH, RK4), and measure each UAV's
    amplitude against its radius: per-seed Spearman ``ρ`` and the outer/inner amplitude ratio
    (outer = top third by radius, inner = bottom third).

The rigid rotation about ``p_O`` is an exact symmetry of ``U`` (a zero mode, not an oscillation):
the linear analysis removes it exactly and the simulation measures displacements after undoing
the best-fit rotation about ``p_O`` at each sample.  Without that, any kick that carries angular
momentum leaves a permanent rotation whose displacement grows with radius -- a trivial "outer
UAVs move more".  Method choices here are *ours*.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
from scipy.linalg import expm
from scipy.stats import spearmanr

from uavswarm import stability as st
from uavswarm.config import Scenario
from uavswarm.control.apf import ApfController
from uavswarm.fields import PiecewiseAffine, make_schedule, pair_geometry
from uavswarm.pairs import PairField
from uavswarm.plants import DoubleIntegrator, Plant
from uavswarm.sim.engine import Disturbance, SimResult, simulate
from uavswarm.sim.mission import spaced_uniform

Array = np.ndarray

#: Paper-scenario defaults for the APF swarm (theory.md §14; damping ``c`` of Eq. 6 is ours:
#: ApfConfig default).
PAPER_PARAMS: dict[str, Any] = {
    "n_agents": 20, "k_a": 0.01, "eta0": 1.0, "d_s": 0.3, "d0": 14.3, "damping": 0.5,
    "m": 1.0, "p_o": (0.0, 0.0), "rule": "A", "n_segments": 7, "table": None,
    "init_side": 20.0, "min_spacing": 1.0,
}


def _params(cfg_or_params: Scenario | dict | None, schedule_name: str | None
            ) -> tuple[dict[str, Any], PiecewiseAffine]:
    """Merged parameters and the schedule from a Scenario, a dict of overrides, or None."""
    prm = dict(PAPER_PARAMS)
    if isinstance(cfg_or_params, Scenario):
        cfg = cfg_or_params
        if cfg.dim != 2:
            raise ValueError("Proposition 1 analysis is 2-D only")
        f = cfg.field
        prm.update(n_agents=cfg.n_agents, k_a=f.k_a, eta0=f.eta0, d_s=f.d_s, d0=f.d0,
                   damping=cfg.apf.damping, p_o=tuple(f.p_o), rule=f.rule,
                   n_segments=f.n_segments, table=f.table, schedule=f.schedule)
    elif cfg_or_params is not None:
        unknown = set(cfg_or_params) - set(PAPER_PARAMS) - {"schedule"}
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; allowed: "
                             f"{sorted(PAPER_PARAMS)}")
        prm.update(cfg_or_params)
    name = schedule_name or prm.get("schedule") or "fixed"
    prm["schedule"] = name
    sch = make_schedule(name, eta0=prm["eta0"], d_s=prm["d_s"], d0=prm["d0"],
                        n=prm["n_segments"], rule=prm["rule"], table=prm["table"])
    return prm, sch


def _spearman(x: Array, y: Array) -> tuple[float, float]:
    if np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan"), float("nan")
    res = spearmanr(x, y)
    return float(res.statistic), float(res.pvalue)


def outer_inner_ratio(radius: Array, amplitude: Array) -> float:
    """Mean amplitude of the outer third (largest radii) over that of the inner third."""
    order = np.argsort(radius, kind="stable")
    k = max(1, radius.size // 3)
    inner = float(np.mean(amplitude[order[:k]]))
    outer = float(np.mean(amplitude[order[-k:]]))
    return outer / inner if inner > 0 else float("inf")


def settle(prm: dict[str, Any], sch: PiecewiseAffine, rng: np.random.Generator
           ) -> st.Equilibrium:
    """Seeded start (uniform in an ``init_side`` square about ``p_O``, ``min_spacing`` apart),
    then :func:`uavswarm.stability.settle_equilibrium`."""
    p_o = np.asarray(prm["p_o"], dtype=float)
    p0 = spaced_uniform(rng, prm["n_agents"], p_o, prm["init_side"], prm["min_spacing"])
    return st.settle_equilibrium(p0, p_o, prm["k_a"], sch)


# --------------------------------------------------------------------------------------------
# (a) linear analysis
# --------------------------------------------------------------------------------------------
def linear_analysis(cfg_or_params: Scenario | dict | None = None,
                    schedule_name: str | None = None, *, seed: int = 0, n_modes: int = 6,
                    equilibrium: st.Equilibrium | None = None) -> dict[str, Any]:
    """Linearised second-order APF swarm about a settled equilibrium (Eqs. 13-14).

    ``cfg_or_params``: a :class:`~uavswarm.config.Scenario` (its field, ``n_agents`` and
    ``apf.damping``), a dict overriding :data:`PAPER_PARAMS`, or ``None`` (paper values);
    ``schedule_name`` overrides the schedule.  ``seed`` draws the start the swarm settles from;
    ``n_modes`` eigenvalues (conjugates count twice) make up "the least-damped modes".

    Returns a dict with: ``eigenvalues``, ``wn``, ``zeta`` of the full ``A`` (rotation pair
    included); ``n_unstable`` (``Re λ > 1e-9``); ``n_underdamped``; the rotation-free
    ``least_damped`` eigenvalues (smallest ``ζ``: for proportional damping the *stiffest* modes)
    and ``slowest`` (smallest decay rate: the *softest* modes); per UAV ``radius``,
    ``participation`` (in ``least_damped``), ``participation_slowest``, the own-block stiffness
    ``K_i`` along (``k_radial``) and across (``k_transverse``) the radius, the linear amplitude
    predictions ``amp_quasi_static`` and ``amp_kick``; Spearman ``(ρ, p)`` of each against the
    radius; ``n_indefinite_blocks`` (UAVs whose own ``K_i`` has a negative eigenvalue); the
    equilibrium's residual, Hessian check and edge clearance."""
    prm, sch = _params(cfg_or_params, schedule_name)
    p_o = np.asarray(prm["p_o"], dtype=float)
    k_a, c, m = prm["k_a"], prm["damping"], prm["m"]
    eq = equilibrium if equilibrium is not None else settle(prm, sch, np.random.default_rng(seed))
    p = eq.p
    a = st.linearize(p, p_o, k_a, sch, c, m)
    full = st.modes(a)
    red = st.modes_without_rotation(p, p_o, k_a, sch, c, m)
    radius = np.linalg.norm(p - p_o, axis=-1)
    idx = st.least_damped(red, n_modes, by="zeta")
    idx_slow = st.least_damped(red, n_modes, by="decay")
    part = st.participation(red.eigvecs, idx)
    part_slow = st.participation(red.eigvecs, idx_slow)
    kr, kt = st.radial_transverse_blocks(p, p_o, k_a, sch)
    kb = st.block_stiffness(p, p_o, k_a, sch)
    n_indef = int(np.sum(np.linalg.eigvalsh(kb)[:, 0] < 0))
    out: dict[str, Any] = {
        "schedule": prm["schedule"], "params": {k: v for k, v in prm.items() if k != "table"},
        "seed": seed, "n_modes": n_modes,
        "equilibrium": {"residual": eq.residual, "is_minimum": eq.is_minimum,
                        "n_negative": eq.n_negative, "min_stiffness": eq.min_stiffness,
                        "edge_clearance": eq.edge_clearance, "potential": eq.potential,
                        "min_pair_distance": float(np.min(pair_geometry(p)[1]))},
        "positions": p,
        "eigenvalues": full.eigenvalues, "wn": full.wn, "zeta": full.zeta,
        "n_unstable": int(np.sum(full.eigenvalues.real > 1e-9)),
        "n_underdamped": int(np.sum(np.abs(red.eigenvalues.imag) > 1e-12)),
        "least_damped": red.eigenvalues[idx], "least_damped_zeta": red.zeta[idx],
        "least_damped_wn": red.wn[idx],
        "slowest": red.eigenvalues[idx_slow],
        "radius": radius, "participation": part, "participation_slowest": part_slow,
        "k_radial": kr, "k_transverse": kt, "n_indefinite_blocks": n_indef,
    }
    out["spearman_participation"] = _spearman(radius, part)
    out["spearman_participation_slowest"] = _spearman(radius, part_slow)
    out["spearman_k_radial"] = _spearman(radius, kr)
    out["spearman_k_transverse"] = _spearman(radius, kt)
    if eq.is_minimum:
        amps = st.linear_amplitudes(p, p_o, k_a, sch, c, m)
        out["amp_quasi_static"], out["amp_kick"] = amps["quasi_static"], amps["kick"]
        out["spearman_amp_quasi_static"] = _spearman(radius, amps["quasi_static"])
        out["spearman_amp_kick"] = _spearman(radius, amps["kick"])
        out["ratio_amp_kick"] = outer_inner_ratio(radius, amps["kick"])
    # independent check: the eigenvalues formed from K alone (proportional damping)
    out["eig_quadratic_mismatch"] = st.eigenvalue_mismatch(
        full.eigenvalues, st.quadratic_eigenvalues(st.stiffness_matrix(p, p_o, k_a, sch), c, m))
    return out


# --------------------------------------------------------------------------------------------
# (b) settle, kick, measure
# --------------------------------------------------------------------------------------------
def derotate(p: Array, p_ref: Array, p_o: Array) -> Array:
    """Undo, per sample, the best-fit rotation about ``p_O`` taking ``p_ref`` to ``p``
    (``p``: ``(..., N, 2)``): the 2-D Procrustes angle ``θ = atan2(Σ r*×r, Σ r*·r)``."""
    r = p - p_o
    r0 = p_ref - p_o
    cross = np.sum(r0[..., 0] * r[..., 1] - r0[..., 1] * r[..., 0], axis=-1)
    dot = np.sum(r0[..., 0] * r[..., 0] + r0[..., 1] * r[..., 1], axis=-1)
    th = -np.arctan2(cross, dot)
    cs, sn = np.cos(th)[..., None], np.sin(th)[..., None]
    rx = cs * r[..., 0] - sn * r[..., 1]
    ry = sn * r[..., 0] + cs * r[..., 1]
    return np.stack([rx, ry], axis=-1) + p_o


def amplitudes(traj: Array, p_star: Array) -> dict[str, Array]:
    """Per-UAV amplitudes of a displacement record ``traj - p_star`` (``(T, N, 2)``):
    ``rms`` (RMS of ``|δp_i|``), ``peak`` (max ``|δp_i|``), ``ptp`` (norm of the per-axis
    peak-to-peak), ``osc`` (RMS about the window mean) and ``final`` (``|δp_i|`` at the
    window's end: a swarm that has moved to another equilibrium keeps it)."""
    dp = traj - p_star
    mag = np.linalg.norm(dp, axis=-1)
    return {"rms": np.sqrt(np.mean(mag**2, axis=0)), "peak": np.max(mag, axis=0),
            "ptp": np.linalg.norm(np.ptp(dp, axis=0), axis=-1),
            "osc": np.sqrt(np.mean(np.sum((dp - dp.mean(axis=0)) ** 2, axis=-1), axis=0)),
            "final": mag[-1]}


MEASURES = ("rms", "peak", "ptp", "osc", "final")
"""The amplitude measures of :func:`amplitudes`."""


def kick_experiment(schedule_name: str, seeds: list[int] | range, *,
                    params: dict | None = None, kick: str = "velocity", kick_std: float = 0.02,
                    duration: float = 60.0, Tc: float = 0.05, n_sub: int = 4,
                    window: tuple[float, float] | None = None, linear_check: bool = True,
                    equilibrium_seed: int | None = None) -> dict[str, Any]:
    """Settle, kick, measure each UAV's amplitude against its radius (theory.md §3).

    Per seed: the start (uniform in ``init_side`` about ``p_O``) is settled to a minimum of
    ``U`` (:func:`settle`, its own equilibrium per seed); every UAV gets an i.i.d. normal kick of
    standard deviation ``kick_std`` per axis -- a velocity change [m/s] (``kick="velocity"``, a
    gust) or a position offset [m] (``"position"``); the batch is simulated with the engine
    (:class:`~uavswarm.models.DoubleIntegrator` + :class:`~uavswarm.control.apf.ApfController`,
    ``Tc``, ``n_sub``); positions are de-rotated about ``p_O`` (:func:`derotate`) and
    :func:`amplitudes` taken over ``window`` (default the whole run).  With ``linear_check``,
    the linear model (``expm(A Tc)`` steps) predicts the same RMS amplitudes.
    ``equilibrium_seed``: settle once (from that seed's start) and kick the same equilibrium with
    every seed; then ``pooled`` also holds ``ρ`` of the seed-RMS amplitude against the radius.
    ``expected`` is the linear, kick-averaged RMS amplitude over the window
    (:func:`uavswarm.stability.expected_kick_amplitude`): what the seeds estimate, without their
    sampling noise.

    Returns per-seed arrays (``radius``, ``amp`` for each amplitude measure), per-seed
    Spearman ``ρ`` and outer/inner ratios per measure, their summaries (median ``ρ``, fraction
    of seeds with ``ρ > 0``, geometric-mean ratio), the linear-vs-simulation RMS error, the
    minimum pair distance reached and the equilibrium checks.
    """
    prm, sch = _params(params, schedule_name)
    if kick not in ("velocity", "position"):
        raise ValueError(f"kick must be 'velocity' or 'position', not {kick!r}")
    seeds = list(seeds)
    p_o = np.asarray(prm["p_o"], dtype=float)
    k_a, c, m = prm["k_a"], prm["damping"], prm["m"]
    if m != 1.0:
        raise ValueError("the engine's APF controller assumes unit mass")
    n = prm["n_agents"]
    eqs, shared, p_star, x0 = kicked_starts(prm, sch, seeds, kick, kick_std, equilibrium_seed)
    n_steps = round(duration / Tc)
    res = _simulate_kicks(prm, sch, x0, seeds, Tc=Tc, n_sub=n_sub, n_steps=n_steps)
    t = res.t
    lo, hi = window if window is not None else (0.0, duration)
    sel = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    out = _kick_record(prm, seeds, kick, kick_std, duration, (lo, hi), Tc, n_sub,
                       equilibrium_seed, eqs, res)
    expd = np.full(n, np.nan)
    for b in range(len(seeds)):
        traj = derotate(res.x[b, :, :, :2], p_star[b], p_o)[sel]
        amp = amplitudes(traj, p_star[b])
        radius = np.linalg.norm(p_star[b] - p_o, axis=-1)
        out["radius"].append(radius)
        for k in MEASURES:
            out["amp"][k].append(amp[k])
            out["rho"][k].append(_spearman(radius, amp[k])[0])
            out["ratio"][k].append(outer_inner_ratio(radius, amp[k]))
        if eqs[b].is_minimum and (shared is None or b == 0):  # a shared one: computed once
            expd = st.expected_kick_amplitude(p_star[b], p_o, k_a, sch, c, t[sel], kick, m)
        elif not eqs[b].is_minimum:
            expd = np.full(n, np.nan)
        out["expected"].append(expd)
        out["rho_expected"].append(_spearman(radius, expd)[0])
        out["ratio_expected"].append(outer_inner_ratio(radius, expd))
        if linear_check:
            a = st.linearize(p_star[b], p_o, k_a, sch, c, m)
            lin_amp = linear_kick_rms(a, x0[b], p_star[b], p_o, t, sel, Tc, n_steps)
            out["linear_rms"].append(lin_amp)
            out["linear_rel_err"].append(float(np.max(np.abs(lin_amp - amp["rms"]))
                                               / np.max(amp["rms"])))
    _summarise_kicks(out, shared is not None)
    return out


def kicked_starts(prm: dict[str, Any], sch: PiecewiseAffine, seeds: list[int], kick: str,
                  kick_std: float, equilibrium_seed: int | None
                  ) -> tuple[list[st.Equilibrium], st.Equilibrium | None, Array, Array]:
    """The kicked starts of :func:`kick_experiment`: per seed ``s`` the equilibrium (settled
    from the start drawn with the first child of ``SeedSequence(s)``, or the one ``shared``
    equilibrium of ``equilibrium_seed``) and an i.i.d. normal kick ``kick_std · N(0, 1)`` per
    UAV and axis (second child) added to the velocity or the position.  Returns the equilibria,
    the shared one (or ``None``), ``p* (B, N, 2)`` and ``x0 = [p* (+ kick), 0 (+ kick)]``."""
    n = prm["n_agents"]
    eqs, kicks = [], []
    shared = None
    if equilibrium_seed is not None:
        shared = settle(prm, sch, np.random.default_rng(
            np.random.SeedSequence(equilibrium_seed).spawn(2)[0]))
    for s in seeds:
        init_ss, kick_ss = np.random.SeedSequence(s).spawn(2)
        eqs.append(shared if shared is not None else settle(prm, sch,
                                                            np.random.default_rng(init_ss)))
        kicks.append(kick_std * np.random.default_rng(kick_ss).standard_normal((n, 2)))
    p_star = np.stack([e.p for e in eqs])
    kk = np.stack(kicks)
    x0 = np.concatenate([p_star, np.zeros_like(p_star)], axis=-1)
    if kick == "velocity":
        x0[..., 2:] += kk
    else:
        x0[..., :2] += kk
    return eqs, shared, p_star, x0


def _simulate_kicks(prm: dict[str, Any], sch: PiecewiseAffine, x0: Array, seeds: list[int], *,
                    Tc: float, n_sub: int, n_steps: int) -> SimResult:
    """The kicked batch on the engine: double integrators under the APF controller of Eq. (6)
    (all pairs), sampled every ``Tc`` with ``n_sub`` RK4 substeps, no disturbance."""
    p_o = np.asarray(prm["p_o"], dtype=float)
    field = PairField(sch, backend="allpairs")
    ctrl = ApfController(field, p_o, prm["k_a"], prm["damping"])
    # a DoubleIntegrator is a Plant; cast until the protocol's attributes are read-only members
    plant = cast(Plant, DoubleIntegrator(2, n_sub=n_sub))
    return simulate(plant, lambda cs, t, x: ctrl.step(cs, t, x[..., :2], x[..., 2:]), {}, x0,
                    Tc=Tc, n_steps=n_steps,
                    rngs=[np.random.default_rng(s) for s in seeds], disturbance=Disturbance(),
                    min_distance=field.min_distance, d_s=prm["d_s"])


def linear_kick_rms(a: Array, x0: Array, p_star: Array, p_o: Array, t: Array, sel: Array,
                    Tc: float, n_steps: int) -> Array:
    """Per-UAV RMS amplitude (over the samples ``sel`` of ``t``) of the linear model
    ``z_{k+1} = expm(A Tc) z_k`` from the same kicked start ``x0 (N, 4)`` about ``p* (N, 2)``,
    ``z = [δp, v]``, de-rotated as the simulation is."""
    n = p_star.shape[0]
    phi = expm(a * Tc)
    xs = np.empty((n_steps + 1, a.shape[0]))
    z = np.concatenate([(x0[:, :2] - p_star).ravel(), x0[:, 2:].ravel()])
    for i in range(n_steps + 1):
        xs[i] = z
        z = phi @ z
    rec = np.round(t / Tc).astype(int)
    lin_p = p_star + xs[rec, : 2 * n].reshape(-1, n, 2)
    return amplitudes(derotate(lin_p, p_star, p_o)[sel], p_star)["rms"]


def _kick_record(prm: dict[str, Any], seeds: list[int], kick: str, kick_std: float,
                 duration: float, window: tuple[float, float], Tc: float, n_sub: int,
                 equilibrium_seed: int | None, eqs: list[st.Equilibrium], res: SimResult
                 ) -> dict[str, Any]:
    """The result dict of :func:`kick_experiment` before the per-seed lists are filled: the
    settings, the equilibrium checks and the run's minimum distance and safety violations."""
    return {"schedule": prm["schedule"], "seeds": seeds, "kick": kick,
            "kick_std": kick_std, "duration": duration, "window": window,
            "Tc": Tc, "n_sub": n_sub,
            "params": {k: v for k, v in prm.items() if k != "table"},
            "radius": [], "amp": {k: [] for k in MEASURES},
            "rho": {k: [] for k in MEASURES}, "ratio": {k: [] for k in MEASURES},
            "linear_rms": [], "linear_rel_err": [], "expected": [],
            "rho_expected": [], "ratio_expected": [],
            "equilibrium_seed": equilibrium_seed,
            "equilibrium_residual": [e.residual for e in eqs],
            "equilibrium_is_minimum": [e.is_minimum for e in eqs],
            "edge_clearance": [e.edge_clearance for e in eqs],
            "min_distance": float(np.min(res.min_distance)),
            "safety_violations": int(np.sum(res.events["violation_samples"]))}


def _summarise_kicks(out: dict[str, Any], shared: bool) -> None:
    """Add to a filled :func:`kick_experiment` result the pooled ``ρ`` per measure (all seeds'
    UAVs together; with a ``shared`` equilibrium also ``ρ`` and the outer/inner ratio of the
    seed-RMS amplitude) and the ``summary`` (median and mean ``ρ``, fraction of seeds with
    ``ρ > 0``, geometric-mean ratio, fraction of ratios above 1; the linear expectation's)."""
    amp_all = {k: np.stack(out["amp"][k]) for k in MEASURES}
    rad_all = np.stack(out["radius"])
    out["pooled"] = {k: _spearman(rad_all.ravel(), amp_all[k].ravel())[0] for k in MEASURES}
    if shared:
        out["pooled_seed_rms"] = {
            k: _spearman(rad_all[0], np.sqrt(np.mean(amp_all[k] ** 2, axis=0)))[0]
            for k in MEASURES}
        out["ratio_seed_rms"] = {
            k: outer_inner_ratio(rad_all[0], np.sqrt(np.mean(amp_all[k] ** 2, axis=0)))
            for k in MEASURES}
    out["summary"] = {
        k: {"median_rho": float(np.nanmedian(out["rho"][k])),
            "mean_rho": float(np.nanmean(out["rho"][k])),
            "frac_rho_positive": float(np.mean(np.asarray(out["rho"][k]) > 0)),
            "geo_mean_ratio": float(np.exp(np.mean(np.log(out["ratio"][k])))),
            "frac_ratio_above_1": float(np.mean(np.asarray(out["ratio"][k]) > 1))}
        for k in MEASURES}
    out["summary"]["expected"] = {
        "median_rho": float(np.nanmedian(out["rho_expected"])),
        "geo_mean_ratio": float(np.exp(np.nanmean(np.log(out["ratio_expected"]))))}
