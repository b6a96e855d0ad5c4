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
