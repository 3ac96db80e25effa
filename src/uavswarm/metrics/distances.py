"""Pair distances in bounded memory, shared by the snapshot and graph metrics.

The kernels work on flattened batches ``(B, N, dim)`` and slice the batch (and the rows) so
that one temporary block holds about :data:`BLOCK_ELEMENTS` float64 values.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray

BLOCK_ELEMENTS = 4_000_000
"""Target size (number of float64 values) of one temporary block in the chunked kernels."""

DENSE_PAIRS_MAX_N = 512
"""Above this ``N``, nearest-neighbour queries (and the deviation energy) use a ``cKDTree``
instead of all pairs."""


def batch_chunk(per_item: int) -> int:
    """How many batch members fit in one temporary block of ``per_item`` values each:
    ``max(1, ⌊BLOCK_ELEMENTS / per_item⌋)``."""
    return max(1, BLOCK_ELEMENTS // max(per_item, 1))


def pair_distances(a: Array, b: Array) -> Array:
    """Distances between ``a (..., M, dim)`` and ``b (..., K, dim)``:
    ``d_mk = ||a_m - b_k||``, ``(..., M, K)``."""
    diff = a[..., :, None, :] - b[..., None, :, :]
    return np.sqrt(np.einsum("...k,...k->...", diff, diff))


def dense_distances(p: Array) -> Array:
    """All pair distances ``d_ij = ||p_i - p_j||`` of ``(B, N, dim)``, ``(B, N, N)`` (the
    diagonal is 0)."""
    return pair_distances(p, p)
