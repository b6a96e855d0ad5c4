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


def wide_row(grasp_id: str, nc: int = 5, nq: int = 30, seed: int = 0) -> dict[str, Any]:
    """A valid grasp with a wide Jacobian (3nc x nq), to make rows heavy: contacts on a sphere
    of radius 30 around the origin, normals towards it, a random Jacobian and synergy (nz = 3)."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(nc, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return {
        "grasp_id": grasp_id,
        "points": (30.0 * d).tolist(),
        "normals": (-d).tolist(),
        "center": [0.0, 0.0, 0.0],
        "jacobian": (40.0 * rng.normal(size=(3 * nc, nq))).tolist(),
        "synergy": (0.5 * rng.normal(size=(nq, 3))).tolist(),
    }


def write_many(path: Path, rows: int, row: dict[str, Any], chunk: int = 1000) -> Path:
    """``rows`` copies of ``row`` (ids g0, g1, ...), written chunk by chunk."""
    with pq.ParquetWriter(path, GRASP_SCHEMA) as writer:
        for start in range(0, rows, chunk):
            n = min(chunk, rows - start)
            table = pa.Table.from_pylist([row] * n, schema=GRASP_SCHEMA)
            ids = pa.array([f"g{start + k}" for k in range(n)], pa.string())
            writer.write_table(table.set_column(0, GRASP_SCHEMA.field("grasp_id"), ids))
    return path


def sphere_grasp(seed: int, nc: int, extra_joints: int, nz: int) -> dict[str, Any]:
    """Contacts on a sphere, normals tilted from the radius, a random Jacobian of condition
    number <= ~3 with 3nc + extra_joints columns, a random synergy matrix."""
    rng = np.random.default_rng(seed)
    nq = 3 * nc + extra_joints
    center = rng.uniform(-50, 50, 3)
    d = rng.normal(size=(nc, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    points = center + rng.uniform(15, 40) * d
    normals = -d + 0.3 * rng.normal(size=(nc, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    u, _, vt = np.linalg.svd(rng.normal(size=(3 * nc, nq)), full_matrices=False)
    jacobian = 40.0 * (u * rng.uniform(0.3, 1.0, len(vt))) @ vt
    return {
        "points": points, "normals": normals, "center": center, "jacobian": np.ascontiguousarray(jacobian),
        "synergy": rng.normal(size=(nq, nz)) * 0.5, "mu": float(rng.uniform(0.4, 1.2)), "fmin": 1.0, "fmax": 30.0,
    }
