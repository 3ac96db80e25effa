"""Benchmark 2: batched Monte-Carlo of the clustering stage (1000 seeds × 20 UAVs) through
``uavswarm.sim.mission.run_scenario`` as one batch, against a Python loop of single runs and, when
``vmas`` imports, against VMAS (1000 vectorised environments × 20 holonomic agents) driven by
the same APF forces as actions."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from benchmarks.common import print_table
from uavswarm.config import load_scenario
from uavswarm.pairs import choose_backend
from uavswarm.sim.mission import run_scenario

REPEATS = 3
"""The batched run (auto backend) and VMAS's stepping are each timed this many times (median)."""

JAX_REPEATS = 7
"""uavswarm's engine and the JAX vmap are timed alternately this many times each (median): the
2-core machine's speed drifts over seconds, so alternating keeps both sides in the same
conditions, and the median of the per-pair ratios is reported next to the ratio of medians."""


def _cfg(duration: float, backend: str, precision: str = "float64") -> Any:
    return load_scenario(preset="paper-cluster", overrides=[
        f"time.duration={duration}", "time.record_every=10", f'field.backend="{backend}"',
        f'precision="{precision}"'])


def _engine_run(cfg: Any, x0: np.ndarray) -> Any:
    """The clustering stage of ``cfg`` from given initial states ``x0 (B, N, 3)`` (what
    ``run_scenario`` does after drawing the seeded starts), for timing against the JAX peer,
    which starts from the same arrays."""
    from uavswarm.sim.engine import Disturbance, simulate
    from uavswarm.sim.mission import controller_of, pair_field_of, plant_of, stage_of

    entry = stage_of(cfg)
    plant = plant_of(cfg, entry)
    field = pair_field_of(cfg).fixed_for(x0[..., :2])
    ctrl = controller_of(cfg, entry, field)
    return simulate(plant, lambda cs, t, x: ctrl.step(cs, t, x[..., :2], x[..., 2]),
                    ctrl.init(x0[..., :2], x0[..., 2]), x0, Tc=cfg.time.Tc,
                    n_steps=cfg.n_steps, rngs=[], disturbance=Disturbance(),
                    min_distance=field.min_distance, d_s=cfg.field.d_s,
                    record_every=cfg.time.record_every)


def _float32_error(base: Any, x0: np.ndarray) -> dict[str, float]:
    """What ``precision = "float32"`` costs on the lane path: one control sample of the
    clustering stage from the seeded starts ``x0`` in float32 and in float64 (the same
    controller), and the difference of the commands and forces."""
    from uavswarm.sim.mission import controller_of, pair_field_of, stage_of

    out = {}
    sig = {}
    for prec in ("float64", "float32"):
        cfg = _cfg(base.time.duration, "auto", prec)
        field = pair_field_of(cfg).fixed_for(x0[..., :2])
        ctrl = controller_of(cfg, stage_of(cfg), field)
        p, th = x0[..., :2], x0[..., 2]
        u, _, s = ctrl.step(ctrl.init(p, th), 0.0, p, th)
        sig[prec] = (u, s["force"], field.lane_table(p) is not None)
    (u64, f64, lane64), (u32, f32, lane32) = sig["float64"], sig["float32"]
    scale = np.linalg.norm(f64, axis=-1)
    out.update({
        "lane_path": bool(lane64 and lane32),
        "force_rel_err_max": float(np.max(np.linalg.norm(f32 - f64, axis=-1)
                                          / np.maximum(scale, 1e-300))),
        "force_rel_err_median": float(np.median(np.linalg.norm(f32 - f64, axis=-1)
                                                / np.maximum(scale, 1e-300))),
        "v_abs_err_max": float(np.max(np.abs(u32[..., 0] - u64[..., 0]))),
        "omega_abs_err_max": float(np.max(np.abs(u32[..., 1] - u64[..., 1]))),
        "v_max": float(np.max(np.abs(u64[..., 0]))),
    })
    return out


def _jax_vs_engine(base: Any, x0: np.ndarray, ref_final: np.ndarray) -> dict[str, Any]:
    """uavswarm's engine and the jitted JAX vmap from the same initial states, float64 and
    float32, timed alternately (median of :data:`REPEATS`); final states compared."""
    from uavswarm.sim.mission import schedule_of

    out: dict[str, Any] = {}
    try:
        import jax

        from benchmarks.peers.jax_montecarlo import make_montecarlo
    except ImportError as e:
        return {"available": False, "reason": f"{type(e).__name__}: {e} (make bench-extra)"}
    sch = schedule_of(base)
    for prec in ("float64", "float32"):
        cfg = _cfg(base.time.duration, "auto", prec)
        t0 = time.perf_counter()
        run, state, desc = make_montecarlo(x0, sch.edges, sch.a, sch.b, n_steps=base.n_steps,
                                           tc=base.time.Tc, n_sub=base.time.n_sub, dtype=prec)
        compile_s = time.perf_counter() - t0
        res = _engine_run(cfg, x0)  # warm-up
        t_us, t_jax = [], []
        for _ in range(JAX_REPEATS):
            t0 = time.perf_counter()
            res = _engine_run(cfg, x0)
            t_us.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            final = jax.block_until_ready(run(state))
            t_jax.append(time.perf_counter() - t0)
        xj = np.moveaxis(np.asarray(final[0], np.float64), -1, 0)
        out[prec] = {"uavswarm_s": float(np.median(t_us)), "jax_s": float(np.median(t_jax)),
                     "uavswarm_all": t_us, "jax_all": t_jax, "jax_compile_s": compile_s,
                     "jax": desc, "speedup": float(np.median(t_jax) / np.median(t_us)),
                     "speedup_pairwise_median": float(np.median(np.array(t_jax)
                                                                / np.array(t_us))),
                     "repeats": JAX_REPEATS,
                     "final_x_max_diff_vs_float64_run": float(np.max(np.abs(
                         res.x[:, -1, :, 0] - ref_final))),
                     "jax_final_x_max_diff_vs_float64_run": float(np.max(np.abs(
                         xj - ref_final)))}
    out["available"] = True
    return out


def _vmas(n_envs: int, n_agents: int, n_steps: int, p0: np.ndarray, tc: float) -> dict | None:
    try:
        import torch
        import vmas
        from vmas.simulator.core import Agent, Sphere, World
        from vmas.simulator.scenario import BaseScenario
    except Exception as e:  # optional extra
        return {"available": False, "reason": f"{type(e).__name__}: {e}"}
    from uavswarm.fields import make_schedule

    torch.set_num_threads(2)
    sch = make_schedule("segmented")
    edges = torch.tensor(sch.edges)
    a_t = torch.tensor(np.append(sch.a, 0.0))
    b_t = torch.tensor(np.append(sch.b, 0.0))
    d0, k_a = sch.d0, 0.01

    class Swarm(BaseScenario):
        def make_world(self, batch_dim: int, device: Any, **kw: Any) -> World:
            w = World(batch_dim, device, dt=tc, substeps=4, drag=0.0)
            for i in range(n_agents):
                w.add_agent(Agent(name=f"uav{i}", collide=False, shape=Sphere(0.15),
                                  u_range=1e9, mass=1.0))
            return w

        def reset_world_at(self, env_index: int | None = None) -> None:
            for i, ag in enumerate(self.world.agents):
                pos = torch.as_tensor(p0[:, i], dtype=torch.float32)
                ag.set_pos(pos if env_index is None else pos[env_index], batch_index=env_index)

        def observation(self, agent: Any) -> Any:
            return agent.state.pos

        def reward(self, agent: Any) -> Any:
            return torch.zeros(self.world.batch_dim)

    t_setup = time.perf_counter()
    env = vmas.make_env(Swarm(), num_envs=n_envs, device="cpu", continuous_actions=True,
                        seed=0)
    env.reset()
    t_setup = time.perf_counter() - t_setup

    def forces() -> list:
        p = torch.stack([ag.state.pos for ag in env.world.agents], 1).double()
        diff = p[:, :, None, :] - p[:, None, :, :]
        d = diff.norm(dim=-1)
        d.diagonal(dim1=1, dim2=2).fill_(float("inf"))
        k = torch.bucketize(d, edges)  # right=False: edges[k-1] < d <= edges[k]
        eta = a_t[k] + b_t[k] * torch.where(torch.isfinite(d), d, 0.0)
        w = torch.where(d <= d0, eta * (1 / d - 1 / d0) / d**3, 0.0)
        f = k_a * (-p) + (w[..., None] * diff).sum(2)
        return [f[:, i].float() for i in range(n_agents)]

    env.step(forces())  # warm-up
    times = []
    for _ in range(REPEATS):
        env.reset()
        t0 = time.perf_counter()
        for _ in range(n_steps):
            env.step(forces())
        times.append(time.perf_counter() - t0)
    return {"available": True, "version": vmas.__version__, "torch": torch.__version__,
            "seconds": float(np.median(times)), "seconds_all": times, "setup_seconds": t_setup,
            "steps": n_steps}


def run(quick: bool = False) -> dict[str, Any]:
    n_seeds = 200 if quick else 1000
    n_loop = 10 if quick else 50
    duration = 1.0 if quick else 5.0
    rows: list[list[Any]] = []
    out: dict[str, Any] = {"seeds": n_seeds, "n_agents": 20, "duration_s": duration}
    base = _cfg(duration, "auto")
    n_steps = base.n_steps
    seeds = list(range(n_seeds))
    results = {}
    auto = choose_backend(20, "auto", n_seeds)
    for backend in ("allpairs", "celllist", "compiled_allpairs"):
        cfg = _cfg(duration, backend)
        run_scenario(cfg, seeds=seeds[:4])  # warm-up (numba)
        times = []
        for _ in range(REPEATS if backend == auto else 1):
            t0 = time.perf_counter()
            res = run_scenario(cfg, seeds=seeds)
            times.append(time.perf_counter() - t0)
        results[backend] = (float(np.median(times)), res)
    t_batch, res_b = results[auto]
    t0 = time.perf_counter()
    max_diff = 0.0
    for s in seeds[:n_loop]:
        single = run_scenario(_cfg(duration, "auto"), seeds=[s])
        max_diff = max(max_diff, float(np.max(np.abs(single.result.x[0] - res_b.result.x[s]))))
    t_loop = (time.perf_counter() - t0) * n_seeds / n_loop
    out.update({"steps": n_steps, "batched_s": {k: v[0] for k, v in results.items()},
                "batched_auto_backend": auto, "repeats": REPEATS, "loop_s_extrapolated": t_loop,
                "loop_timed_runs": n_loop, "batch_vs_single_max_abs_diff": max_diff})
    member_steps = n_seeds * n_steps
    for k, (t, _) in results.items():
        tag = ", the auto choice" if k == auto else ""
        rows.append([f"uavswarm batched ({k}{tag})", n_seeds, n_steps, t,
                     1e6 * t / member_steps, t_loop / t])
    rows.append([f"uavswarm loop of single runs ({n_loop} timed, ×{n_seeds // n_loop})",
                 n_seeds, n_steps, t_loop, 1e6 * t_loop / member_steps, 1.0])
    x0 = res_b.result.x[:, 0]
    # VMAS: the same initial positions, the same forces as actions
    p0 = x0[..., :2]
    vm = _vmas(n_seeds, 20, n_steps, p0, base.time.Tc)
    out["vmas"] = vm
    if vm and vm.get("available"):
        rows.append([f"VMAS {vm['version']} (torch {vm['torch']}), forces as actions", n_seeds,
                     n_steps, vm["seconds"], 1e6 * vm["seconds"] / member_steps,
                     t_loop / vm["seconds"]])
        rows.append([f"VMAS {vm['version']}, end to end (make_env + reset + steps)", n_seeds,
                     n_steps, vm["seconds"] + vm["setup_seconds"],
                     1e6 * (vm["seconds"] + vm["setup_seconds"]) / member_steps,
                     t_loop / (vm["seconds"] + vm["setup_seconds"])])
        # like for like: run_scenario is timed end to end (seeded initial states included);
        # against VMAS's steps alone too (the stricter comparison)
        out["batched_vs_vmas"] = (vm["seconds"] + vm["setup_seconds"]) / t_batch
        out["batched_vs_vmas_steps_only"] = vm["seconds"] / t_batch
    jx = _jax_vs_engine(base, x0, res_b.result.x[:, -1, :, 0])
    out["jax"] = jx
    out["float32_error"] = f32e = _float32_error(base, x0)
    if jx.get("available"):
        for prec in ("float64", "float32"):
            r = jx[prec]
            rows.append([f"uavswarm engine from the same starts ({prec})", n_seeds, n_steps,
                         r["uavswarm_s"], 1e6 * r["uavswarm_s"] / member_steps,
                         t_loop / r["uavswarm_s"]])
            rows.append([f"{r['jax']} from the same starts", n_seeds, n_steps, r["jax_s"],
                         1e6 * r["jax_s"] / member_steps, t_loop / r["jax_s"]])
    cols = ["implementation", "seeds", "steps", "seconds", "µs / (seed·step)", "× vs loop"]
    print_table(f"Benchmark 2: Monte-Carlo, {n_seeds} seeds × 20 UAVs, clustering stage, "
                f"{duration:g} s", cols, rows)
    if "batched_vs_vmas" in out:
        print(f"batched run_scenario (end to end) is {out['batched_vs_vmas']:.2f}× faster than "
              f"VMAS end to end, {out['batched_vs_vmas_steps_only']:.2f}× faster than VMAS's "
              "steps alone")
    elif vm:
        print(f"VMAS not run: {vm.get('reason')}")
    if jx.get("available"):
        for prec in ("float64", "float32"):
            sp = jx[prec]["speedup"]
            word = f"{sp:.2f}× faster than" if sp >= 1 else f"{1 / sp:.2f}× slower than"
            print(f"{prec}: uavswarm's engine {word} the jitted "
                  f"JAX vmap (ratio of medians of {JAX_REPEATS} alternated runs; median of the "
                  f"per-pair ratios {jx[prec]['speedup_pairwise_median']:.2f}; final x within "
                  f"{jx[prec]['jax_final_x_max_diff_vs_float64_run']:.1e} m of ours in float64)")
    else:
        print(f"JAX peer not run: {jx.get('reason')}")
    print(f"float32 option on the lane path, one control sample from the same starts: force "
          f"relative error median {f32e['force_rel_err_median']:.1e}, max "
          f"{f32e['force_rel_err_max']:.1e}; |Δv| ≤ {f32e['v_abs_err_max']:.1e} m/s, |Δω| ≤ "
          f"{f32e['omega_abs_err_max']:.1e} rad/s")
    out.update({"columns": cols, "table": rows})
    return out
