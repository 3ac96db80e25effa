"""Statistics used everywhere results are reported: the one place for "mean ± 95 % interval".

* :func:`t975` -- the 0.975 quantile of Student's t with ``n - 1`` degrees of freedom;
* :func:`mean_ci` -- mean and Student-t 95 % interval of the finite values of a sample,
  ``x̄ ± t_{0.975, n-1} s / √n``;
* :func:`paired` -- a paired comparison over seeds (difference, or geometric-mean ratio);
* :func:`wilson` -- Wilson 95 % interval of a proportion;
* :func:`decide` -- three-way reading of an interval against a threshold
  (``"yes"``, ``"no"`` or ``"undecided"`` when the interval straddles it).

A normal quantile (1.96) in place of ``t_{0.975, n-1}`` is too narrow for a handful of seeds
(``1.96 / 4.30 = 0.46`` at three seeds), so nothing else in the package computes an interval.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

Z975 = 1.959963984540054  # standard normal 0.975 quantile (Wilson interval only)


def t975(n: int) -> float:
    """``t_{0.975, n-1}``, the Student-t quantile of a two-sided 95 % interval from ``n``
    values (NaN for ``n < 2``)."""
    if n < 2:
        return float("nan")
    from scipy.stats import t

    return float(t.ppf(0.975, n - 1))


def finite(x: Any) -> np.ndarray:
    """The finite values of ``x`` as a flat float array."""
    a = np.asarray(x, dtype=float).ravel()
    return a[np.isfinite(a)]


def mean_ci(x: Any) -> dict[str, float]:
    """Mean and Student-t 95 % interval ``x̄ ± t_{0.975,n-1} s/√n`` of the finite values of
    ``x``: ``{"n", "mean", "std", "lo", "hi"}`` (``lo``/``hi`` NaN below two values)."""
    a = finite(x)
    n = int(a.size)
    if n == 0:
        return {"n": 0, "mean": float("nan"), "std": float("nan"), "lo": float("nan"),
                "hi": float("nan")}
    m = float(a.mean())
    if n < 2:
        return {"n": n, "mean": m, "std": float("nan"), "lo": float("nan"), "hi": float("nan")}
    sd = float(a.std(ddof=1))
    h = t975(n) * sd / math.sqrt(n)
    return {"n": n, "mean": m, "std": sd, "lo": m - h, "hi": m + h}


def paired(a: Any, b: Any, kind: Literal["diff", "ratio"] = "diff") -> dict[str, Any]:
    """Paired comparison of ``b`` against ``a`` over seeds (same index = same seed).

    ``kind="diff"``: mean of ``b - a`` with its 95 % interval; ``"ratio"``: geometric-mean
    ratio ``b/a``, i.e. ``exp`` of the mean log-ratio and of its interval (pairs with a
    non-positive member are dropped)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    if kind == "ratio":
        ok &= (a > 0) & (b > 0)
        r = mean_ci(np.log(b[ok] / a[ok]))

        def ex(v: float) -> float:
            return math.exp(v) if math.isfinite(v) else float("nan")

        return {"n": r["n"], "mean": ex(r["mean"]), "lo": ex(r["lo"]), "hi": ex(r["hi"]),
                "kind": "ratio"}
    r = mean_ci(b[ok] - a[ok])
    return {**r, "kind": "diff"}


def wilson(k: int, n: int) -> dict[str, float]:
    """Wilson 95 % interval of a proportion ``k/n``."""
    if n == 0:
        return {"p": float("nan"), "lo": float("nan"), "hi": float("nan"), "k": k, "n": n}
    z = Z975
    p = k / n
    den = 1 + z**2 / n
    c = (p + z**2 / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / den
    return {"p": p, "lo": max(0.0, c - h), "hi": min(1.0, c + h), "k": k, "n": n}


Decision = Literal["yes", "no", "undecided"]


def decide(r: dict[str, Any], threshold: float, better: Literal["below", "above"]) -> Decision:
    """Read an interval ``r`` (``lo``, ``hi``) against ``threshold``.

    ``better="below"``: ``"yes"`` when the whole interval is below the threshold, ``"no"`` when
    the whole interval is at or above it, ``"undecided"`` when it straddles the threshold or
    is not defined (fewer than two finite values).  ``"above"`` mirrors it."""
    lo, hi = r.get("lo"), r.get("hi")
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return "undecided"
    if better == "below":
        return "yes" if hi < threshold else "no" if lo >= threshold else "undecided"
    return "yes" if lo > threshold else "no" if hi <= threshold else "undecided"
