"""What numba emits for the pair loop of the vectorised cell-list kernel
(:func:`uavswarm.kernels.vector.pairs_buffer`): compiles it standalone (float64 and float32,
the paper's 8-edge schedule) and counts the vector and scalar instructions of interest in the
generated assembly, then times it per candidate slot.  Then the same counts for the lane
kernels of batches of small swarms (:mod:`uavswarm.kernels.lanes`: the control sample and the
unicycle RK4, compiled serially and uncached so their assembly can be read) -- packed square
roots, divisions and compares are the vectorised pair and law loops; the scalar ones left are
the fix-up passes and loop remainders.

    .venv/bin/python -m benchmarks.inspect_simd [--dump DIR]
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

import numpy as np
from numba import njit

from uavswarm.fields import make_schedule
from uavswarm.kernels.vector import VEC_OPTS, pairs_buffer

PATTERNS = {
    "packed sqrt (ymm)": r"vsqrtp[sd]\s+%ymm", "packed sqrt (zmm)": r"vsqrtp[sd]\s+%zmm",
    "packed div (ymm)": r"vdivp[sd]\s+%ymm", "packed div (zmm)": r"vdivp[sd]\s+%zmm",
    "scalar sqrt": r"vsqrts[sd]", "scalar div": r"vdivs[sd]", "gathers": r"vgather",
    "packed compares": r"vcmp\w*p[sd]", "blends/masked moves": r"vblendvp[sd]|vblendmp[sd]",
    "packed round (floor)": r"vroundp[sd]", "libm references": r"\$(sin|cos|sincos|atan2|fmod)f?\b",
    "ymm operands": r"%ymm", "zmm operands": r"%zmm",
}


@njit(**{**VEC_OPTS, "cache": False})
def _loop(xi, yi, ti, nt, bx, by, bfx, bfy, bmn, e, a, b, d0, reps):
    s = d0 - d0
    one = d0 / d0  # of d0's dtype, as in the kernels
    inv_d0 = one / d0
    for _ in range(reps):
        fx, _fy = pairs_buffer(xi, yi, ti, nt, bx, by, bfx, bfy, bmn, e, a, b, d0, inv_d0,
                               one, s)
        s += fx
    return s


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dump", type=Path, default=None, help="write the assembly here")
    args = ap.parse_args(argv)
    sch = make_schedule("segmented")
    for dt in (np.float64, np.float32):
        size = 112
        rng = np.random.default_rng(0)
        bx, by = (rng.uniform(0, 20, size).astype(dt) for _ in range(2))
        z = [np.zeros(size, dt) for _ in range(2)] + [np.full(size, np.inf, dt)]
        tup = [tuple(dt(v) for v in x) for x in (sch.edges, sch.a, sch.b)]
        call = (dt(10.0), dt(10.0), 3, size - 5, bx, by, *z, *tup, dt(sch.d0))
        _loop(*call, 1)
        reps = 20000
        t0 = time.process_time()
        _loop(*call, reps)
        ns = (time.process_time() - t0) / (reps * size) * 1e9
        asm = next(iter(_loop.inspect_asm().values())) if len(_loop.signatures) == 1 else \
            _loop.inspect_asm(_loop.signatures[-1])
        counts = {k: len(re.findall(v, asm)) for k, v in PATTERNS.items()}
        print(f"{np.dtype(dt).name}: {ns:.2f} ns per candidate slot (CPU time, one thread); "
              + ", ".join(f"{k} {v}" for k, v in counts.items()))
        if args.dump:
            args.dump.mkdir(parents=True, exist_ok=True)
            (args.dump / f"pairs_buffer_{np.dtype(dt).name}.s").write_text(asm)
    _lane_kernels(sch, args.dump)


def _lane_kernels(sch, dump: Path | None) -> None:
    """Instruction counts of the lane kernels, compiled serially without the cache."""
    from uavswarm.kernels import lanes, unicycle
    from uavswarm.kernels.trig import TRIG_OPTS

    opts = {**TRIG_OPTS, "cache": False}
    b_n, n = 2 * lanes.LANES, 20
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(0, 20, (b_n, n, 2)), rng.uniform(-3, 3, (b_n, n, 1))], -1)
    for dt in (np.float64, np.float32):
        block = njit(**opts)(lanes.sample_block.py_func)
        laws = njit(**opts)((lanes.laws_f64 if dt == np.float64 else lanes.laws_f32).py_func)
        outs = [np.empty((b_n, n, 2)) for _ in range(3)] + [np.empty((b_n, n)) for _ in range(2)]
        outs += [np.empty((b_n, n), bool), np.empty(b_n)]
        block(0, x[..., :2], x[..., 2], np.zeros((b_n, n)), np.zeros((b_n, n), bool),
              tuple(dt(v) for v in sch.edges), tuple(dt(v) for v in sch.a), None, dt(sch.d0),
              np.empty(0, dt) if dt == np.float32 else None, np.zeros(2), 0.01, 5.0, 2.0, 5.0,
              np.pi / 2, False, 1e-3, 0.05, *outs, laws)
        for name, fn in (("block (load, pair pass, store)", block), ("laws", laws)):
            asm = next(iter(fn.inspect_asm().values()))
            counts = {k: len(re.findall(v, asm)) for k, v in PATTERNS.items()}
            print(f"lanes {name}, {np.dtype(dt).name}: "
                  + ", ".join(f"{k} {v}" for k, v in counts.items()))
            if dump:
                (dump / f"lanes_{name.split()[0]}_{np.dtype(dt).name}.s").write_text(asm)
    rk4 = njit(**opts)(unicycle.unicycle_rk4_lanes.py_func)
    xc = np.ascontiguousarray(x)
    rk4(xc, np.ones((b_n, n, 2)), np.zeros((b_n, n, 2)), 0.0125, 4, np.empty_like(xc))
    asm = next(iter(rk4.inspect_asm().values()))
    counts = {k: len(re.findall(v, asm)) for k, v in PATTERNS.items()}
    print("unicycle.unicycle_rk4_lanes: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if dump:
        (dump / "unicycle_rk4_lanes.s").write_text(asm)


if __name__ == "__main__":
    main()
