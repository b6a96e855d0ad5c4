"""Shared fixtures. The reference data folder comes from ``PGR_REFERENCE_DATA`` (set by
``.ci/run``); without it, ``<repo>/../shared/data/syngrasp-vizzy`` is used when it exists and
the tests that need the data are skipped otherwise. When the variable is set, missing data is
an error, not a skip."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA_ENV = "PGR_REFERENCE_DATA"


def _data_root() -> Path | None:
    env = os.environ.get(DATA_ENV)
    if env:
        return Path(env)
    default = REPO.parent / "shared" / "data" / "syngrasp-vizzy"
    return default if default.is_dir() else None


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The syngrasp-vizzy reference data folder."""
    root = _data_root()
    if root is None:
        pytest.skip(f"reference data not found (set {DATA_ENV})")
    if not root.is_dir():
        pytest.fail(f"{DATA_ENV}={root} is not a folder")
    return root


@pytest.fixture(scope="session")
def data_file(data_dir: Path) -> Callable[[str], Path]:
    """``data_file("grasps/4cp01.mat")``: a file of the data folder; missing = failure when
    PGR_REFERENCE_DATA is set, skip otherwise."""

    def get(relative: str) -> Path:
        path = data_dir / relative
        if not path.exists():
            if os.environ.get(DATA_ENV):
                pytest.fail(f"reference file missing: {path}")
            pytest.skip(f"reference file missing: {path}")
        return path

    return get


@pytest.fixture
def pgr(capsys) -> Callable[..., tuple[int, str, str]]:
    """Run the CLI in-process: ``code, out, err = pgr("evaluate", ...)``."""
    from pgr_cli.cli import run

    def call(*args: object) -> tuple[int, str, str]:
        capsys.readouterr()
        code = run([str(a) for a in args])
        out, err = capsys.readouterr()
        return code, out, err

    return call
