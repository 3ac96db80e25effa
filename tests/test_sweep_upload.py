"""What `sweep --scheduler` ships for plug-ins (no cluster): the files, the package archive,
the worker-side import and its one-line report; entry-point plug-ins advertised twice."""

from __future__ import annotations

import sys
import uuid
import zipfile
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import pytest

from uavswarm.config import plugins as P
from uavswarm.sweep import SweepError
from uavswarm.sweep.upload import (
    failure_line,
    import_plugins,
    plugin_uploads,
    refresh,
    zip_package,
)


@pytest.fixture
def user_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[dict[str, str]]:
    """A single-file module and a package (registering nothing) on a temporary import path,
    under fresh names; the plug-in list is emptied for the test and restored after."""
    tag = uuid.uuid4().hex[:8]
    d = tmp_path / "user"
    (d / f"pkg_{tag}" / "sub").mkdir(parents=True)
    (d / f"mod_{tag}.py").write_text("VALUE = 1\n")
    (d / f"pkg_{tag}" / "__init__.py").write_text("")
    (d / f"pkg_{tag}" / "sub" / "__init__.py").write_text("")
    (d / f"pkg_{tag}" / "sub" / "leaf.py").write_text("VALUE = 2\n")
    (d / f"pkg_{tag}" / "data.toml").write_text("x = 1\n")
    (d / f"pkg_{tag}" / "__pycache__").mkdir()
    (d / f"pkg_{tag}" / "__pycache__" / "junk.pyc").write_bytes(b"\0")
    (d / f"pkg_{tag}" / ".hidden").write_text("secret\n")
    monkeypatch.syspath_prepend(str(d))
    monkeypatch.setattr(P, "_loaded", [])
    names = {"dir": str(d), "mod": f"mod_{tag}", "pkg": f"pkg_{tag}",
             "leaf": f"pkg_{tag}.sub.leaf"}
    yield names
    for k in list(sys.modules):
        if k.startswith((names["mod"], names["pkg"])):
            del sys.modules[k]


def test_zip_package_holds_the_package_and_no_byte_code(user_dir, tmp_path: Path) -> None:
    into = tmp_path / "into"
    into.mkdir()
    pkg = Path(user_dir["dir"]) / user_dir["pkg"]
    z = zip_package(pkg, into)
    assert z.parent == into and z.name.startswith(f"{user_dir['pkg']}-") and z.suffix == ".zip"
    p = user_dir["pkg"]
    assert sorted(zipfile.ZipFile(z).namelist()) == sorted(
        [f"{p}/__init__.py", f"{p}/data.toml", f"{p}/sub/__init__.py", f"{p}/sub/leaf.py"])
    assert zip_package(pkg, into) == z  # same contents, same name
    (pkg / "sub" / "leaf.py").write_text("VALUE = 3\n")
    assert zip_package(pkg, into) != z  # an edited plug-in comes as a new archive


def test_plugin_uploads(user_dir, tmp_path: Path) -> None:
    names = [user_dir["mod"], user_dir["leaf"], f"{user_dir['pkg']}.sub", "json",
             "uavswarm.sim.summary", "numpy"]
    for n in names:
        __import__(n)
    files, archives = plugin_uploads(names, tmp_path)
    assert files[0] == (Path(user_dir["dir"]) / f"{user_dir['mod']}.py").resolve()
    assert len(files) == 2 and files[1].parent == tmp_path  # one archive for the package
    assert archives == {user_dir["pkg"]: files[1].name}
    # nothing was written beside the user's files
    assert sorted(p.name for p in Path(user_dir["dir"]).iterdir()) == sorted(
        [f"{user_dir['mod']}.py", user_dir["pkg"]])


def test_plugin_uploads_refuses_what_it_cannot_ship(monkeypatch: pytest.MonkeyPatch) -> None:
    fake = SimpleNamespace(__spec__=None)
    monkeypatch.setitem(sys.modules, "no_source_xyz", fake)
    with pytest.raises(SweepError, match="'no_source_xyz' has no source file"):
        plugin_uploads(["no_source_xyz"], Path("."))


def test_import_plugins_on_a_worker(user_dir, tmp_path: Path) -> None:
    assert import_plugins([user_dir["mod"], user_dir["leaf"]], {}) == {}
    assert P.loaded() == [user_dir["mod"], user_dir["leaf"]]
    errors = import_plugins(["no_such_plugin_xyz", user_dir["mod"]], {})
    assert errors == {"no_such_plugin_xyz": "plugin 'no_such_plugin_xyz': "
                      "ModuleNotFoundError: No module named 'no_such_plugin_xyz'"}


def test_refresh_reloads_a_module_from_an_older_archive(user_dir, tmp_path: Path) -> None:
    mod = __import__(user_dir["mod"])
    (Path(user_dir["dir"]) / f"{user_dir['mod']}.py").write_text("VALUE = 55\n")
    refresh(user_dir["mod"], str(Path(user_dir["dir"]) / "x.py"))  # not from there: reload
    assert sys.modules[user_dir["mod"]].VALUE == 55 and sys.modules[user_dir["mod"]] is mod
    (Path(user_dir["dir"]) / f"{user_dir['mod']}.py").write_text("VALUE = 666\n")
    refresh(user_dir["mod"], user_dir["dir"])  # from there already: kept
    assert mod.VALUE == 55
    refresh("not_imported_xyz", user_dir["dir"])  # nothing to do


def test_failure_line() -> None:
    assert failure_line({"tcp://a": {}, "tcp://b": {}}) == ""
    line = failure_line({"tcp://a": {}, "tcp://c": {"p": "plugin 'p': E: x"},
                         "tcp://b": {"p": "plugin 'p': E: x"},
                         "tcp://d": ModuleNotFoundError("No module named 'uavswarm'")})
    assert "\n" not in line
    assert line.startswith("plug-ins do not import on 3 of 4 workers: ")
    assert "tcp://b, tcp://c: plugin 'p': E: x" in line
    assert ("tcp://d: cannot run the plug-in check: ModuleNotFoundError: No module named "
            "'uavswarm'") in line
    assert "tcp://a" not in line


def test_entry_point_advertised_twice_is_imported_once(user_dir, monkeypatch) -> None:
    """Two distributions (or one seen twice on the path) advertising one plug-in module: it is
    imported once and listed once; the duplicate is not an error."""
    ep = SimpleNamespace(value=f"{user_dir['mod']}:register", name="x")
    seen: list[str] = []

    def fake_entry_points(group: str) -> list[SimpleNamespace]:
        seen.append(group)
        return [ep, SimpleNamespace(value=user_dir["mod"], name="y")]

    monkeypatch.setattr(P, "entry_points", fake_entry_points)
    assert P.load_entry_points() == [user_dir["mod"]]
    assert P.load_for_cli([user_dir["mod"]]) == [user_dir["mod"]]
    assert seen == [P.ENTRY_POINT_GROUP] * 2
