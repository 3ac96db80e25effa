"""How densely uniform random starts can be spaced: the feasibility bound behind
:func:`uavswarm.sim.mission.spaced_uniform` and the scenario check of ``initial``."""

from __future__ import annotations

import math

JAMMING_COVERAGE = {1: 0.7476, 2: 0.5472, 3: 0.3841}
"""Saturation coverage of random sequential placement of hard rods, disks and spheres (Rényi's
parking constant in 1-D; about 0.547 and 0.384 in 2-D and 3-D, from the simulations in the
literature): redrawing uniform points cannot pack balls of diameter ``min_spacing`` denser."""


def _log_ball_volume(dim: int, diameter: float) -> float:
    """``log`` of the volume of a ``dim``-ball of diameter ``diameter`` (in logs, so that
    ``1e-300`` or ``1e200`` neither underflow nor overflow)."""
    return (dim / 2) * math.log(math.pi) - math.lgamma(dim / 2 + 1) \
        + dim * math.log(diameter / 2)


def side_for(n: int, dim: int, min_spacing: float) -> float:
    """The side at which ``n`` points fill half the saturation coverage (redrawing then
    converges in a few rounds)."""
    cover = 0.5 * JAMMING_COVERAGE.get(dim, 0.3841)
    log_v = math.log(n) + _log_ball_volume(dim, min_spacing) - math.log(cover)
    return math.exp(min(log_v / dim, 700.0)) - min_spacing


def max_spaced_uniform(dim: int, side: float, min_spacing: float) -> int | float:
    """The most points :func:`~uavswarm.sim.mission.spaced_uniform` could place: balls of diameter
    ``min_spacing`` at the random-placement saturation coverage :data:`JAMMING_COVERAGE` of a
    cube of side ``side + min_spacing`` (centres within ``side``); ``inf`` beyond 1e300."""
    cover = JAMMING_COVERAGE.get(dim, 0.3841)
    log_cap = math.log(cover) + dim * math.log(side + min_spacing) \
        - _log_ball_volume(dim, min_spacing)
    return int(math.exp(log_cap)) if log_cap < 690 else math.inf


def placement_error(n: int, dim: int, side: float, min_spacing: float) -> str | None:
    """Why ``n`` UAVs cannot start ``min_spacing`` apart in a cube of side ``side`` (a message
    naming the fields to change), or ``None`` if random placement can succeed."""
    if min_spacing <= 0 or n < 2:
        return None
    cap = max_spaced_uniform(dim, side, min_spacing)
    if n <= cap:
        return None
    region = {1: "interval", 2: "square"}.get(dim, "cube")
    return (f"cannot place {n} UAVs {min_spacing} m apart in a {side} m {region}: random "
            f"placement saturates at {cap} UAVs; raise initial.side to at least "
            f"{side_for(n, dim, min_spacing):.0f} m, lower initial.min_spacing or lower n_agents")
