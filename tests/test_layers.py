"""Architecture checks: the core imports no engine or edge module; the pair law is written once."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import uavswarm
from uavswarm import fields, kernels

SRC = Path(uavswarm.__file__).resolve().parent
CORE = ["fields", "reaching", "models", "plants.__init__", "pairs", "metrics.__init__",
        "metrics.series", "stability", "registry", "sensing", "faults", "resilience",
        *[f"{pkg}.{p.stem}" for pkg in ("control", "kernels", "vehicles")
          for p in (SRC / pkg).glob("*.py")]]
FORBIDDEN = {"sim", "config", "io", "sweep", "cli", "studies", "viz", "rl"}


def _imports(path: Path) -> set[str]:
    """Every ``uavswarm.X`` module imported anywhere in ``path`` (also inside functions)."""
    mods: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            mods.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            mods.add(node.module)
            if node.module == "uavswarm":
                mods.update(f"uavswarm.{a.name}" for a in node.names)
    return {m.split(".", 2)[1] for m in mods if m.startswith("uavswarm.")}


def test_core_imports_no_engine_or_edge_module():
    bad = {}
    for mod in CORE:
        path = SRC / (mod.replace(".", "/") + ".py")
        hit = _imports(path) & FORBIDDEN
        if hit:
            bad[mod] = sorted(hit)
    assert not bad, f"core modules importing engine/edge modules: {bad}"
    assert {"control.cruise", "kernels.celllist"} <= set(CORE) and len(CORE) > 16


def test_pair_law_is_written_once():
    # the compiled kernels use the very function the NumPy code calls
    assert kernels.common.pair_law.py_func is fields.pair_weight
    pattern = re.compile(r"\(\s*inv\w*\s*-\s*(inv_d0|1\.0\s*/\s*d0)\s*\)|"
                         r"khatib_f\([^)]*\)\s*/\s*d|\binv\s*\*\s*inv\s*\*\s*inv\b")
    hits = [f"{p.relative_to(SRC)}:{i}" for p in SRC.rglob("*.py")
            for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert hits == ["fields.py:" + str(_line_of("return eta * (inv_d - inv_d0)"))], hits


def _line_of(text: str) -> int:
    lines = (SRC / "fields.py").read_text().splitlines()
    return next(i for i, line in enumerate(lines, 1) if text in line)
