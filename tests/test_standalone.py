"""The repository stands alone: nothing in it points at documents that are not in it (the
design notes the project started from), and no committed page or record holds a path of the
machine that wrote it."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUTSIDE = re.compile(r"MATH\.md|SPEC §|shared/|SPEC\.md|DESIGN\.md")
MACHINE_PATH = re.compile(r"(^|[^\w.~])/(tmp|work|home|root|Users|mnt)/")
TEXT = {".py", ".md", ".j2", ".toml", ".txt", ".rst", ".json"}


def _files() -> list[Path]:
    out = [ROOT / "README.md"]
    for top in ("src", "docs", "tests", "examples", "benchmarks"):
        out += [p for p in (ROOT / top).rglob("*")
                if p.is_file() and p.suffix in TEXT and "__pycache__" not in p.parts
                and p != Path(__file__).resolve()]
    return out


def test_no_citation_outside_the_repository() -> None:
    hits = [f"{p.relative_to(ROOT)}:{i}: {line.strip()[:80]}"
            for p in _files()
            for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1)
            if OUTSIDE.search(line)]
    assert not hits, "\n".join(hits)


def test_no_machine_path_in_a_committed_file() -> None:
    hits = [f"{p.relative_to(ROOT)}:{i}: {line.strip()[:80]}"
            for p in _files()
            for i, line in enumerate(p.read_text(errors="replace").splitlines(), 1)
            if MACHINE_PATH.search(line)]
    assert not hits, "\n".join(hits)


def test_generated_pages_quote_portable_commands(tmp_path, monkeypatch) -> None:
    from uavswarm.io.sections import quoted_command

    monkeypatch.chdir(tmp_path)
    assert quoted_command(["robustness", "--out", str(tmp_path / "r" / "final"),
                           "--docs=" + str(tmp_path.parent / "docs"), "--quick"]) == (
        "uavswarm robustness --out r/final --docs=docs --quick")


def test_theory_page_carries_the_derivations_the_code_cites() -> None:
    text = (ROOT / "docs" / "theory.md").read_text()
    for section in ("## 4. Reaching laws", "### 4.1 Residual bands of the sampled loop",
                    "## 11. Metrics and their windows", "## 14. Defaults of the paper scenarios",
                    "## 15. Statistics and verdicts"):
        assert section in text
    cited = {m for p in _files() if p.suffix == ".py"
             for m in re.findall(r"theory\.md §(\d+)", p.read_text())}
    have = set(re.findall(r"^## (\d+)\.", text, flags=re.M))
    assert cited <= have, cited - have
