"""Shared fixtures. The reference data folder comes from ``PGR_REFERENCE_DATA`` (set by
``.ci/run``); without it, ``<repo>/../shared/data/syngrasp-vizzy`` is used when it exists and
the tests that need the data are skipped otherwise. When the variable is set, missing data is
an error, not a skip.

``snapshot``: values that are the program's own output (not a reference), kept in
``tests/snapshots/<test module>.json`` and compared exactly (floats to 1e-9 relative). After an
intended change, regenerate them with ``python -m pytest tests --update-snapshots`` and review
the diff of ``tests/snapshots/``."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA_ENV = "PGR_REFERENCE_DATA"
SNAPSHOTS = Path(__file__).resolve().parent / "snapshots"
SNAPSHOT_REL = 1e-9  # snapshot floats: bit-identical on one machine; 1e-9 allows another libm


def pytest_addoption(parser) -> None:
    parser.addoption("--update-snapshots", action="store_true", help="rewrite the values of tests/snapshots/*.json from this run instead of comparing")


def _plain(value: Any) -> Any:
    """``value`` as JSON data (tuples -> lists, numpy scalars -> Python numbers)."""
    return json.loads(json.dumps(value, default=lambda x: x.item() if hasattr(x, "item") else list(x)))


def _differences(got: Any, want: Any, where: str = "") -> list[str]:
    if isinstance(want, float) or isinstance(got, float):
        ok = (
            isinstance(got, (int, float))
            and isinstance(want, (int, float))
            and (got == want or abs(got - want) <= SNAPSHOT_REL * max(abs(got), abs(want)) or (math.isnan(got) and math.isnan(want)))
        )
        return [] if ok else [f"{where}: {got!r} != snapshot {want!r}"]
    if isinstance(want, list) and isinstance(got, list) and len(got) == len(want):
        return [d for k, (g, w) in enumerate(zip(got, want)) for d in _differences(g, w, f"{where}[{k}]")]
    if isinstance(want, dict) and isinstance(got, dict) and got.keys() == want.keys():
        return [d for k in want for d in _differences(got[k], want[k], f"{where}.{k}")]
    return [] if got == want else [f"{where}: {got!r} != snapshot {want!r}"]


@pytest.fixture
def snapshot(request) -> Callable[[str, Any], None]:
    """``snapshot(name, value)``: assert that ``value`` equals the stored snapshot ``name`` of
    this test module (or store it, with ``--update-snapshots``)."""
    path = SNAPSHOTS / f"{request.module.__name__}.json"

    def check(name: str, value: Any) -> None:
        stored = json.loads(path.read_text()) if path.exists() else {}
        value = _plain(value)
        if request.config.getoption("--update-snapshots"):
            stored[name] = value
            SNAPSHOTS.mkdir(exist_ok=True)
            lines = [f" {json.dumps(k)}: {json.dumps(v, ensure_ascii=False)}" for k, v in sorted(stored.items())]
            path.write_text("{\n" + ",\n".join(lines) + "\n}\n")  # one snapshot per line
            return
        if name not in stored:
            pytest.fail(f"no snapshot {name!r} in {path}: run pytest with --update-snapshots")
        diff = _differences(value, stored[name], name)
        assert not diff, "snapshot changed (regenerate with --update-snapshots if intended):\n" + "\n".join(diff[:20])

    return check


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


@pytest.fixture
def fault_injection() -> None:
    """The tests of the failure path inject panics (``PGR_INJECT_PANIC``): the extension must be
    built with the cargo feature ``fault-injection``, as ``.ci/run`` builds it."""
    from pgr_cli import _core

    if not _core.defaults()["fault_injection"]:
        pytest.fail('this build has no fault injection: install with MATURIN_PEP517_ARGS="--features python,fault-injection"')


@pytest.fixture(scope="session")
def vizzy_table(data_dir: Path, tmp_path_factory):
    """The 132 Vizzy grasps of the reference data, imported (``pgr import-syngrasp``)."""
    import pyarrow.parquet as pq

    from pgr_cli.syngrasp import import_syngrasp

    out = tmp_path_factory.mktemp("vizzy") / "vizzy.parquet"
    assert import_syngrasp([data_dir / "grasps"], out) == 132
    return pq.read_table(out)
