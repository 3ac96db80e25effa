"""Figures of the results pipeline: each ``plot_*`` takes an experiment's result and returns a
Matplotlib figure; every parameter drawn or written comes from that result."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.studies.results.common import CRUISE_LAWS, SCHEDULES

MARK = {"yes": "✓", "no": "✗", "undecided": "?"}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_fig4(r: dict[str, Any]) -> Any:
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    d = r["d"]
    for ax in (a1, a2):
        ax.plot(d, r["attraction"], "b-", label="attraction $k_a d$")
        for name, ls in zip(SCHEDULES, ("r--", "m-", "g-."), strict=True):
            ax.plot(d, r["repulsion"][name], ls, lw=1.3, label=f"repulsion, {name} η")
        ax.axvline(r["params"]["d_s"], color="k", ls=":", lw=0.8)
        ax.axvline(r["params"]["d0"], color="k", ls=":", lw=0.8)
        ax.set_xlabel("distance d [m]")
    a1.set_yscale("log")
    a1.set_ylim(1e-4, 50)
    a1.set_ylabel("force per unit mass [m/s²]")
    a1.legend(fontsize=7)
    a2.set_ylim(0, 0.3)
    a2.set_title("linear scale (zoom)", fontsize=9)
    a1.set_title(f"Fig. 4: k_a = {r['params']['k_a']}, η0 = {r['params']['eta0']}, "
                 f"d_s = {r['params']['d_s']}, d0 = {r['params']['d0']}", fontsize=9)
    fig.tight_layout()
    return fig


def plot_fig5(r: dict[str, Any], cont: dict[str, Any]) -> Any:
    plt = _plt()
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 3.8))
    for (nm, lw), col in zip(r["laws"].items(), ("C0", "C1", "C2", "C3"), strict=True):
        a1.plot(r["t"], lw["s"], color=col,
                label=f"{nm} (t_r = {lw['reaching_time_continuous']:.3f} s)")
        a1.step(r["t_sampled"], lw["s_sampled"], where="post", color=col, ls=":", lw=0.8)
        tail = r["t_sampled"] >= r["t_sampled"][-1] * 0.5
        a2.semilogy(r["t_sampled"][tail], np.abs(lw["s_sampled"][tail]) + 1e-12, color=col,
                    label=f"{nm}: band {lw['band_measured']:.3g} "
                          f"(2-cycle {lw['band_formula']:.3g})")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("s")
    a1.set_title(f"Fig. 5: s(t) from s0 = {r['s0']}; solid continuous, dotted sampled at "
                 f"Tc = {r['Tc']}", fontsize=9)
    a1.legend(fontsize=7)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("|s| (sampled)")
    a2.set_title("residual band after reaching", fontsize=9)
    a2.legend(fontsize=7)
    a3.loglog(cont["s0"], cont["exponential"], "o-", color="C1", label="exponential")
    a3.loglog(cont["s0"], cont["clrco"], "s-", color="C3", label="CL-RCO")
    if np.isfinite(cont["crossover_s0"]):
        a3.axvline(cont["crossover_s0"], color="k", ls=":", lw=0.8,
                   label=f"equal at |s0| = {cont['crossover_s0']:.3g}")
    a3.set_xlabel("|s0|")
    a3.set_ylabel("continuous reaching time [s]")
    a3.set_title("reaching time against the start", fontsize=9)
    a3.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_prop1_linear(lin: dict[str, dict[str, Any]]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for sch, col in (("fixed", "C3"), ("segmented", "C0")):
        r = lin[sch]
        ev = r["eigenvalues"]
        axes[0].plot(ev.real, ev.imag, ".", color=col, ms=4, label=sch)
        axes[0].plot(r["least_damped"].real, r["least_damped"].imag, "o", mfc="none", color=col,
                     ms=8)
        axes[1].plot(r["radius"], r["participation"], "o", color=col,
                     label=f"{sch} (ρ = {r['spearman_participation']:.2f})")
        axes[2].plot(r["radius"], r["participation_slowest"], "o", color=col,
                     label=f"{sch} (ρ = {r['spearman_participation_slowest']:.2f})")
    axes[0].axvline(0, color="k", lw=0.6)
    axes[0].set_xlabel("Re λ [1/s]")
    axes[0].set_ylabel("Im λ [rad/s]")
    axes[0].set_title(f"eigenvalues (circles: {len(lin['fixed']['least_damped'])} "
                      "least-damped)", fontsize=9)
    axes[0].legend(fontsize=7)
    axes[1].set_title("participation in the least-damped modes", fontsize=9)
    axes[2].set_title("participation in the slowest modes", fontsize=9)
    for ax in axes[1:]:
        ax.set_xlabel("radius from p_O [m]")
        ax.set_ylabel("participation")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_prop1_kick(kick: dict[str, Any]) -> Any:
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for a, sch in zip(ax, ("fixed", "segmented"), strict=True):
        raw = kick["raw"][sch]
        for rad, amp in zip(raw["radius"], raw["amp_rms"], strict=True):
            rad, amp = np.asarray(rad), np.asarray(amp)
            a.plot(rad, amp / np.mean(amp), ".", color="C0", alpha=0.35, ms=3)
        rr = kick[sch]["ratio_rms"]
        a.set_title(f"{sch}: outer/inner RMS ratio {rr['mean']:.2f} "
                    f"[{rr['lo']:.2f}, {rr['hi']:.2f}]", fontsize=9)
        a.set_xlabel("radius from p_O [m]")
    ax[0].set_ylabel("RMS amplitude / seed mean")
    fig.suptitle(f"Prop. 1 (b): velocity kick std {kick['kick_std']} m/s, "
                 f"{len(kick['raw']['fixed']['ratio_rms'])} seeds", fontsize=9)
    fig.tight_layout()
    return fig


def plot_cruise(cr: dict[str, Any]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    ax = axes.ravel()
    for law, col in zip(CRUISE_LAWS, ("C3", "C0", "C2", "C1"), strict=True):
        r = cr["laws"][law]
        t = r["t"]
        if law in ("exponential", "clrco"):
            p = r["p0"]
            ax[0].plot(p[:, :, 0], p[:, :, 1], color=col, lw=0.5)
            ax[0].plot([], [], color=col, label=law)
        ax[1].semilogy(t, r["s_abs_max"] + 1e-12, color=col, lw=0.8, label=law)
        w = (t >= t[-1] - 2.0)
        ax[2].plot(t[w], r["a0"][w], color=col, lw=0.8, label=law)
        ax[3].plot(t[w], r["s0"][w], color=col, lw=0.8, label=law)
    ax[0].plot(*cr["laws"]["clrco"]["p_o"], "k*", ms=10)
    ax[0].set_aspect("equal")
    ax[0].set_title("trajectories, seed 0 (exponential, CL-RCO)", fontsize=9)
    ax[0].legend(fontsize=7)
    ax[1].set_title("max over UAVs and axes of |s|, seed 0", fontsize=9)
    ax[1].set_xlabel("t [s]")
    ax[2].set_title("a_cmd (UAV 0, x), last 2 s", fontsize=9)
    ax[3].set_title("s (UAV 0, x), last 2 s", fontsize=9)
    for a in ax[1:]:
        a.legend(fontsize=7)
    ax[2].set_xlabel("t [s]")
    ax[3].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def plot_cluster(cl: dict[str, Any]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    ax = axes.ravel()
    for sch, col in zip(SCHEDULES, ("C3", "C0", "C2"), strict=True):
        r = cl["schedules"][sch]
        ax[0].plot(r["t"], r["C_t"], color=col, label=sch)
        ax[1].plot(r["t"], r["Cbar_t"], color=col, label=sch)
        ax[2].semilogy(r["t"], r["speed_t"] + 1e-9, color=col, label=sch)
        ax[3].plot(r["tmin"], r["dmin_t"], color=col, label=sch)
    ax[3].axhline(cl["d_s"], color="k", ls=":", label=f"d_s = {cl['d_s']:g} m")
    for a, ttl in zip(ax, ("C = 1/Σd_ij (seed mean)", "C̄ = 1/mean d_ij (seed mean)",
                           "RMS speed over UAVs (seed mean) [m/s]",
                           "min pair distance (min over seeds) [m]"), strict=True):
        a.set_title(ttl, fontsize=9)
        a.set_xlabel("t [s]")
        a.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_mission(ms: dict[str, Any]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    p, st_ = ms["p0"], ms["stage0"]
    cr, cl = st_ == 0, st_ == 1
    axes[0].plot(p[cr, :, 0], p[cr, :, 1], color="C0", lw=0.5)
    axes[0].plot(p[cl, :, 0], p[cl, :, 1], color="C3", lw=0.5)
    axes[0].plot([], [], color="C0", label=f"cruise ({ms['cruise_law']})")
    axes[0].plot([], [], color="C3", label=f"cluster ({ms['schedule']} η, rule {ms['rule']})")
    axes[0].plot(*ms["p_o"], "k*", ms=10)
    axes[0].set_aspect("equal")
    axes[0].legend(fontsize=7)
    axes[0].set_title(f"full mission, seed 0 (N = {ms['n_agents']})", fontsize=9)
    t = ms["t"]
    ts = float(ms["switch_time"][0])
    axes[1].plot(t, ms["cbar0"], color="C0", label="C̄")
    axes[1].set_ylabel("C̄ [1/m]")
    ax2 = axes[1].twinx()
    ax2.semilogy(t, ms["speed0"] + 1e-9, color="C1", lw=0.8, label="RMS speed")
    ax2.set_ylabel("RMS speed [m/s]")
    axes[2].plot(ms["tmin"], ms["dmin0"], color="C2")
    axes[2].axhline(ms["d_s"], color="k", ls=":")
    axes[2].set_ylabel("min pair distance [m]")
    for a in axes[1:]:
        a.axvline(ts, color="k", ls="--", lw=0.8)
        a.set_xlabel("t [s] (dashed: stage switch)")
    fig.tight_layout()
    return fig


def _heat(ax: Any, fig: Any, m: dict[str, Any], z: Any, grade: Any, title: str,
          extra: Any = None) -> None:
    z = np.asarray(z, float)
    im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(m["xs"])), [f"{x:g}" for x in m["xs"]])
    ax.set_yticks(range(len(m["ys"])), [f"{y:g}" for y in m["ys"]])
    ax.set_xlabel(m["x"])
    ax.set_ylabel(m["y"])
    g = np.asarray(grade, dtype=object)
    for i in range(z.shape[0]):
        for j in range(z.shape[1]):
            ax.text(j, i, f"{z[i, j]:.2f}\n{MARK.get(g[i, j], '')}", ha="center", va="center",
                    fontsize=7, color="w")
            if extra is not None:
                ax.text(j, i - 0.32, extra(i, j), ha="center", fontsize=6, color="w")
    ax.set_title(title + f" ({m['seeds']} seeds/cell)", fontsize=8)
    fig.colorbar(im, ax=ax)


def plot_maps(maps: dict[str, Any]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(1, 5, figsize=(25, 4.2))
    m1, m2, m3, m4 = maps["claim1"], maps["claim2"], maps["claim3"], maps["claim4"]
    _heat(axes[0], fig, m1, np.log10(np.asarray(m1["tv_ratio"], float)), m1["grade"],
          "claim 1: log10 TV ratio CL-RCO/exp",
          lambda i, j: f"slow {100 * m1['reach_slowdown'][i][j]:+.0f}%")
    _heat(axes[1], fig, m2, m2["ratio"], m2["grade"], "claim 2: outer/inner RMS ratio (fixed)")
    _heat(axes[2], fig, m3, m3["cbar_ratio"], m3["grade"], "claim 3: C̄ ratio seg/fixed",
          lambda i, j: f"osc×{m3['osc_ratio'][i][j]:.2f}")
    for ax, law in zip(axes[3:], ("clrco", "exponential"), strict=True):
        _heat(ax, fig, m4, m4["pass_frac"][law], m4["grade"][law],
              f"claim 4 (ours): passing fraction, {law} cruise")
    fig.tight_layout()
    return fig


def save_fig(fig: Any, path: Path) -> str:
    plt = _plt()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name
