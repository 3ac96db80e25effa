"""Property-based fuzzing of every input path (issue 13): generated bad scenario files, ``--set``
lists and sweep files, one strategy per defect class, must each give one clear error line --
never a traceback, never a second line, never a crash after writing, never a file under --out.

The loaders run in-process (fast: over a thousand examples in well under a minute); a sample
goes through the ``uavswarm`` command (typer's CliRunner), asserting exit code 2 and an --out
that was never created.
"""

from __future__ import annotations

import math
import string
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel
from typer.testing import CliRunner

from uavswarm.cli import app
from uavswarm.config import ConfigError, Scenario, load_scenario, schema_rows
from uavswarm.errors import MAX_LINE
from uavswarm.sweep.spec import parse_sweep


def leaf_annotations(model: type[BaseModel] = Scenario, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for name, f in model.model_fields.items():
        if isinstance(f.annotation, type) and issubclass(f.annotation, BaseModel):
            out.update(leaf_annotations(f.annotation, f"{prefix}{name}."))
        else:
            out[f"{prefix}{name}"] = f.annotation
    return out


FLOAT_KEYS = [k for k, a in leaf_annotations().items() if a in (float, float | None)]
INT_KEYS = ["n_agents", "seed", "field.n_segments", "time.n_sub", "time.record_every",
            "output.keep_every"]
BOOL_KEYS = ["cluster.v_nonneg", "output.plots"]
#: keys whose default is +inf: there inf means "no limit" (and must round-trip); nan/-inf do not
NO_LIMIT_KEYS = {k for k, d, _ in schema_rows() if d in ("inf", "`inf`", "math.inf")}
TABLES = ["initial", "field", "cruise", "cluster", "apf", "baseline", "mission", "time",
          "disturbance", "metrics", "output"]
MARKUP = ["[/x]", "[/]", "[red]evil", "[bold]", "[link=file:///etc]x[/link]", "[[/]]", "\\[x]"]


def fuzz(n: int) -> settings:
    """``n`` examples, no per-example deadline (a few examples parse megabyte values)."""
    return settings(max_examples=n, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])



def test_key_lists_follow_the_schema():
    keys = {k for k, _, _ in schema_rows()}
    assert set(FLOAT_KEYS) <= keys and set(INT_KEYS) <= keys and set(BOOL_KEYS) <= keys
    assert len(FLOAT_KEYS) >= 30  # every float key, from the schema itself
    assert {"apf.a_max", "cluster.v_rate_max"} <= NO_LIMIT_KEYS


def assert_one_line(msg: str) -> None:
    assert msg and "\n" not in msg and "\r" not in msg, repr(msg)
    assert len(msg) <= MAX_LINE + 120, len(msg)
    assert "Traceback" not in msg
    for internal in ("cruiseconfig", "CruiseConfig", "FieldConfig", "Scenario(", "SweepSpec"):
        assert internal not in msg, msg


def toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return str(v)


# ------------------------------------------------------------------------------ defect classes
nonfinite = st.sampled_from([math.nan, math.inf, -math.inf])
huge_int = st.integers(4301, 6000).map(lambda n: "1" + "0" * n)
deep = st.integers(100, 1500).flatmap(
    lambda n: st.sampled_from(["[" * n + "]" * n, "{a = " * n + "1" + "}" * n]))


def kv(key: str, value: str) -> str:
    """``key = value`` as a TOML line, ``key`` dotted (TOML's dotted keys)."""
    return f"{key} = {value}"


bad_assignments = st.one_of(
    # 3. NaN and ±inf in every float key (where the default is inf, inf means "no limit")
    st.tuples(st.sampled_from(FLOAT_KEYS), nonfinite).filter(
        lambda t: not (t[0] in NO_LIMIT_KEYS and t[1] == math.inf)).map(
        lambda t: (t[0], toml_value(t[1]))),
    st.tuples(st.sampled_from(["initial.center", "field.p_o"]), nonfinite).map(
        lambda t: (t[0], toml_value([t[1], 0.0]))),
    st.sampled_from(["nan", "inf", "-inf"]).map(
        lambda v: ("field.table", f"[[0.5, 1.0], [14.3, {v}]]")),
    st.sampled_from(["clrco", "exponential", "power"]).flatmap(lambda law: st.sampled_from(
        [("cruise.law_params", f'{{k = {v}}}') for v in ("nan", "inf", "-inf")])),
    st.sampled_from(["nan", "-inf"]).map(lambda v: ("baseline.params", f"{{a_max = {v}}}")),
    st.sampled_from(["true", '"2"', '"x"']).flatmap(lambda v: st.sampled_from(
        [("cruise.law_params", f"{{k = {v}}}"), ("baseline.params", f"{{damping = {v}}}")])),
    # 1. malformed values: huge integers, deep nesting, empty table
    st.tuples(st.sampled_from(INT_KEYS + FLOAT_KEYS), huge_int),
    st.tuples(st.sampled_from(["initial.center", "field.table", "name", "disturbance.gusts"]),
              deep),
    st.just(("field.table", "[]")),
    # overflow/division in placement, sizes that cannot fit (5.)
    st.tuples(st.just("initial.side"), st.sampled_from(["1e200", "1e308", "1e10"])),
    st.tuples(st.just("time.Tc"), st.sampled_from(["1e-7", "1e-9", "5e-324", "1e-12"])),
    st.tuples(st.just("time.duration"), st.sampled_from(["1e8", "1e12", "1e300"])),
    st.just(("n_agents", "10000000")),
    # 11. type punning and shapes
    st.tuples(st.sampled_from(INT_KEYS + FLOAT_KEYS), st.sampled_from(["true", "false"])),
    st.tuples(st.sampled_from(BOOL_KEYS), st.sampled_from(['"yes"', "1", "0", '"true"', "1.0"])),
    st.tuples(st.sampled_from(TABLES), st.sampled_from(["5", '"x"', "[1, 2]", "true"])),
    st.tuples(st.just("field.rule"), st.sampled_from(['"a"', '"b"', '"E"', '""'])),
    # 2. user text with markup in the error path, 11. values of any length
    st.tuples(st.sampled_from(["stage", "field.schedule", "cruise.law", "field.rule",
                               "baseline.name", "output.format"]),
              st.sampled_from(MARKUP).map(toml_value)),
    st.tuples(st.sampled_from(["field.schedule", "cruise.law", "stage"]),
              st.integers(1000, 200_000).map(lambda n: toml_value("x" * n))),
    st.tuples(st.sampled_from(["cluster", "field", "time"]).flatmap(
        lambda t: st.sampled_from(MARKUP).map(lambda m: f'{t}."{m}"')), st.just("1")),
    st.tuples(st.sampled_from(INT_KEYS + FLOAT_KEYS),
              st.text(string.printable, min_size=1, max_size=30).map(toml_value)),
)


def scenario_text(assignments: list[tuple[str, str]]) -> str:
    return "\n".join(kv(k, v) for k, v in assignments) + "\n"


scenario_files = st.one_of(
    st.lists(bad_assignments, min_size=1, max_size=3).map(scenario_text).map(str.encode),
    # non-UTF-8: a valid scenario with invalid bytes, or binary noise
    st.tuples(st.lists(bad_assignments, max_size=2).map(scenario_text),
              st.binary(min_size=1, max_size=20).map(lambda b: b"\xff" + b)).map(
        lambda t: t[0].encode() + t[1]),
    st.binary(min_size=1, max_size=200).filter(lambda b: not _utf8(b)),
    # huge integers and deep nesting as the whole file
    huge_int.map(lambda s: f"n_agents = {s}\n".encode()),
    deep.map(lambda s: f"x = {s}\n".encode()),
    st.integers(100, 1200).map(lambda n: ("".join(f"[{'a.' * i}a]\n" for i in range(1))
                                          + "a = " + "[" * n + "]" * n).encode()),
)


def _utf8(b: bytes) -> bool:
    try:
        b.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


@fuzz(450)
@given(data=scenario_files)
def test_fuzz_scenario_files(tmp_path_factory, data: bytes) -> None:
    d = tmp_path_factory.mktemp("scen") / "s["
    d.mkdir()
    f = d / "x].toml"  # the path holds the markup '[/x]'
    f.write_bytes(data)
    with pytest.raises(ConfigError) as e:
        load_scenario(f)
    assert_one_line(str(e.value))


set_items = st.one_of(
    bad_assignments.map(lambda kv_: f"{kv_[0]}={kv_[1]}"),
    st.integers(9, 2000).map(lambda n: ".".join(["cluster"] * n) + "=1"),
    st.sampled_from(["noequals", "=5", "a..b=1", ".x=1", "[/x]", "x[/]=1"]),
    huge_int.map(lambda s: f"seed={s}"),
)
harmless = st.sampled_from(["name=[/]", "name=[red]evil", "description=[/x]", "time.duration=10",
                            "n_agents=5", "seed=3"])


@fuzz(300)
@given(items=st.lists(harmless, max_size=3).flatmap(
    lambda ok: st.lists(set_items, min_size=1, max_size=2).map(lambda bad: ok + bad)))
def test_fuzz_set_lists(items: list[str]) -> None:
    with pytest.raises(ConfigError) as e:
        load_scenario(preset="paper-cluster", overrides=items)
    assert_one_line(str(e.value))


BASE = '[base]\npreset = "paper-cluster"\n'
sweep_texts = st.one_of(
    st.sampled_from(["true", "false", '"yes"', "100000000", "10000000", "0", "-1", "[]",
                     "[-1]", "[1, 1]", "[true]", "{start = 0, count = 100000000}",
                     "{start = -1, count = 2}", "{count = true}", "1.5", "nan", "inf"]).map(
        lambda v: f"seeds = {v}\n" + BASE),
    st.sampled_from(["trajectories", "retries", "batch_size", "decimate", "flush_seconds",
                     "max_batch"]).flatmap(lambda k: st.sampled_from(
                         ['"yes"', "true", "nan", "inf", "-1", "1e400", '"[/x]"']).map(
        lambda v: BASE + f"[execution]\n{k} = {v}\n")).filter(
        lambda t: "trajectories = true" not in t),
    st.integers(300, 6000).map(lambda n: f'[base]\nfile = "{"x" * n}.toml"\n'),
    st.sampled_from(["missing.toml", ".", "..", "/", "[/x].toml", "dir"]).map(
        lambda f: f'[base]\nfile = "{f}"\n'),
    st.lists(set_items, min_size=1, max_size=2).map(
        lambda items: BASE + "set = [" + ", ".join(toml_value(i) for i in items) + "]\n"),
    bad_assignments.map(lambda kv_: BASE + f'[grid]\n"{kv_[0]}" = [{kv_[1]}]\n'),
    st.integers(9, 400).map(lambda n: BASE + f'[grid]\n"{".".join(["a"] * n)}" = [1]\n'),
    st.sampled_from(MARKUP).map(lambda m: BASE + f'[grid]\n"{m}" = [1]\n'),
    st.sampled_from(MARKUP).map(lambda m: f'name = "{m}"\n[base]\npreset = "{m}"\n'),
    deep.map(lambda s: BASE + f"[grid]\n'cluster.k' = {s}\n"),
    huge_int.map(lambda s: f"seeds = {s}\n" + BASE),
    st.just(BASE + "[grid]\n'cluster.k' = [" + ", ".join(["1.0"] * 2000) + "]\n"
            "'cluster.k_omega' = [" + ", ".join(["1.0"] * 1000) + "]\n"),
)
sweep_files = st.one_of(
    sweep_texts.map(str.encode),
    st.tuples(sweep_texts, st.binary(min_size=1, max_size=10)).map(
        lambda t: t[0].encode() + b"\xc3\x28" + t[1]),
)


@fuzz(300)
@given(data=sweep_files)
def test_fuzz_sweep_files(tmp_path_factory, data: bytes) -> None:
    from uavswarm.sweep.spec import load_sweep

    d = tmp_path_factory.mktemp("sweep")
    (d / "dir").mkdir()
    f = d / "sweep.toml"
    f.write_bytes(data)
    with pytest.raises(ConfigError) as e:
        load_sweep(f)
    assert_one_line(str(e.value))


def test_sweep_text_entry_point_too(tmp_path):
    with pytest.raises(ConfigError) as e:
        parse_sweep("seeds = 100000000\n" + BASE, "s.toml", tmp_path)
    assert "at most" in str(e.value)


def _check_cli(args: list[str], out: Path) -> None:
    r = CliRunner().invoke(app, args, env={"COLUMNS": "80"})
    text = r.stdout + r.stderr
    assert r.exit_code == 2, (args[:6], r.exit_code, text[-2000:])
    assert "Traceback" not in text
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr[-2000:]
    assert not out.exists()


@fuzz(100)
@given(kind=st.sampled_from(["file", "set", "sweep"]), scen=scenario_files,
       items=st.lists(set_items, min_size=1, max_size=2), sweep=sweep_files)
def test_fuzz_cli_sample(tmp_path_factory, kind: str, scen: bytes, items: list[str],
                         sweep: bytes) -> None:
    d = tmp_path_factory.mktemp("cli")
    (d / "dir").mkdir()
    out = d / "out[/x]"
    if kind == "file":
        (d / "s.toml").write_bytes(scen)
        _check_cli(["run", str(d / "s.toml"), "--out", str(out), "--quiet"], out)
    elif kind == "set":
        args = [a for i in items for a in ("--set", i)]
        _check_cli(["run", "--preset", "paper-cluster", *args, "--out", str(out), "--quiet"], out)
    else:
        (d / "sweep.toml").write_bytes(sweep)
        _check_cli(["sweep", str(d / "sweep.toml"), "--out", str(out), "--no-progress"], out)
