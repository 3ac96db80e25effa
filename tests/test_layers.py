"""Architecture checks: the layer rule, no import circles, no private names across modules, the
size limits, a light public API, and the pair law written once.

The layers are read from ``[tool.importlinter]`` in pyproject.toml (the contract CI runs with
``lint-imports``); this test applies the same list to every import statement of the package,
the ones inside functions included, and adds what the contract does not check: circles inside a
package and imports of ``_private`` names from another module.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import tomllib
from functools import cache
from pathlib import Path

import uavswarm
from uavswarm import fields, kernels

SRC = Path(uavswarm.__file__).resolve().parent
ROOT = SRC.parent.parent
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80


def _layers() -> list[list[str]]:
    """The contract's layers, top first, each a list of independent siblings."""
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (contract,) = [c for c in conf["contracts"] if c["type"] == "layers"]
    return [[s.strip() for s in re.split(r"[|:]", layer)] for layer in contract["layers"]]


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in SRC.rglob("*.py")}


def _is_package(mod: str) -> bool:
    return MODULES[mod].name == "__init__.py"


@cache
def _imports(mod: str) -> list[tuple[str, str | None, int]]:
    """``(target module, imported name or None, line)`` of every import in ``mod`` (inside
    functions too); ``from pkg import sub`` with ``sub`` a module targets ``pkg.sub``."""
    out: list[tuple[str, str | None, int]] = []
    pkg = mod if _is_package(mod) else mod.rpartition(".")[0]
    for node in ast.walk(ast.parse(MODULES[mod].read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names
                    if a.name.split(".")[0] == "uavswarm"]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            if base.split(".")[0] != "uavswarm":
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                out.append((sub, None, node.lineno) if sub in MODULES
                           else (base, a.name, node.lineno))
    return out


def _component(mod: str) -> str:
    return mod.split(".")[1]


def test_every_module_is_in_a_layer():
    listed = {s for layer in _layers() for s in layer}
    unlisted = sorted({_component(m) for m in MODULES if m != "uavswarm"} - listed)
    assert not unlisted, f"modules in no layer of [tool.importlinter]: {unlisted}"
    assert len(MODULES) > 100


def test_no_import_runs_up_or_across_a_layer():
    rank = {s: i for i, layer in enumerate(_layers()) for s in layer}
    bad = []
    for mod in MODULES:
        if mod == "uavswarm":
            continue  # the public API: resolves its names lazily, above every layer
        for target, _, line in _imports(mod):
            if target == "uavswarm":
                bad.append(f"{mod}:{line} imports the package root (import the module itself)")
                continue
            a, b = _component(mod), _component(target)
            if a != b and rank[b] <= rank[a]:
                bad.append(f"{mod}:{line} -> {target} ({a} may import only layers below it)")
    assert not bad, "\n".join(bad)


def test_no_import_circle_even_inside_a_package():
    graph = {m: {t for t, _, _ in _imports(m) if t in MODULES and t != m}
             for m in MODULES if m != "uavswarm"}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                circles.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in graph:
        if v not in index:
            visit(v)
    assert not circles, f"import circles: {circles}"


def test_no_private_name_is_imported_from_another_module():
    bad = [f"{mod}:{line} imports {name} from {target}"
           for mod in MODULES for target, name, line in _imports(mod)
           if name is not None and name.startswith("_") and not name.startswith("__")]
    assert not bad, "\n".join(bad)


def test_module_and_function_sizes():
    long_modules, long_functions = [], []
    for mod, path in MODULES.items():
        text = path.read_text()
        if (n := len(text.splitlines())) > MAX_MODULE_LINES:
            long_modules.append(f"{mod} ({n} lines)")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = (node.end_lineno or node.lineno) - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long_functions.append(f"{mod}.{node.name} ({n} lines)")
    assert not long_modules, f"modules over {MAX_MODULE_LINES} lines: {long_modules}"
    assert not long_functions, f"functions over {MAX_FUNCTION_LINES} lines: {long_functions}"


def test_no_prefix_families_in_the_package_root():
    flat = sorted(p.stem for p in SRC.glob("*.py") if p.stem != "__init__")
    prefixes = {}
    for stem in flat:
        prefixes.setdefault(stem.split("_")[0], []).append(stem)
    families = {k: v for k, v in prefixes.items() if len(v) > 1}
    assert not families, f"prefix families in src/uavswarm: {families}"
    assert not [s for s in flat if s.endswith(("_cli", "_spec", "_store", "_tasks"))]


def test_public_api_resolves_and_importing_it_loads_nothing():
    missing = [n for n in uavswarm.__all__ if not hasattr(uavswarm, n)]
    assert not missing, missing
    code = ("import sys, uavswarm; print(sorted(m for m in sys.modules "
            "if m.startswith('uavswarm')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "['uavswarm', 'uavswarm.version']"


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


def test_version_answers_before_typer_or_numpy_load():
    # the CPU time is measured in benchmarks/bench_startup.py; here: what it loads
    code = ("import sys; sys.argv = ['uavswarm', '--version']; from uavswarm.cli import main; "
            "main(); print(sorted({m.split('.')[0] for m in sys.modules} & "
            "{'numpy', 'scipy', 'typer', 'rich', 'pydantic', 'numba'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out[0].startswith("uavswarm ") and out[1] == "[]", out
