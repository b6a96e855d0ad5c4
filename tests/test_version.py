"""One version source: Cargo.toml. pyproject.toml takes the package's version from it (maturin,
``dynamic = ["version"]``), and ``pgr --version`` prints it for the package and for its core."""

from __future__ import annotations

import re
import tomllib

from conftest import REPO


def cargo_version() -> str:
    return tomllib.loads((REPO / "Cargo.toml").read_text())["package"]["version"]


def test_pyproject_takes_the_version_from_cargo() -> None:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert "version" not in project, "the version is Cargo.toml's alone"
    assert "version" in project.get("dynamic", [])


def test_pgr_version_is_cargos(pgr) -> None:
    code, out, err = pgr("--version")
    assert code == 0, err
    found = re.fullmatch(r"pgr (\S+) \(core (\S+)\)\n", out)
    assert found, out
    assert found.group(1) == found.group(2) == cargo_version()


def test_the_citation_has_the_version() -> None:
    text = (REPO / "CITATION.cff").read_text()
    assert re.search(rf"^version: {re.escape(cargo_version())}$", text, flags=re.M)
    assert text.startswith("cff-version: 1.2.0\n")
