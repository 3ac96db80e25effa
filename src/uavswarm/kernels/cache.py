"""Compiled helpers of the sample cache (:class:`uavswarm.pairs.PairField`): compare and copy
``(B, N, dim)`` arrays, strided views included, without temporaries."""

from __future__ import annotations

from numba import njit

from uavswarm.kernels.trig import TRIG_OPTS


@njit(**TRIG_OPTS)
def same_contents(q, p):
    """``True`` where the ``(B, N, dim)`` arrays ``q`` and ``p`` (either may be a strided view)
    have the same shape and equal elements (NaN never equal, as ``np.array_equal``); stops at
    the first difference and allocates nothing (the sample cache's check, twice as fast as
    ``np.array_equal`` on a strided view)."""
    if q.shape != p.shape:
        return False
    b_n, n, dim = p.shape
    for m in range(b_n):
        for i in range(n):
            for k in range(dim):
                if not q[m, i, k] == p[m, i, k]:
                    return False
    return True


@njit(**TRIG_OPTS)
def copy_into(q, p):
    """``q[...] = p`` for ``(B, N, dim)`` arrays of one shape (``p`` may be a strided view):
    the sample cache's copy, faster than ``np.copyto`` from a strided view."""
    b_n, n, dim = p.shape
    for m in range(b_n):
        for i in range(n):
            for k in range(dim):
                q[m, i, k] = p[m, i, k]
