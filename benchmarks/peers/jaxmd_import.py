"""Import jax-md's ``space``, ``partition`` and ``smap`` modules without running the package's
``__init__`` (which pulls in its heavy optional dependencies: jax-md 0.2.29 is installed with
``--no-deps``).  A bare package module stands in for ``jax_md`` so the three modules (and the
small ``util`` / ``dataclasses`` they import) load from the installed files; ``jraph`` (imported
by ``partition`` only for its graph output format, which we do not use) and ``absl.logging``
(its warnings) get small stand-ins where they are absent."""

from __future__ import annotations

import importlib
import importlib.util
import sys
import types
from typing import Any


def load_jaxmd() -> tuple[Any, Any, Any, str]:
    """``(space, partition, smap, version)``; raises ``ImportError`` if jax or jax-md is absent."""
    import jax  # noqa: F401  (ImportError when the extra is not installed)

    if not getattr(sys.modules.get("jax_md"), "_bare", False):
        spec = importlib.util.find_spec("jax_md")
        if spec is None or not spec.submodule_search_locations:
            raise ImportError("jax-md is not installed (make bench-extra)")
        pkg = types.ModuleType("jax_md")
        pkg.__path__ = list(spec.submodule_search_locations)
        pkg._bare = True
        sys.modules["jax_md"] = pkg
    if "jraph" not in sys.modules and importlib.util.find_spec("jraph") is None:
        jraph = types.ModuleType("jraph")
        jraph.GraphsTuple = type("GraphsTuple", (), {})
        sys.modules["jraph"] = jraph
    if "absl" not in sys.modules and importlib.util.find_spec("absl") is None:
        import logging

        absl = types.ModuleType("absl")
        absl.logging = logging.getLogger("jax_md")
        sys.modules["absl"] = absl
        sys.modules["absl.logging"] = absl.logging
    space = importlib.import_module("jax_md.space")
    partition = importlib.import_module("jax_md.partition")
    smap = importlib.import_module("jax_md.smap")
    from importlib.metadata import version

    return space, partition, smap, version("jax-md")
