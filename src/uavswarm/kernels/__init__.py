"""Numba kernels for the hot path at scale (issue 6): cell-list pair search, pair forces with any
:class:`~uavswarm.fields.PiecewiseAffine` schedule, neighbour statistics, exact minimum distance,
an O(N)-memory pair-distance sum, and fused clustering-stage controller / unicycle RK4 kernels.

Every kernel takes batched positions ``(B, N, dim)`` (``dim`` 2 or 3) and runs in parallel with
``numba.prange`` over cells of all batch members at once.

Cell list (no box assumption, no fixed per-cell capacity)
    Each batch member is binned on its own grid, anchored at the bounding box of its *current*
    positions, with cell side ``h ≥ r`` for a search radius ``r``.  Cell ``(c_0, .., c_{dim-1})``
    has the linear key ``Σ c_k Π_{l>k} n_l``; particles are sorted by key (a counting sort when
    the grid has at most ``2N + 1024`` cells, else a stable merge sort of the keys), so every
    cell is a contiguous run of the sorted particles (CSR), of any length.  The neighbour cells of
    a cell that differ only in the last coordinate are consecutive keys, so the ``3^dim`` stencil
    is ``3^{dim-1}`` contiguous ranges, each found by binary search in the sorted keys: no dense
    grid array is needed, however large the extent.  The grid has at most ``2^28`` (2-D) or
    ``2^20`` (3-D) cells per axis; beyond that ``h`` grows (still correct, coarser).  ``h`` carries
    a relative margin of ``1e-6`` over ``r`` so floating-point rounding of the binning can never
    place a pair with ``d ≤ r`` two cells apart.

Pair predicate, identical to the all-pairs backend
    ``d_ij = sqrt(Σ_k (p_ik - p_jk)²)`` (summed in axis order, as NumPy does) and
    ``d_ij ≤ d_0``; ``η`` by the same segment rule as ``np.searchsorted(edges, d, "left")``; the
    weight ``η(d) f(d) / d`` with ``f = (1/d - 1/d_0)/d²`` in the same operation order.  Pair
    sets are therefore bit-identical; net forces agree to summation-order rounding.  A batch
    member holding a non-finite position is binned into one cell (nothing is lost or out of
    bounds) and gets NaN forces on every UAV and a NaN minimum distance, as in every backend.

The kernels live in submodules along their concerns -- :mod:`.common` (compile options, the
compiled pair law, ``η`` look-up), :mod:`.cells` (cell-list construction), :mod:`.celllist`
(pair kernels over cells), :mod:`.allpairs` (batches of small swarms, pair-distance sums),
:mod:`.stage` (fused controller step, plant RK4), :mod:`.vector` (the vectorised 2-D cell-list
repulsion, SoA, float64 or float32), :mod:`.lanes` (batches of small swarms with the members
in SIMD lanes: the clustering stage's control sample), :mod:`.unicycle` (the unicycle's RK4
and velocity for many UAVs, vectorised), :mod:`.cache` (compare and copy for the sample
cache) and :mod:`.trig` (branch-free ``sin``/``cos``/``atan2``/``wrap`` that
vectorise).  The drivers and kernels the layers above call through ``kernels.X`` are
re-exported here (public names only); everything else -- the other drivers and the shared
compiled pieces such as :data:`.common.OPTS`, :func:`.common.pair_law`, :func:`.common.eta_lut`
and :func:`.cells.stencil_ranges` -- is imported from the module that defines it.  This package
is the leaf layer beneath :mod:`uavswarm.pairs`: it imports only :mod:`uavswarm.fields` (the
pair law).
"""

from __future__ import annotations

from uavswarm.kernels.cache import copy_into, same_contents
from uavswarm.kernels.celllist import min_distance_celllist, repulsion_celllist
from uavswarm.kernels.cells import REACH, build_cells
from uavswarm.kernels.common import schedule_lut
from uavswarm.kernels.lanes import LANES, cluster_sample_lanes
from uavswarm.kernels.stage import cluster_step_p, double_integrator_rk4, mission_rk4, unicycle_rk4
from uavswarm.kernels.unicycle import unicycle_rk4_lanes, unicycle_velocity_lanes
from uavswarm.kernels.vector import TUPLE_TABLE, allpairs_soa_2d, field_2d, vector_table_ok

__all__ = [
    "LANES", "REACH", "TUPLE_TABLE", "allpairs_soa_2d", "build_cells", "cluster_sample_lanes",
    "cluster_step_p", "copy_into", "double_integrator_rk4", "field_2d", "min_distance_celllist",
    "mission_rk4", "repulsion_celllist", "same_contents", "schedule_lut", "unicycle_rk4",
    "unicycle_rk4_lanes", "unicycle_velocity_lanes", "vector_table_ok",
]
