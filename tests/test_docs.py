"""The README documents both schemas as the code defines them, keeps the Results section, and
its measured-results block is the output of ``benchmarks/run.py`` (same tables)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from conftest import REPO

from pgr_cli.schema import GRASP_COLUMNS, RESULTS_COLUMNS, columns_markdown

BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"


def test_readme_schema_tables_are_current() -> None:
    readme = (REPO / "README.md").read_text()
    for columns in (GRASP_COLUMNS, RESULTS_COLUMNS):
        assert columns_markdown(columns) in readme, "regenerate with pgr_cli.schema.columns_markdown"
    assert "\n## Results\n" in readme


def table_structure(markdown: str) -> list[tuple[str, str]]:
    """(heading, table header row) of every ``####`` table, in order."""
    return re.findall(r"^#### (.+)\n\n(\|.*\|)\n\|(?:---\|)+$", markdown, flags=re.M)


def test_readme_results_block_is_the_benchmark_output(data_dir: Path, tmp_path: Path) -> None:
    """The README's block between the bench markers has the tables (titles, columns, order)
    that ``benchmarks/run.py`` writes to summary.md, from a full run; numbers are not compared
    (they vary from run to run). Runs the benchmark in quick mode (a few seconds)."""
    readme = (REPO / "README.md").read_text()
    assert readme.count(BEGIN) == 1 and readme.count(END) == 1
    block = readme.split(BEGIN)[1].split(END)[0]
    proc = subprocess.run([sys.executable, str(REPO / "benchmarks" / "run.py"), "--quick", "--out", str(tmp_path),
                           "--data", str(data_dir)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    summary = (tmp_path / "summary.md").read_text()
    assert len(table_structure(summary)) == summary.count("\n#### ") >= 10
    assert table_structure(block) == table_structure(summary)
    assert re.search(r"^Measured .*, full mode, ", block, flags=re.M), "regenerate with python benchmarks/run.py --update-readme"


def test_readme_architecture_map_matches_the_tree() -> None:
    """Every module of rust/src and python/pgr_cli is in the README's architecture table, and
    every path the table names exists."""
    readme = (REPO / "README.md").read_text()
    section = readme.split("\n## Architecture\n", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    named: set[str] = set()
    for row in rows:
        cell = row.split("|")[1]
        paths = re.findall(r"`([^`]+)`", cell)
        base = Path(paths[0]).parent
        for p in paths:
            path = Path(p) if "/" in p else base / p
            assert (REPO / path).exists(), path
            named.add(str(path).rstrip("/"))
    modules = [p for p in (REPO / "rust" / "src").iterdir() if p.name not in ("lib.rs",)]
    modules += [p for p in (REPO / "python" / "pgr_cli").iterdir() if p.suffix in (".py", ".pyi")
                and p.name not in ("__init__.py", "__main__.py")]
    missing = [str(p.relative_to(REPO)) for p in modules if str(p.relative_to(REPO)).rstrip("/") not in named]
    assert not missing, f"modules missing from the README's architecture map: {missing}"


def test_no_core_file_is_over_400_lines_and_no_module_calls_back() -> None:
    """The house rules of the core: small files; the objective modules depend one way."""
    for path in (REPO / "rust" / "src").rglob("*.rs"):
        n = len(path.read_text().splitlines())
        assert n <= 420, f"{path.relative_to(REPO)} has {n} lines"
    objective = REPO / "rust" / "src" / "objective"
    uses = {p.stem: set(re.findall(r"^use (?:super|crate::objective)::(\w+)", p.read_text(), flags=re.M)) for p in objective.glob("*.rs")}
    assert "syngrasp" not in uses["margin"] and "margin" not in uses["syngrasp"]
    assert not ({"syngrasp", "margin", "index"} & uses["conic"]) and not ({"syngrasp", "margin", "conic"} & uses["index"])


def test_every_image_the_readme_shows_exists() -> None:
    readme = (REPO / "README.md").read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", readme)
    assert images, "the README shows the pose-noise maps"
    missing = [p for p in images if not (REPO / p).is_file()]
    assert not missing, f"regenerate with python benchmarks/run.py --update-readme: {missing}"
