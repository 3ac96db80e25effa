"""Registry: a module executed again (reload, re-import, Dask's upload_file) re-registers its
entries silently; another object under a taken name is still refused."""

from __future__ import annotations

import importlib
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

from uavswarm.registry import Registry

HOST = """
from dataclasses import dataclass
from uavswarm.registry import Registry

@dataclass
class Thing:
    value: int

things = Registry("thing")
"""


@pytest.fixture
def modules(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[str, str]]:
    """Unique module names on a temporary import path; each test writes their source."""
    tag = uuid.uuid4().hex[:8]
    names = {k: f"reg_{k}_{tag}" for k in ("host", "plugin", "other")}
    (tmp_path / f"{names['host']}.py").write_text(HOST)
    monkeypatch.syspath_prepend(str(tmp_path))
    names["dir"] = str(tmp_path)
    yield names
    for k in ("host", "plugin", "other"):
        sys.modules.pop(names[k], None)


def write(modules: dict[str, str], key: str, body: str) -> None:
    text = f"from {modules['host']} import Thing, things\n" + body
    (Path(modules["dir"]) / f"{modules[key]}.py").write_text(text)
    importlib.invalidate_caches()


def host(modules: dict[str, str]):
    return importlib.import_module(modules["host"])


PLUGIN = """
@things.register("f")
def f():
    return 1

@things.register("k")
class K:
    pass

things.register("inst", Thing(1))
"""


def test_reload_replaces_functions_classes_and_instances(modules) -> None:
    write(modules, "plugin", PLUGIN)
    mod = importlib.import_module(modules["plugin"])
    things = host(modules).things
    first = {n: things[n] for n in ("f", "k", "inst")}
    mod = importlib.reload(mod)  # what Dask's upload_file does after importing
    assert things["f"] is mod.f and things["f"] is not first["f"]
    assert things["k"] is mod.K and things["k"] is not first["k"]
    assert things["inst"] is not first["inst"] and things["inst"] == first["inst"]
    assert things.names() == ["f", "inst", "k"]


def test_reload_of_a_module_aliasing_another_modules_objects(modules) -> None:
    write(modules, "plugin", PLUGIN)
    mod = importlib.import_module(modules["plugin"])
    write(modules, "other", f"from {modules['plugin']} import f\n"
                            'things.register("alias_f", f)\n'
                            'things.register("alias_inst", things["inst"])\n')
    other = importlib.import_module(modules["other"])
    importlib.reload(other)  # the same objects, registered again by the re-executed module
    things = host(modules).things
    assert things["alias_f"] is mod.f and things["alias_inst"] is things["inst"]
    # registered by yet another module: refused
    with pytest.raises(ValueError, match="thing 'alias_f' is already registered"):
        things.register("alias_f", mod.f)


def test_import_again_after_removal_replaces(modules) -> None:
    write(modules, "plugin", PLUGIN)
    importlib.import_module(modules["plugin"])
    del sys.modules[modules["plugin"]]
    mod = importlib.import_module(modules["plugin"])
    assert host(modules).things["f"] is mod.f


def test_edited_module_reloads_new_code(modules) -> None:
    write(modules, "plugin", PLUGIN)
    mod = importlib.import_module(modules["plugin"])
    write(modules, "plugin", PLUGIN.replace("return 1", "return 22").replace("Thing(1)",
                                                                              "Thing(22)"))
    sys.modules.pop(modules["plugin"])
    mod = importlib.import_module(modules["plugin"])
    things = host(modules).things
    assert things["f"]() == 22 and things["inst"].value == 22 and things["f"] is mod.f


def test_another_function_under_a_taken_name_is_refused(modules) -> None:
    write(modules, "plugin", PLUGIN)
    importlib.import_module(modules["plugin"])
    write(modules, "other", '@things.register("f")\ndef g():\n    return 3\n')
    with pytest.raises(ValueError, match="thing 'f' is already registered"):
        importlib.import_module(modules["other"])
    # the same qualified name from another module is another function too
    write(modules, "other", '@things.register("f")\ndef f():\n    return 3\n')
    sys.modules.pop(modules["other"], None)
    with pytest.raises(ValueError, match="thing 'f' is already registered"):
        importlib.import_module(modules["other"])
    assert host(modules).things["f"]() == 1


def test_another_module_instance_under_a_taken_name_is_refused(modules) -> None:
    write(modules, "plugin", PLUGIN)
    importlib.import_module(modules["plugin"])
    write(modules, "other", 'things.register("inst", Thing(5))\n')
    with pytest.raises(ValueError, match="thing 'inst' is already registered"):
        importlib.import_module(modules["other"])
    assert host(modules).things["inst"].value == 1


def test_twice_in_one_execution_is_refused(modules) -> None:
    write(modules, "plugin", 'things.register("a", Thing(1))\nthings.register("a", Thing(2))\n')
    with pytest.raises(ValueError, match="thing 'a' is already registered"):
        importlib.import_module(modules["plugin"])
    write(modules, "other", '@things.register("b")\ndef b():\n    pass\n'
                            'things.register("b", b)\n')
    with pytest.raises(ValueError, match="thing 'b' is already registered"):
        importlib.import_module(modules["other"])


def test_the_same_object_again_and_other_kinds_are_refused() -> None:
    reg: Registry[object] = Registry("thing")

    def law() -> int:
        return 1

    reg.register("law", law)
    with pytest.raises(ValueError, match="thing 'law' is already registered"):
        reg.register("law", law)  # one object, registered twice: not a re-import
    reg.register("one", abs)
    with pytest.raises(ValueError, match="already registered"):
        reg.register("one", abs)
    with pytest.raises(ValueError, match="already registered"):
        reg.register("one", len)  # another builtin
    with pytest.raises(ValueError, match="already registered"):
        reg.register("one", law)  # another kind of object
    # closures of one factory share a qualified name; a second one within this module's one
    # execution is refused
    def factory(k: int):
        return lambda: k

    reg.register("c", factory(1))
    with pytest.raises(ValueError, match="already registered"):
        reg.register("c", factory(2))
    assert reg["one"] is abs and reg["law"] is law


def test_make_registry_rewraps_on_reload(modules) -> None:
    (Path(modules["dir"]) / f"{modules['host']}.py").write_text(
        HOST + "wrapped = Registry('wrapped', make=lambda name, obj, **kw: (name, obj, kw))\n")
    importlib.invalidate_caches()
    body = (f"from {modules['host']} import wrapped\n"
            "@wrapped.register('w', scale=2)\ndef w():\n    return 1\n")
    (Path(modules["dir"]) / f"{modules['plugin']}.py").write_text(body)
    importlib.invalidate_caches()
    mod = importlib.import_module(modules["plugin"])
    mod = importlib.reload(mod)
    assert host(modules).wrapped["w"] == ("w", mod.w, {"scale": 2})
