"""How the OpenMP wait policy changes the fixed cost of the compiled backends' parallel calls.

``uavswarm.kernels`` sets ``OMP_WAIT_POLICY=PASSIVE`` unless the user set it (spinning threads
cost tens of ms per call on a shared machine).  This runs the same calls in a fresh subprocess
under each policy and prints ms per repulsion + minimum distance:

    .venv/bin/python -m benchmarks.bench_omp_wait
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

from benchmarks.common import print_table

CASES = [(1, 20), (1000, 20), (1, 1000), (1, 10_000)]

_CHILD = """
import json, sys, numpy as np
from benchmarks.common import timeit
from uavswarm.fields import make_schedule
from uavswarm.pairs import backends
sch = make_schedule("segmented")
out = {}
for b, n in json.loads(sys.argv[1]):
    p = np.random.default_rng(0).uniform(0, 2.5 * np.sqrt(n), (b, n, 2))
    for name in ("compiled_allpairs", "celllist"):
        if name == "compiled_allpairs" and b * n * n > 1e7:
            continue
        be = backends[name]
        t = timeit(lambda: (be.repulsion(p, sch), be.min_distance(p)), 50)
        out[f"{name} B={b} N={n}"] = t["wall_s"] * 1e3
print(json.dumps(out))
"""


def run() -> dict[str, dict[str, float]]:
    res = {}
    for policy in ("PASSIVE", "ACTIVE"):
        env = {**os.environ, "OMP_WAIT_POLICY": policy}
        proc = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(CASES)], env=env,
                              capture_output=True, text=True, check=True)
        res[policy] = json.loads(proc.stdout.strip().splitlines()[-1])
    keys = list(res["PASSIVE"])
    print_table("ms per repulsion + min distance, by OMP_WAIT_POLICY (fresh process each)",
                ["case", "PASSIVE (default)", "ACTIVE", "PASSIVE / ACTIVE"],
                [[k, res["PASSIVE"][k], res["ACTIVE"][k], res["PASSIVE"][k] / res["ACTIVE"][k]]
                 for k in keys])
    return res


if __name__ == "__main__":
    run()
