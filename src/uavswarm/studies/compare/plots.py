"""The overlay plots of a comparison (``overlay_<scenario>.png``): per scenario, every method's
mean ``C̄(t) = 1/mean d_ij``, mean and worst-seed ``min d_ij(t)`` against ``d_s``, and mean
``max |p_i - p_O|(t)`` against the convergence radius ``R = 5 sqrt(N)``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uavswarm.studies.compare.scenarios import convergence_radius
from uavswarm.studies.compare.selection import Selection, method_table, scenario_table

__all__ = ["D_S", "plots"]

D_S = 0.3
"""The safety distance ``d_s`` [m] drawn on the minimum-distance panel."""


def plots(series: dict[tuple[str, str], dict[str, Any]], sel: Selection, out: Path
          ) -> list[Path]:
    """Overlay plots per scenario: mean C̄(t), mean and worst min distance, max radius."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods, scenarios = method_table(), scenario_table()
    paths = []
    for s in sel.scenarios:
        keys = [(s, m) for m in sel.methods if (s, m) in series]
        if not keys:
            continue
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.2), constrained_layout=True)
        for key in keys:
            d = series[key]
            lab = methods[key[1]].label
            (ln,) = ax[0].plot(d["t"], d["C_bar_t"], label=lab)
            ax[1].semilogy(d["t"], d["dmin_t"], color=ln.get_color(), label=lab)
            ax[1].semilogy(d["t"], d["dmin_t_min"], color=ln.get_color(), ls=":", lw=0.8)
            ax[2].semilogy(d["t"], d["rmax_t"], color=ln.get_color(), label=lab)
        ax[1].set_ylim(bottom=0.05)  # a seed with UAVs on top of each other: clipped
        ax[1].axhline(D_S, color="k", lw=0.8, ls="--")
        ax[1].text(0, D_S * 1.1, "d_s", fontsize=8)
        r = convergence_radius(scenarios[s].n_agents)
        ax[2].axhline(r, color="k", lw=0.8, ls="--")
        ax[2].text(0, r * 1.1, "R", fontsize=8)
        ax[0].set(xlabel="t [s]", ylabel="C̄ = 1/mean d_ij [1/m]", title="compactness (mean)")
        ax[1].set(xlabel="t [s]", ylabel="min d_ij [m]",
                  title="min distance (mean; dotted: worst seed; axis from 0.05 m)")
        ax[2].set(xlabel="t [s]", ylabel="max |p_i - p_O| [m]", title="swarm radius (mean)")
        ax[0].legend(fontsize=8)
        fig.suptitle(f"{s}: {scenarios[s].description}", fontsize=9)
        p = out / f"overlay_{s}.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths
