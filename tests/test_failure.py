"""Per-member failure: one diverging member of a batch is frozen and reported; the others run
on exactly as they would alone."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from uavswarm.config import load_scenario
from uavswarm.control.apf import ApfController
from uavswarm.control.baselines import Baseline, BaselineParams, baselines
from uavswarm.sim.engine import SimulationError
from uavswarm.sim.mission import initial_conditions, run_scenario, seed_streams
from uavswarm.sim.summary import summarize

SEEDS = list(range(16))
SETS = ["stage=\"baseline\"", "baseline.name=\"test_unstable_one\"", "n_agents=5",
        "initial.side=20", "time.duration=4.0", "field.backend=\"allpairs\""]


@dataclass(frozen=True)
class _UnstableWhereFar(ApfController):
    """Plain APF, but a member whose start centroid has ``x`` above ``x_bad`` gets an unstable
    quadratic velocity feedback ``+10 |v| v``: it diverges to a non-finite state within seconds."""

    x_bad: float = np.inf

    def init(self, p0, v0):
        return {"bad": p0[..., 0].mean(axis=-1) > self.x_bad}

    def step(self, state, t, p, v):
        a, state, sig = super().step(state, t, p, v)
        a = np.where(state["bad"][:, None, None], a + 10.0 * np.abs(v) * v, a)
        return a, state, {**sig, "a_cmd": a}


class _Params(BaselineParams):
    x_bad: float = np.inf


if "test_unstable_one" not in baselines:
    baselines.register("test_unstable_one", Baseline(
        _Params, lambda prm, field, p_o, k_a: _UnstableWhereFar(field, p_o, k_a, x_bad=prm.x_bad)))


def _centroid_x(cfg, seed):
    return initial_conditions(cfg, seed_streams(seed, False)[0])["p"][:, 0].mean()


def test_one_diverging_member_of_16_is_reported_and_the_rest_match_alone():
    cfg0 = load_scenario(preset="paper-cruise", overrides=SETS)
    xs = np.array([_centroid_x(cfg0, s) for s in SEEDS])
    bad = int(np.argmax(xs))
    x_bad = float(0.5 * (np.sort(xs)[-1] + np.sort(xs)[-2]))
    cfg = load_scenario(preset="paper-cruise",
                        overrides=[*SETS, f"baseline.params.x_bad={x_bad}"])
    with np.errstate(all="ignore"):  # the diverging member overflows on its way out
        batch = run_scenario(cfg, seeds=SEEDS)
    ev = batch.result.events
    assert ev["failed"].tolist() == [b == bad for b in range(16)]
    assert np.isfinite(ev["failure_time"][bad]) and "non-finite" in ev["failure_reason"][bad]
    assert np.isfinite(batch.result.x).all()  # frozen at its last finite state
    with np.errstate(all="ignore"):
        rows = summarize(batch)
    assert [r["failed"] for r in rows] == [float(b == bad) for b in range(16)]
    for b in (b for b in range(16) if b != bad):
        alone = run_scenario(cfg, seeds=[SEEDS[b]])
        np.testing.assert_array_equal(batch.result.x[b], alone.result.x[0])
        np.testing.assert_equal(rows[b], summarize(alone)[0])
    with np.errstate(all="ignore"), pytest.raises(SimulationError,
                                                   match="every batch member diverged"):
        run_scenario(cfg, seeds=[SEEDS[bad]])
