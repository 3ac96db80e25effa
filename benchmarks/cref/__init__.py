"""The plain C reference cell list (``celllist.c``), compiled on first use with the system C
compiler (``cc -O3 -march=native -fopenmp``) into ``~/.cache/uavswarm-bench`` and called through
:mod:`ctypes`.  :func:`load` returns ``None`` with the reason when no compiler is found."""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).with_name("celllist.c")
FLAGS = ["-O3", "-march=native", "-fopenmp", "-shared", "-fPIC"]


class CellListC:
    """``repulsion(p (N, 2), edges, a, b) -> (N, 2)`` of the C reference."""

    def __init__(self, lib: ctypes.CDLL, compiler: str) -> None:
        self.compiler = compiler
        self._fn = lib.repulsion_celllist
        dp = ctypes.POINTER(ctypes.c_double)
        self._fn.argtypes = [dp, ctypes.c_long, dp, dp, dp, ctypes.c_long, dp]
        self._fn.restype = None

    def repulsion(self, p: np.ndarray, edges: np.ndarray, a: np.ndarray, b: np.ndarray
                  ) -> np.ndarray:
        p = np.ascontiguousarray(p, dtype=np.float64)
        e, aa, bb = (np.ascontiguousarray(v, dtype=np.float64) for v in (edges, a, b))
        out = np.empty_like(p)

        def ptr(x: np.ndarray) -> ctypes._Pointer:
            return x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))

        self._fn(ptr(p), p.shape[0], ptr(e), ptr(aa), ptr(bb), e.size, ptr(out))
        return out


def load() -> tuple[CellListC | None, str]:
    """The compiled reference and a description (compiler, flags), or ``(None, reason)``."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None, "no C compiler (cc/gcc) on PATH"
    src = SOURCE.read_bytes()
    tag = hashlib.sha1(src + " ".join([cc, *FLAGS]).encode()).hexdigest()[:12]
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "uavswarm-bench"
    lib = cache / f"celllist-{tag}.so"
    if not lib.exists():
        cache.mkdir(parents=True, exist_ok=True)
        tmp = lib.with_suffix(".so.tmp")
        res = subprocess.run([cc, *FLAGS, str(SOURCE), "-o", str(tmp), "-lm"],
                             capture_output=True, text=True)
        if res.returncode != 0:
            return None, f"{cc} failed: {res.stderr.strip()[:200]}"
        tmp.replace(lib)
    version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
    desc = f"{version.splitlines()[0] if version else cc} {' '.join(FLAGS[:3])}"
    return CellListC(ctypes.CDLL(str(lib)), desc), desc
