"""A compiled kernel serves a plant only when it computes that plant's ``rhs``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from uavswarm.plants import (
    COMPILED_PLANT_UAVS,
    DoubleIntegrator,
    MissionPlant,
    Unicycle,
    kernel_serves,
)


@dataclass(frozen=True)
class LinearDrag(DoubleIntegrator):
    """``v̇ = a + d - c v``: overrides only ``rhs``."""

    c: float = 0.25

    def rhs(self, x, u, d):
        v = x[..., self.dim:]
        return np.concatenate([v, u + d - self.c * v], axis=-1)


@dataclass(frozen=True)
class Renamed(DoubleIntegrator):
    """Changes nothing in the dynamics: keeps the kernel."""

    name: str = "renamed"


@dataclass(frozen=True)
class OptIn(LinearDrag):
    """Claims the double integrator's kernel although its rhs has drag (the author's call)."""

    compiled_substeps = DoubleIntegrator.compiled_substeps


def _speed_after(plant, n_uavs: int, seconds: float = 1.0) -> float:
    """Speed of UAV 0 after ``seconds`` of coasting from ``v = 1`` (no command)."""
    x = np.zeros((1, n_uavs, 4))
    x[..., 2] = 1.0
    u = np.zeros((1, n_uavs, 2))
    for _ in range(round(seconds / 0.05)):
        x = plant.advance(x, u, u, 0.05)
    return float(x[0, 0, 2])


def test_drag_subclass_flies_its_own_rhs_on_both_sides_of_the_kernel_threshold():
    plant = LinearDrag()
    below = _speed_after(plant, COMPILED_PLANT_UAVS - 1)
    above = _speed_after(plant, COMPILED_PLANT_UAVS)
    assert below == pytest.approx(np.exp(-0.25), rel=1e-6)  # v(1 s) = e^{-c t}
    assert above == below


def test_kernel_ownership_rule():
    assert kernel_serves(DoubleIntegrator) and kernel_serves(Unicycle)
    assert kernel_serves(MissionPlant) and kernel_serves(Renamed)
    assert not kernel_serves(LinearDrag)
    assert kernel_serves(OptIn)  # an explicit opt-in is honoured
    assert _speed_after(OptIn(), COMPILED_PLANT_UAVS) == 1.0  # ... and runs the DI kernel
