"""What numba emits for the pair loop of the vectorised cell-list kernel
(:func:`uavswarm.kernels.vector._pairs_buffer`): compiles it standalone (float64 and float32,
the paper's 8-edge schedule) and counts the vector and scalar instructions of interest in the
generated assembly, then times it per candidate slot.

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
from uavswarm.kernels.vector import _VEC_OPTS, _pairs_buffer

PATTERNS = {
    "packed sqrt (ymm)": r"vsqrtp[sd]\s+%ymm", "packed sqrt (zmm)": r"vsqrtp[sd]\s+%zmm",
    "packed div (ymm)": r"vdivp[sd]\s+%ymm", "packed div (zmm)": r"vdivp[sd]\s+%zmm",
    "scalar sqrt": r"vsqrts[sd]", "scalar div": r"vdivs[sd]", "gathers": r"vgather",
    "packed compares": r"vcmp\w*p[sd]", "blends/masked moves": r"vblendvp[sd]|vblendmp[sd]",
    "ymm operands": r"%ymm", "zmm operands": r"%zmm",
}


@njit(**{**_VEC_OPTS, "cache": False})
def _loop(xi, yi, ti, nt, bx, by, bfx, bfy, bmn, e, a, b, d0, reps):
    s = d0 - d0
    one = d0 / d0  # of d0's dtype, as in the kernels
    inv_d0 = one / d0
    for _ in range(reps):
        fx, _fy = _pairs_buffer(xi, yi, ti, nt, bx, by, bfx, bfy, bmn, e, a, b, d0, inv_d0,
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


if __name__ == "__main__":
    main()
