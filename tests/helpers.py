"""Test helpers: small valid grasps, grasp files, and checks of a failed CLI run."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from pgr_cli.schema import GRASP_SCHEMA


def grasp_row(grasp_id: str = "tri", **overrides: Any) -> dict[str, Any]:
    """A tiny valid 3-contact grasp: contacts around the origin, each moved by its own three
    joints (nq = 9) driven by three synergies (nz = 3)."""
    points = np.array([[30.0, 0.0, 0.0], [-15.0, 26.0, 0.0], [-15.0, -26.0, 0.0]])
    normals = -points / np.linalg.norm(points, axis=1, keepdims=True)
    synergy = np.kron(np.eye(3), np.ones((3, 1))) * 0.5
    row: dict[str, Any] = {
        "grasp_id": grasp_id,
        "points": points.tolist(),
        "normals": normals.tolist(),
        "center": [0.0, 0.0, 0.0],
        "jacobian": np.eye(9).tolist(),
        "synergy": synergy.tolist(),
        "source": "tests/helpers.py",
    }
    row.update(overrides)
    return row


def write_grasps(path: Path, rows: list[dict[str, Any]], drop: tuple[str, ...] = ()) -> Path:
    table = pa.Table.from_pylist(rows, schema=GRASP_SCHEMA)
    for name in drop:
        table = table.drop_columns([name])
    pq.write_table(table, path)
    return path


def assert_one_error_line(code: int, err: str, *needles: str) -> str:
    """Exit code 2 and exactly one ``pgr: error:`` line containing every needle."""
    lines = err.strip().splitlines()
    assert code == 2, err
    assert "Traceback" not in err
    assert len(lines) == 1, err
    assert lines[0].startswith("pgr: error: "), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def no_leftovers(folder: Path) -> bool:
    """No temporary output files left behind."""
    return not [p for p in os.listdir(folder) if ".tmp" in p]


def pgr_command() -> list[str]:
    """The installed ``pgr`` script beside this interpreter, else ``python -m pgr_cli``."""
    script = Path(sys.executable).with_name("pgr")
    return [str(script)] if script.exists() else [sys.executable, "-m", "pgr_cli"]


def run_pgr(*args: object, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``pgr`` in a subprocess: the truest check of exit codes and stderr."""
    return subprocess.run(
        [*pgr_command(), *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
