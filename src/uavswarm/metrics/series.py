"""Time-series metrics of a recorded run (re-exported by :mod:`uavswarm.metrics`, whose
conventions they follow): safety, chattering on a post-reaching window, oscillation on a
post-settling window and convergence times, and the array helpers they share with the snapshot
metrics."""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator

import numpy as np

Array = np.ndarray


def flatten_batch(p: Array, event_ndim: int = 2) -> tuple[Array, tuple[int, ...]]:
    """Flatten the batch axes: ``p (..., *event)`` -> ``(B, *event)`` with ``B = Π batch``
    (``event`` the last ``event_ndim`` axes), and the batch shape ``(...)`` to reshape back."""
    p = np.asarray(p, dtype=float)
    batch = p.shape[: p.ndim - event_ndim]
    return p.reshape((-1, *p.shape[p.ndim - event_ndim:])), batch


def finite_snapshot(p: Array) -> Array:
    """Validity of snapshots: ``(..., N, dim) -> (...)``, True where every ``p_i`` of the
    snapshot is finite (the samples the windowed and convergence metrics use)."""
    return np.all(np.isfinite(p), axis=(-1, -2))


def _window(x: Array, t: Array, t_start: float, axis: int = -3) -> tuple[Array, Array]:
    """The samples of ``x`` (time on ``axis``) and ``t`` with ``t >= t_start``."""
    x = np.asarray(x, dtype=float)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or x.shape[axis] != t.shape[0]:
        raise ValueError(f"time axis of length {x.shape[axis]} does not match t {t.shape}")
    m = t >= t_start
    return np.compress(m, x, axis=axis), t[m]


def _valid_span(valid: Array, t: Array) -> Array:
    """``(..., T)`` valid mask -> duration between the first and last valid sample ``(...)``
    (NaN with fewer than two valid samples)."""
    tt = np.where(valid, t, np.nan)
    with np.errstate(invalid="ignore"), _quiet():
        span = np.nanmax(tt, axis=-1) - np.nanmin(tt, axis=-1)
    n = valid.sum(axis=-1)
    return np.where((n >= 2) & (span > 0), span, np.nan)


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence NumPy's 'All-NaN slice' / 'Mean of empty slice' RuntimeWarnings."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        yield


# --------------------------------------------------------------------------------------------
# Safety (theory.md §11)
# --------------------------------------------------------------------------------------------
def safety_violations(dmin: Array, d_s: float, t: Array | None = None) -> tuple[Array, Array]:
    """Safety violations of a minimum-separation series ``dmin (..., T)``: the samples with
    ``d_min < d_s`` (``d_s = 0.3`` m by default; use the collision distance for collisions).

    Returns ``(count, first)``, both ``(...)``: the number of violating samples (int) and the
    first violation time ``t[k]`` (the sample index ``k`` if ``t`` is None; NaN if none).
    NaN samples never count."""
    dmin = np.asarray(dmin, dtype=float)
    bad = dmin < d_s
    count = bad.sum(axis=-1)
    k = np.argmax(bad, axis=-1)
    when = np.arange(dmin.shape[-1], dtype=float) if t is None else np.asarray(t, dtype=float)
    if when.shape != dmin.shape[-1:]:
        raise ValueError(f"t {when.shape} does not match dmin {dmin.shape}")
    first = np.where(count > 0, when[k], np.nan)
    return count, first


# --------------------------------------------------------------------------------------------
# Chattering on a post-reaching window (theory.md §11)
# --------------------------------------------------------------------------------------------
def total_variation_rate(u: Array, t: Array, t_start: float) -> Array:
    """Total variation of the command per UAV per second on ``t >= t_start`` (theory.md §11):

    ``TV/s = Σ_k ||u_{k+1} - u_k||_1 / ((t_b - t_a) N)``,

    the ``L1`` sum running over UAVs and axes and ``[t_a, t_b]`` spanning the valid samples.
    Steps next to a NaN sample are left out.  ``u (..., T, N, dim)`` -> ``(...)``."""
    w, tw = _window(u, t, t_start)
    n = w.shape[-2]
    valid = finite_snapshot(w)
    with _quiet():
        tv = np.nansum(np.abs(np.diff(w, axis=-3)), axis=(-1, -2, -3))
    return tv / (_valid_span(valid, tw) * n)


def quasi_sliding_band(s: Array, t: Array, t_start: float) -> Array:
    """Quasi-sliding band ``Δ = sup_{t ≥ t_start} |s(t)|`` over UAVs and axes (theory.md §11).
    ``s (..., T, N, dim)`` -> ``(...)``; NaN samples ignored (NaN if none valid)."""
    w, _ = _window(s, t, t_start)
    if w.shape[-3] == 0:
        return np.full(w.shape[:-3], np.nan)
    with _quiet():
        return np.nanmax(np.abs(w), axis=(-1, -2, -3))


def zero_crossing_rate(s: Array, t: Array, t_start: float) -> Array:
    """Switching frequency: sign changes of ``s`` per second on ``t >= t_start``, per UAV-axis
    channel, averaged over channels (theory.md §11).  A square wave of frequency ``f`` gives
    ``2f``.  Exact zeros and NaN samples carry the previous sign (``+, 0, -`` is one change).
    ``s (..., T, N, dim)`` -> ``(...)``."""
    w, tw = _window(s, t, t_start)
    valid = finite_snapshot(w)
    sgn = np.sign(np.where(np.isfinite(w), w, 0.0))
    tidx = np.arange(w.shape[-3]).reshape(-1, 1, 1)
    last = np.maximum.accumulate(np.where(sgn != 0, tidx, -1), axis=-3)
    filled = np.where(last >= 0, np.take_along_axis(sgn, np.maximum(last, 0), axis=-3), 0.0)
    changes = np.sum(filled[..., 1:, :, :] * filled[..., :-1, :, :] < 0, axis=-3)
    return np.mean(changes, axis=(-1, -2)) / _valid_span(valid, tw)


def hf_power(u: Array, t: Array, t_start: float, f_cut: float, method: str = "periodogram",
             nperseg: int | None = None) -> tuple[Array, Array]:
    """High-frequency power of ``u - ū`` above ``f_cut`` Hz on ``t >= t_start`` (theory.md §11):

    ``P_HF = Σ_{f > f_c} S(f) Δf``  and  ``R_HF = P_HF / Σ_f S(f) Δf``,

    from a one-sided ``scipy.signal`` PSD ``S`` (``"periodogram"`` or ``"welch"``), per UAV-axis
    channel, then averaged over channels.  ``P_HF`` is in units of ``u²`` (a sine of amplitude
    ``A`` above the cut gives ``A²/2``).  *Caveat:* ``R_HF`` is normalised and reads ``≈ 1``
    whenever the tail is pure chatter, however small: always report ``P_HF`` (or the TV) too.
    Uses the valid samples only, assumed uniformly spaced.  ``u (..., T, N, dim)`` -> two
    ``(...)`` arrays (NaN with fewer than 4 valid samples; ``R_HF`` NaN for a constant ``u``)."""
    from scipy import signal  # lazy: scipy.signal costs ~0.5 s of import

    w, tw = _window(u, t, t_start)
    x, batch = flatten_batch(w, 3)
    valid = finite_snapshot(x)
    p_hf = np.full(x.shape[0], np.nan)
    ratio = np.full(x.shape[0], np.nan)
    for b in range(x.shape[0]):
        k = np.flatnonzero(valid[b])
        if k.size < 4:
            continue
        y = x[b, k].reshape(k.size, -1)
        fs = 1.0 / np.median(np.diff(tw[k]))
        if method == "periodogram":
            f, s = signal.periodogram(y, fs=fs, detrend="constant", axis=0)
        elif method == "welch":
            f, s = signal.welch(y, fs=fs, detrend="constant", axis=0,
                                nperseg=min(nperseg or 256, k.size))
        else:
            raise ValueError(f"unknown method {method!r}; use 'periodogram' or 'welch'")
        df = f[1] - f[0]
        hf = np.sum(s[f > f_cut], axis=0) * df
        tot = np.sum(s, axis=0) * df
        p_hf[b] = np.mean(hf)
        with np.errstate(invalid="ignore", divide="ignore"), _quiet():
            ratio[b] = np.nanmean(np.where(tot > 0, hf / tot, np.nan))
    return p_hf.reshape(batch), ratio.reshape(batch)


# --------------------------------------------------------------------------------------------
# Oscillation on a post-settling window (theory.md §11)
# --------------------------------------------------------------------------------------------
def position_peak_to_peak(p: Array, t: Array, t_start: float) -> Array:
    """Peak-to-peak position oscillation per UAV on ``t >= t_start``:
    ``max_axis (max_t p - min_t p)``.  ``p (..., T, N, dim)`` -> ``(..., N)``; NaN samples
    ignored."""
    w, _ = _window(p, t, t_start)
    with _quiet():
        ptp = np.nanmax(w, axis=-3) - np.nanmin(w, axis=-3)
        return np.max(ptp, axis=-1)


def position_rms(p: Array, t: Array, t_start: float) -> Array:
    """RMS position oscillation per UAV about its window mean ``p̄_i`` on ``t >= t_start``:
    ``sqrt(mean_t ||p_i(t) - p̄_i||²)``.  ``p (..., T, N, dim)`` -> ``(..., N)``; NaN samples
    ignored."""
    w, _ = _window(p, t, t_start)
    with _quiet():
        mean = np.nanmean(w, axis=-3, keepdims=True)
        r2 = np.sum((w - mean) ** 2, axis=-1)
        return np.sqrt(np.nanmean(r2, axis=-2))


def velocity_rms(v: Array, t: Array, t_start: float) -> Array:
    """RMS speed per UAV on ``t >= t_start``: ``sqrt(mean_t ||v_i(t)||²)`` (about zero, the
    settled value).  ``v (..., T, N, dim)`` -> ``(..., N)``; NaN samples ignored."""
    w, _ = _window(v, t, t_start)
    with _quiet():
        return np.sqrt(np.nanmean(np.sum(w**2, axis=-1), axis=-2))


def detrended_rms(p: Array, t: Array, t_start: float, segment: float = 10.0, degree: int = 3
                  ) -> Array:
    """Oscillation about the trend per UAV on ``t >= t_start``: the RMS of
    ``p_i(t) - P_i(t)``, ``P_i`` the least-squares polynomial of ``degree`` in ``t`` (per axis)
    fitted on each consecutive ``segment``-second piece of the window,
    ``sqrt(mean_t ||p_i - P_i||²)``.  A monotone approach or drift of time constant ``τ`` is
    absorbed by ``P_i`` (a cubic fits ``e^{-t/τ}`` on a piece of length ``L`` to
    ``O((L/τ)⁴)``), a sustained oscillation of period below about ``segment / 2`` is not.
    ``p (..., T, N, dim)`` -> ``(..., N)``; samples with a NaN dropped; NaN when no piece has
    ``degree + 2`` samples."""
    w, tw = _window(p, t, t_start)
    out = np.full(w.shape[:-3] + w.shape[-2:-1], np.nan)
    for ix in np.ndindex(w.shape[:-3]):
        wb = w[ix]
        ok = np.all(np.isfinite(wb), axis=(-2, -1))
        wb, tb = wb[ok], tw[ok]
        if tb.size < degree + 2:
            continue
        piece = np.floor((tb - tb[0]) / segment).astype(int)
        sq, cnt = np.zeros(wb.shape[-2]), 0
        for j in np.unique(piece):
            sel = piece == j
            if sel.sum() < degree + 2:
                continue
            tj = tb[sel]
            x = (tj - tj.mean()) / max(float(np.ptp(tj)), 1e-300)
            vm = np.vander(x, degree + 1)
            flat = wb[sel].reshape(int(sel.sum()), -1)
            coef, *_ = np.linalg.lstsq(vm, flat, rcond=None)
            res = (flat - vm @ coef).reshape(wb[sel].shape)
            sq += np.sum(res**2, axis=(0, -1))
            cnt += int(sel.sum())
        if cnt:
            out[ix] = np.sqrt(sq / cnt)
    return out


def direction_reversal_rate(v: Array, t: Array, t_start: float, v_floor: float = 1e-3
                            ) -> Array:
    """Direction reversals per second per UAV on ``t >= t_start``: sign changes of each
    velocity component between successive samples where ``|v_axis| > v_floor`` (slower samples
    are skipped, so numerical noise about rest is not counted), summed over axes, divided by
    the window length.  A monotone approach has none; an oscillation of period ``P`` has
    ``2/P`` per moving axis.  ``v (..., T, N, dim)`` -> ``(..., N)``."""
    w, tw = _window(v, t, t_start)
    if tw.size < 2:
        return np.full(w.shape[:-3] + w.shape[-2:-1], np.nan)
    sgn = np.where(np.isfinite(w) & (np.abs(w) > v_floor), np.sign(w), 0.0)
    # carry the last non-zero sign forward along time, then count changes
    idx = np.where(sgn != 0, np.arange(sgn.shape[-3])[:, None, None], 0)
    last = np.maximum.accumulate(idx, axis=-3)
    held = np.take_along_axis(sgn, last, axis=-3)
    flips = np.sum((held[..., 1:, :, :] * held[..., :-1, :, :]) < 0, axis=(-3, -1))
    return flips / float(tw[-1] - tw[0])


def net_displacement(p: Array, t: Array, t_start: float) -> Array:
    """Drift per UAV on ``t >= t_start``: ``||p_i(t_end) - p_i(t_start)||`` between the first
    and last finite samples.  ``p (..., T, N, dim)`` -> ``(..., N)``."""
    w, _ = _window(p, t, t_start)
    out = np.full(w.shape[:-3] + w.shape[-2:-1], np.nan)
    for ix in np.ndindex(w.shape[:-3]):
        k = np.flatnonzero(np.all(np.isfinite(w[ix]), axis=(-2, -1)))
        if k.size >= 2:
            out[ix] = np.linalg.norm(w[ix][k[-1]] - w[ix][k[0]], axis=-1)
    return out


# --------------------------------------------------------------------------------------------
# Convergence times (theory.md §11)
# --------------------------------------------------------------------------------------------
def stays_time(err: Array, t: Array, band: float) -> Array:
    """First valid time after which ``err (..., T)`` stays within the band:
    ``min {t_k : err_j ≤ band for every valid j ≥ k}`` over the valid (finite) samples; NaN if
    the last valid sample is outside the band or none is valid.  Returns ``(...)``."""
    t = np.asarray(t, dtype=float)
    if t.shape != err.shape[-1:]:
        raise ValueError(f"t {t.shape} does not match the time axis of {err.shape}")
    valid = np.isfinite(err)
    idx = np.arange(err.shape[-1])
    last_bad = np.max(np.where(valid & (err > band), idx, -1), axis=-1)
    # first valid sample after the last out-of-band one
    after = valid & (idx > last_bad[..., None])
    ok = after.any(axis=-1)
    k = np.argmax(after, axis=-1)
    return np.where(ok, t[k], np.nan)


def _snapshot_max(x: Array) -> Array:
    """``(..., T, N) -> (..., T)`` max over UAVs, NaN if any UAV is NaN."""
    return np.where(np.all(np.isfinite(x), axis=-1), np.max(np.where(np.isfinite(x), x, 0.0),
                                                            axis=-1), np.nan)


def reaching_time(s: Array, t: Array, band: float) -> Array:
    """Reaching time: the first time after which ``max_{i,axis} |s|`` stays ``≤ band`` until the
    end, over the samples where ``s`` is finite (the other stage's NaN samples are skipped).
    ``s (..., T, N, dim)`` -> ``(...)``; NaN if never reached."""
    s = np.asarray(s, dtype=float)
    return stays_time(_snapshot_max(np.max(np.abs(s), axis=-1)), t, band)


def settling_time(p: Array, t: Array, band: float) -> Array:
    """Settling time: the first time after which every UAV stays within ``band`` of its final
    position (its last finite sample).  Measured against the end of the record, so a run that
    has not settled reads close to its end.  ``p (..., T, N, dim)`` -> ``(...)``."""
    p = np.asarray(p, dtype=float)
    valid = finite_snapshot(p)  # (..., T)
    kl = p.shape[-3] - 1 - np.argmax(valid[..., ::-1], axis=-1)
    final = np.take_along_axis(p, kl[..., None, None, None], axis=-3)
    err = np.linalg.norm(p - final, axis=-1)
    return np.where(valid.any(axis=-1), stays_time(_snapshot_max(err), t, band), np.nan)


def time_to_cluster(p: Array, t: Array, p_o: Array, radius: float) -> Array:
    """Time to cluster: the first time after which every UAV stays within ``radius`` of the
    cluster point ``p_o`` (``(dim,)`` or batched ``(..., dim)``).  ``p (..., T, N, dim)`` ->
    ``(...)``; NaN if never."""
    p = np.asarray(p, dtype=float)
    p_o = np.asarray(p_o, dtype=float)
    err = np.linalg.norm(p - p_o[..., None, None, :], axis=-1)
    return stays_time(_snapshot_max(err), t, radius)
