"""The README documents both schemas as the code defines them and keeps the Results section."""

from __future__ import annotations

from conftest import REPO

from pgr_cli.schema import GRASP_COLUMNS, RESULTS_COLUMNS, columns_markdown


def test_readme_schema_tables_are_current() -> None:
    readme = (REPO / "README.md").read_text()
    for columns in (GRASP_COLUMNS, RESULTS_COLUMNS):
        assert columns_markdown(columns) in readme, "regenerate with pgr_cli.schema.columns_markdown"
    assert "\n## Results\n" in readme
