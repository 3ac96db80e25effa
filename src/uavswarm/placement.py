"""How densely uniform random starts can be spaced: the feasibility bound behind
:func:`uavswarm.mission.spaced_uniform` and the scenario check of ``initial``."""

from __future__ import annotations

import math

JAMMING_COVERAGE = {1: 0.7476, 2: 0.5472, 3: 0.3841}
"""Saturation coverage of random sequential placement of hard rods, disks and spheres (Rényi's
parking constant in 1-D; about 0.547 and 0.384 in 2-D and 3-D, from the simulations in the
literature): redrawing uniform points cannot pack balls of diameter ``min_spacing`` denser."""


def _ball_volume(dim: int, diameter: float) -> float:
    return math.pi ** (dim / 2) / math.gamma(dim / 2 + 1) * (diameter / 2) ** dim


def side_for(n: int, dim: int, min_spacing: float) -> float:
    """The side at which ``n`` points fill half the saturation coverage (redrawing then
    converges in a few rounds)."""
    cover = 0.5 * JAMMING_COVERAGE.get(dim, 0.3841)
    return (n * _ball_volume(dim, min_spacing) / cover) ** (1 / dim) - min_spacing


def max_spaced_uniform(dim: int, side: float, min_spacing: float) -> int:
    """The most points :func:`uavswarm.mission.spaced_uniform` could ever place: balls of diameter
    ``min_spacing`` at the random-placement saturation coverage :data:`JAMMING_COVERAGE` of a
    cube of side ``side + min_spacing`` (centres within ``side``)."""
    cover = JAMMING_COVERAGE.get(dim, 0.3841)
    return int(cover * (side + min_spacing) ** dim / _ball_volume(dim, min_spacing))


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
