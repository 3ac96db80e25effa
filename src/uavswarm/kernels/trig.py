"""Branch-free ``sin``, ``cos`` and ``atan2`` in plain float64 arithmetic, for loops the compiler
vectorises.

numba compiles ``math.sin``/``math.cos``/``math.atan2`` to scalar calls into the C library, so a
loop that calls them stays scalar (LLVM vectorises such calls only with Intel's SVML, which is
not a dependency here).  These functions compute the same values from polynomials with a
select-based range reduction and no data-dependent branch, so a loop over many angles becomes
SIMD code.  They are the FreeBSD/fdlibm kernels (``k_sin.c``, ``k_cos.c``, ``s_atan.c``) with
their published minimax coefficients, restated here:

* ``sin``/``cos``: ``q = round(x · 2/π)``, ``r = x − q π/2`` with ``π/2`` split in three parts
  of 33 bits and a tail (Cody--Waite; exact products for ``|q| < 2²⁰``), what each subtraction
  rounds away kept as the tail ``lo`` of ``r`` (Fast2Sum), then the degree-13 sine and degree-14
  cosine kernels on ``|r| ≤ π/4`` (which take ``r + lo``) and the quadrant ``q mod 4`` by
  selects; so ``sin``/``cos`` near their zeros (``x`` close to a multiple of ``π/2``) stay
  accurate relative to the result.  Valid for
  ``|x| ≤`` :data:`TRIG_LIMIT`; callers recompute larger (and non-finite) arguments with
  ``math.sin``/``math.cos`` in a scalar fix-up pass (never taken for the headings of a swarm).
* ``atan2(y, x)``: ``t = min(|x|,|y|)/max(|x|,|y|) ∈ [0, 1]`` by one division, ``atan t`` by the
  degree-21 odd kernel after the reductions of ``s_atan.c`` (``t`` about 0, 1/2 or 1, chosen by
  selects), then the octant by selects; ``atan2(0, 0) = 0``.

Accuracy (``tests/test_trig.py``, against the C library over 10⁶ arguments each): ``sin``/``cos``
within 1 ulp of the correctly rounded value on ``|x| ≤ 10⁵`` and ``atan2`` within 2 ulp, i.e.
"equal to rounding".  These functions must be compiled without ``fastmath`` reassociation: the
cosine kernel's compensated sum relies on the order of its operations.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

TRIG_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}
"""Compile options of the kernels that inline these functions (no ``fastmath``)."""

TRIG_LIMIT = 1.0e5
"""Largest ``|x|`` for which :func:`sin_cos` is used (``q < 2^17``); beyond, the C library."""

_TWO_OVER_PI = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e+00  # first 33 bits of pi/2
_PIO2_2 = 6.07710050630396597660e-11  # next 33 bits
_PIO2_3 = 2.02226624871116645580e-21  # next 33 bits
_PIO2_3T = 8.47842766036889956997e-32  # pi/2 - (_PIO2_1 + _PIO2_2 + _PIO2_3)

_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10

_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit(inline="always", **TRIG_OPTS)
def _sin_cos_kernels(r, lo):
    """fdlibm's ``k_sin.c``/``k_cos.c``: ``(sin, cos)`` of ``r + lo`` for ``|r| ≤ π/4``, ``lo``
    the tail of a reduced argument (0 for an unreduced one)."""
    z = r * r
    w = z * z
    # k_sin.c: sin(r + lo) = r - ((z (lo/2 - v S(z)) - lo) - v S1), v = r³
    sr = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    v = z * r
    s = r - ((z * (0.5 * lo - v * sr) - lo) - v * _S1)
    # k_cos.c: cos(r + lo) = w1 + (((1 - w1) - z/2) + (z C(z) - r lo)), w1 = 1 - z/2
    cr = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    w1 = 1.0 - hz
    c = w1 + (((1.0 - w1) - hz) + (z * cr - r * lo))
    return s, c


@njit(inline="always", **TRIG_OPTS)
def sin_cos(x):
    """``(sin x, cos x)`` for ``|x| ≤`` :data:`TRIG_LIMIT` (module docstring), branch free."""
    q = np.floor(x * _TWO_OVER_PI + 0.5)
    hi = x - q * _PIO2_1  # exact: q * _PIO2_1 has at most 53 bits and hi ≈ x
    t = hi - q * _PIO2_2
    e1 = (hi - t) - q * _PIO2_2  # what each subtraction rounded away (Fast2Sum)
    r = t - q * _PIO2_3
    e2 = (t - r) - q * _PIO2_3
    lo = (e1 + e2) - q * _PIO2_3T  # the tail of r: sin/cos of r + lo
    s, c = _sin_cos_kernels(r, lo)
    m = q - 4.0 * np.floor(0.25 * q)  # quadrant 0..3
    swap = (m == 1.0) | (m == 3.0)
    sn = c if swap else s
    cs = s if swap else c
    sn = -sn if m >= 2.0 else sn
    cs = -cs if (m == 1.0) | (m == 2.0) else cs
    return sn, cs


SMALL_LIMIT = 0.7853981633974483
"""``π/4``: the largest ``|x|`` for which :func:`sin_cos_small` is used."""


@njit(inline="always", **TRIG_OPTS)
def sin_cos_small(x):
    """``(sin x, cos x)`` for ``|x| ≤ π/4`` (no range reduction needed; e.g. the half-step
    rotation ``hω/2`` of the RK4 substeps), branch free, within 1 ulp."""
    return _sin_cos_kernels(x, 0.0)


_ATANHI_0 = 4.63647609000806093515e-01  # atan(0.5)
_ATANHI_1 = 7.85398163397448278999e-01  # atan(1.0)
_ATANLO_0 = 2.26987774529616870924e-17
_ATANLO_1 = 3.06161699786838301793e-17
_PIO2_HI = 1.57079632679489655800e+00
_PIO2_LO = 6.12323399573676603587e-17
_PI_HI = 3.14159265358979311600e+00
_PI_LO = 1.22464679914735317720e-16

_AT0 = 3.33333333333329318027e-01
_AT1 = -1.99999999998764832476e-01
_AT2 = 1.42857142725034663711e-01
_AT3 = -1.11111104054623557880e-01
_AT4 = 9.09088713343650656196e-02
_AT5 = -7.69187620504482999495e-02
_AT6 = 6.66107313738753120669e-02
_AT7 = -5.83357013379057348645e-02
_AT8 = 4.97687799461593236017e-02
_AT9 = -3.65315727442169155270e-02
_AT10 = 1.62858201153657823623e-02


@njit(inline="always", **TRIG_OPTS)
def atan2(y, x):
    """``atan2(y, x)`` in ``(-π, π]`` (module docstring), branch free; ``atan2(0, 0) = 0``,
    NaN for a NaN argument (signed zeros and infinite arguments are not special-cased)."""
    ax = abs(x)
    ay = abs(y)
    big = max(ax, ay)
    small = min(ax, ay)
    t = small / big if big > 0.0 else 0.0
    # s_atan.c on t in [0, 1]: t < 7/16 as is; t < 11/16 about 1/2; else about 1
    mid = t >= 0.4375
    top = t >= 0.6875
    c = 1.0 if top else 0.5
    num = t - c if mid else t
    den = 1.0 + c * t if mid else 1.0
    u = num / den
    hi = _ATANHI_1 if top else _ATANHI_0
    lo = _ATANLO_1 if top else _ATANLO_0
    z = u * u
    w = z * z
    s1 = z * (_AT0 + w * (_AT2 + w * (_AT4 + w * (_AT6 + w * (_AT8 + w * _AT10)))))
    s2 = w * (_AT1 + w * (_AT3 + w * (_AT5 + w * (_AT7 + w * _AT9))))
    plain = u - u * (s1 + s2)
    shifted = hi - ((u * (s1 + s2) - lo) - u)
    a = shifted if mid else plain  # atan(small / big) in [0, π/4]
    a = (_PIO2_HI - a) + _PIO2_LO if ay > ax else a  # atan(|y| / |x|) in [0, π/2]
    a = (_PI_HI - a) + _PI_LO if x < 0.0 else a
    a = -a if y < 0.0 else a
    return x + y if (x != x) | (y != y) else a  # NaN in, NaN out


_PI = 3.141592653589793
_TWO_PI = 6.283185307179586
_INV_TWO_PI = 0.15915494309189535


@njit(inline="always", **TRIG_OPTS)
def wrap_angle(a):
    """``a`` wrapped to ``(-π, π]`` as ``π - (π - a) mod 2π`` (Python's float ``%``, which
    ``uavswarm.control.cruise.wrap`` uses), branch free: ``r - q·2π`` with ``q = ⌊r/2π⌋`` and
    one correction step where the rounded quotient was off by one (like ``%``, the result of
    ``r`` just below 0 can round to ``2π``, giving ``-π``).  Bit-identical to the ``%`` form
    whenever ``|q| ≤ 1`` (``a ∈ (-3π, 5π]``: the subtraction is then exact), within rounding
    of ``q·2π`` beyond."""
    r = _PI - a
    q = np.floor(r * _INV_TWO_PI)
    m = r - q * _TWO_PI
    down = (m > _TWO_PI) | ((m == _TWO_PI) & (r >= 0.0))  # q one too small
    m = m + _TWO_PI if m < 0.0 else (m - _TWO_PI if down else m)  # or one too large
    return _PI - m


# ---------------------------------------------------------------- float32, for the float32 option
def _split32(v: float, bits: int) -> tuple[np.float32, float]:
    """``v`` rounded to a float32 with its last ``bits`` mantissa bits cleared, and the rest."""
    f = np.float32(v)
    i = f.view(np.uint32) & np.uint32((0xFFFFFFFF << bits) & 0xFFFFFFFF)
    head = np.uint32(i).view(np.float32)
    return head, v - float(head)


_P1_32, _rest = _split32(np.pi / 2, 4)  # q·P1 exact for |q| < 16
_P2_32, _rest = _split32(_rest, 4)
_P3_32 = np.float32(_rest)
_TWO_OVER_PI_32 = np.float32(2 / np.pi)
_HALF_32 = np.float32(0.5)
_ONE_32 = np.float32(1.0)
_ZERO_32 = np.float32(0.0)
_FOUR_32 = np.float32(4.0)
_QUARTER_32 = np.float32(0.25)
_S1_32, _S2_32, _S3_32, _S4_32 = (np.float32(v) for v in (_S1, _S2, _S3, _S4))
_C1_32, _C2_32, _C3_32 = (np.float32(v) for v in (_C1, _C2, _C3))


@njit(inline="always", **TRIG_OPTS)
def sin_cos_f32(x):
    """``(sin x, cos x)`` in float32 for a float32 ``|x| ≤ 8π`` (a heading already wrapped to
    ``(-π, π]`` in float64), branch free: the reduction by ``π/2`` in three float32 parts
    (exact products for ``|q| < 16``), the sine and cosine kernels truncated to float32
    accuracy (degree 9 and 8); within 2 float32 ulp of the float64 values (1.8 measured)."""
    q = np.floor(x * _TWO_OVER_PI_32 + _HALF_32)
    r = ((x - q * _P1_32) - q * _P2_32) - q * _P3_32
    z = r * r
    s = r + r * z * (_S1_32 + z * (_S2_32 + z * (_S3_32 + z * _S4_32)))
    c = _ONE_32 - _HALF_32 * z + z * z * (_C1_32 + z * (_C2_32 + z * _C3_32))
    m = q - _FOUR_32 * np.floor(_QUARTER_32 * q)
    swap = (m == _ONE_32) | (m == np.float32(3.0))
    sn = c if swap else s
    cs = s if swap else c
    sn = -sn if m >= np.float32(2.0) else sn
    cs = -cs if (m == _ONE_32) | (m == np.float32(2.0)) else cs
    return sn, cs


_AT32 = tuple(np.float32(v) for v in (_AT0, _AT1, _AT2, _AT3, _AT4, _AT5, _AT6))
_ATANHI_0_32, _ATANHI_1_32 = np.float32(_ATANHI_0), np.float32(_ATANHI_1)
_PIO2_32 = np.float32(np.pi / 2)
_PI_32 = np.float32(np.pi)
_TWO_PI_32 = np.float32(2 * np.pi)
_INV_TWO_PI_32 = np.float32(1 / (2 * np.pi))


@njit(inline="always", **TRIG_OPTS)
def atan2_f32(y, x):
    """:func:`atan2` in float32 (the same reductions, the odd kernel truncated to degree 13),
    within 2.5 float32 ulp of the float64 value (2.2 measured); NaN for a NaN argument."""
    ax = abs(x)
    ay = abs(y)
    big = max(ax, ay)
    small = min(ax, ay)
    t = small / big if big > _ZERO_32 else small
    mid = t >= np.float32(0.4375)
    top = t >= np.float32(0.6875)
    c = _ONE_32 if top else _HALF_32
    num = t - c if mid else t
    den = _ONE_32 + c * t if mid else _ONE_32
    u = num / den
    hi = _ATANHI_1_32 if top else _ATANHI_0_32
    z = u * u
    p = z * (_AT32[0] + z * (_AT32[1] + z * (_AT32[2] + z * (_AT32[3] + z * (
        _AT32[4] + z * (_AT32[5] + z * _AT32[6]))))))
    a = u - u * p
    a = hi + a if mid else a
    a = _PIO2_32 - a if ay > ax else a
    a = _PI_32 - a if x < _ZERO_32 else a
    a = -a if y < _ZERO_32 else a
    return x + y if (x != x) | (y != y) else a


@njit(inline="always", **TRIG_OPTS)
def wrap_angle_f32(a):
    """:func:`wrap_angle` in float32 (for ``|a|`` of a few ``π``)."""
    r = _PI_32 - a
    q = np.floor(r * _INV_TWO_PI_32)
    m = r - q * _TWO_PI_32
    down = (m > _TWO_PI_32) | ((m == _TWO_PI_32) & (r >= _ZERO_32))
    m = m + _TWO_PI_32 if m < _ZERO_32 else (m - _TWO_PI_32 if down else m)
    return _PI_32 - m
