"""Claim 2 (paper, Proposition 1): with a fixed repulsion gain the outer UAVs of the settled
swarm oscillate more than the inner ones.

* :func:`prop1_linear` -- (a) linear modes about a settled equilibrium, checked two
  independent ways: the analytic Jacobian against finite differences, the eigenvalues of the
  state matrix against those formed from the stiffness matrix alone, and the linear
  prediction of a kick's response against the non-linear simulation (:func:`kick_linear_check`);
* :func:`prop1_kick` -- (b) settle, kick, measure outer/inner amplitude ratios, paired by seed;
* :func:`regime_map` -- damping × kick size, on the same Dask cluster.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavswarm.fields import make_schedule
from uavswarm.stats import mean_ci, paired
from uavswarm.studies.results.common import Profile
from uavswarm.studies.results.verdicts import grade_claim2_cell


def prop1_linear(schedule: str, seed: int = 0, n_agents: int | None = None) -> dict[str, Any]:
    """(a) linear modes about a settled equilibrium and the checks of the linearisation."""
    from uavswarm import stability as st
    from uavswarm.studies.prop1 import PAPER_PARAMS, linear_analysis

    prm = None if n_agents is None else {"n_agents": n_agents}
    la = linear_analysis(prm, schedule, seed=seed, n_modes=6)
    p = la["positions"]
    pr = {**PAPER_PARAMS, **(prm or {})}
    sch = make_schedule(schedule, eta0=pr["eta0"], d_s=pr["d_s"], d0=pr["d0"],
                        n=pr["n_segments"], rule=pr["rule"])
    k = st.stiffness_matrix(p, np.asarray(pr["p_o"]), pr["k_a"], sch)
    jfd = st.jacobian_fd(p, np.asarray(pr["p_o"]), pr["k_a"], sch)
    ev = la["eigenvalues"]
    return {
        "schedule": schedule, "seed": seed, "n_agents": int(p.shape[0]),
        "k_a": pr["k_a"], "damping": pr["damping"], "m": pr["m"],
        "radius": la["radius"], "participation": la["participation"],
        "participation_slowest": la["participation_slowest"],
        "eigenvalues": ev, "least_damped": la["least_damped"],
        "n_unstable": la["n_unstable"], "n_underdamped": la["n_underdamped"],
        "max_real": float(np.max(ev.real)),
        "min_zeta": float(np.min(la["least_damped_zeta"])),
        "max_wn": float(np.max(la["wn"])),
        "slowest_decay": float(np.min(-np.asarray(la["slowest"]).real)),
        "spearman_participation": la["spearman_participation"][0],
        "spearman_participation_slowest": la["spearman_participation_slowest"][0],
        "n_indefinite_blocks": la["n_indefinite_blocks"],
        "is_minimum": bool(la["equilibrium"]["is_minimum"]),
        "jacobian_fd_rel_err": float(np.max(np.abs(-k - jfd)) / np.max(np.abs(k))),
        "eig_quadratic_mismatch": la["eig_quadratic_mismatch"],
        "edge_clearance": la["equilibrium"]["edge_clearance"],
    }


def kick_linear_check(schedule: str, prof: Profile, seed: int = 0) -> dict[str, Any]:
    """The linear model (``expm(A Tc)`` steps) against the non-linear engine simulation of
    the same kick: max over UAVs of the RMS-amplitude difference, relative to the largest."""
    from uavswarm.studies.prop1 import kick_experiment

    params = {} if prof.n_agents is None else {"n_agents": prof.n_agents}
    ke = kick_experiment(schedule, [seed], params=params or None, kick="velocity",
                         kick_std=prof.kick_std, duration=prof.kick_duration,
                         linear_check=True)
    return {"schedule": schedule, "seed": seed, "kick_std": prof.kick_std,
            "linear_rel_err": float(ke["linear_rel_err"][0])}


def kick_cell(schedule: str, seeds: list[int], params: dict[str, Any], kick_std: float,
              duration: float, Tc: float = 0.05, n_sub: int = 4) -> dict[str, Any]:
    """One call of :func:`~uavswarm.studies.prop1.kick_experiment` reduced to per-seed
    numbers (picklable; runs on a Dask worker)."""
    from uavswarm.studies.prop1 import kick_experiment
    from uavswarm.sweep.tasks import pin_threads

    pin_threads()
    ke = kick_experiment(schedule, seeds, params=params or None, kick="velocity",
                         kick_std=kick_std, duration=duration, Tc=Tc, n_sub=n_sub,
                         linear_check=False)
    return {"seeds": list(seeds), "ratio_rms": list(ke["ratio"]["rms"]),
            "ratio_peak": list(ke["ratio"]["peak"]), "rho_rms": list(ke["rho"]["rms"]),
            "is_minimum": list(ke["equilibrium_is_minimum"]),
            "min_distance": ke["min_distance"], "violations": ke["safety_violations"],
            "radius": [r.tolist() for r in ke["radius"]],
            "amp_rms": [a.tolist() for a in ke["amp"]["rms"]],
            "ratio_expected": list(ke["ratio_expected"])}


def _merge_cells(cells: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for c in sorted(cells, key=lambda c: c["seeds"][0]):
        for k, v in c.items():
            if isinstance(v, list):
                out.setdefault(k, []).extend(v)
    out["min_distance"] = min(c["min_distance"] for c in cells)
    out["violations"] = sum(c["violations"] for c in cells)
    return out


def _ones_ratio(x: list[float]) -> dict[str, Any]:
    """Geometric mean of per-seed ratios with its interval (a ratio against 1)."""
    return paired(np.ones(len(x)), x, "ratio")


def prop1_kick(client: Any, prof: Profile) -> dict[str, Any]:
    """(b) settle, kick every UAV with a seeded velocity (std ``prof.kick_std`` m/s), measure
    each UAV's RMS amplitude against its radius; fixed and segmented, paired by seed (same
    start, same kick)."""
    seeds = list(range(prof.seeds))
    params = {} if prof.n_agents is None else {"n_agents": prof.n_agents}
    chunks = [seeds[i::4] for i in range(min(4, len(seeds)))]
    futs = {sch: [client.submit(kick_cell, sch, ch, params, prof.kick_std,
                                prof.kick_duration, pure=False) for ch in chunks]
            for sch in ("fixed", "segmented")}
    res = {sch: _merge_cells([f.result() for f in fs]) for sch, fs in futs.items()}
    out: dict[str, Any] = {"kick_std": prof.kick_std, "duration": prof.kick_duration,
                           "raw": res}
    for sch, r in res.items():
        out[sch] = {"ratio_rms": _ones_ratio(r["ratio_rms"]),
                    "ratio_peak": _ones_ratio(r["ratio_peak"]),
                    "rho_rms": mean_ci(r["rho_rms"]),
                    "frac_ratio_above_1": float(np.mean(np.asarray(r["ratio_rms"]) > 1)),
                    "frac_minimum": float(np.mean(r["is_minimum"])),
                    "min_distance": r["min_distance"], "violations": r["violations"],
                    "ratio_expected": _ones_ratio(r["ratio_expected"])}
    out["segmented_vs_fixed_ratio"] = paired(res["fixed"]["ratio_rms"],
                                             res["segmented"]["ratio_rms"], "ratio")
    mean_amp = {sch: [float(np.mean(a)) for a in r["amp_rms"]] for sch, r in res.items()}
    out["segmented_vs_fixed_amplitude"] = paired(mean_amp["fixed"], mean_amp["segmented"],
                                                 "ratio")
    return out


def regime_map(client: Any, prof: Profile) -> dict[str, Any]:
    """Damping × kick size (fixed schedule).  Settle-then-kick is not a scenario, so the
    cells run as Dask tasks on the pipeline's cluster."""
    params0 = {} if prof.n_agents is None else {"n_agents": prof.n_agents}
    seeds = list(range(prof.map2_seeds))
    futs = {(i, j): client.submit(kick_cell, "fixed", seeds, {**params0, "damping": float(c)},
                                  float(kk), prof.kick_duration, pure=False)
            for i, c in enumerate(prof.map2_damping) for j, kk in enumerate(prof.map2_kick)}
    shape = (len(prof.map2_damping), len(prof.map2_kick))
    rat = np.full(shape, np.nan)
    grade = np.full(shape, "", dtype=object)
    for (i, j), f in futs.items():
        pr = _ones_ratio(f.result()["ratio_rms"])
        rat[i, j] = pr["mean"]
        grade[i, j] = grade_claim2_cell(pr)
    return {"x": "kick_std", "y": "damping", "xs": prof.map2_kick, "ys": prof.map2_damping,
            "ratio": rat, "grade": grade, "seeds": prof.map2_seeds}
