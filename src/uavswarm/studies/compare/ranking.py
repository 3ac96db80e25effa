"""The winner of each ranked metric in a scenario, among the methods that pass it.

Per metric with a declared direction (:attr:`CompareMetric.ranked
<uavswarm.studies.compare.metrics.CompareMetric.ranked>`): the best mean among the passing
methods, ``"tie"`` when the best two agree to 0.1 %, whether the winner's 95 % interval
overlaps the runner-up's, and a failing method with a better mean, if any.  A metric that
declares no direction is never ranked."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from uavswarm.studies.compare.selection import method_table, metric_table

__all__ = ["TIE_RTOL", "Winner", "winners"]

TIE_RTOL = 1e-3
"""Two means tie when ``|a - b| <= TIE_RTOL max(|a|, |b|)``."""


@dataclass(frozen=True)
class Winner:
    """The winner of one metric in one scenario: ``method`` a method key or ``"tie"``,
    ``overlap`` its 95 % interval overlaps the runner-up's, ``only`` it is the only passing
    method with a value, ``better_failing`` a FAILing method with a better mean (or ``""``),
    ``tied`` the methods of a tie."""

    method: str
    overlap: bool
    only: bool = False
    better_failing: str = ""
    tied: tuple[str, ...] = ()

    def text(self) -> str:
        """The winner's label with its notes, e.g. ``"APF, fixed η (CI overlaps runner-up)"``."""
        methods = method_table()

        def label(m: str) -> str:
            return methods[m].label if m in methods else m

        lab = label(self.method)
        if self.tied:
            lab = "tie: " + " = ".join(label(m) for m in self.tied)
        notes = []
        if self.only:
            notes.append("only passing method")
        elif self.overlap and self.method != "tie":
            notes.append("CI overlaps runner-up")
        if self.better_failing:
            notes.append(f"{label(self.better_failing)} better but FAILs")
        return lab + (f" ({'; '.join(notes)})" if notes else "")


def _winner(allrows: Any) -> Winner | None:
    """The winner of rows of one metric sorted best first (all statuses)."""
    rows = allrows[allrows["status"] == "PASS"]
    if rows.empty:
        return None
    best = rows.iloc[0]
    bf = ""
    if len(allrows) and allrows.iloc[0]["status"] != "PASS" and (
            allrows.iloc[0]["mean"] != best["mean"]):
        bf = str(allrows.iloc[0]["method"])
    if len(rows) == 1:
        return Winner(str(best["method"]), False, True, bf)
    second = rows.iloc[1]
    tol = TIE_RTOL * max(abs(best["mean"]), abs(second["mean"]))
    if abs(best["mean"] - second["mean"]) <= tol:
        tied = tuple(str(m) for m, v in zip(rows["method"], rows["mean"], strict=True)
                     if abs(v - best["mean"]) <= tol)
        return Winner("tie", True, False, bf, tied)
    lo_b, hi_b = sorted([best["ci95_lo"], best["ci95_hi"]])
    lo_s, hi_s = sorted([second["ci95_lo"], second["ci95_hi"]])
    overlap = bool(np.isfinite([lo_b, hi_b, lo_s, hi_s]).all()
                   and lo_b <= hi_s and lo_s <= hi_b)
    return Winner(str(best["method"]), overlap, False, bf)


def winners(table: Any, scenario: str, metrics: list[str] | None = None
            ) -> dict[str, Winner | None]:
    """Per ranked metric of ``metrics`` (``None``: every metric of the table now) in
    ``scenario``: its :class:`Winner`, ``None`` if no passing method has a value."""
    entries = metric_table()
    keys = list(entries) if metrics is None else metrics
    sc = table[(table["scenario"] == scenario)]
    out: dict[str, Winner | None] = {}
    for key in keys:
        entry = entries[key]
        if not entry.ranked:
            continue
        allrows = sc[(sc["metric"] == key) & (sc["n"] > 0)].sort_values(
            "mean", ascending=(entry.better == "low"))
        out[key] = _winner(allrows)
    return out
