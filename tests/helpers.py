"""Test helpers: small valid grasps, grasp files, the SPEC's combination counts, and checks of
a failed CLI run."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from math import comb
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from pgr_cli.schema import GRASP_SCHEMA

EXAMPLES = Path(__file__).resolve().parents[1] / "grasps" / "example.parquet"


def grasp_row(grasp_id: str = "tri", **overrides: Any) -> dict[str, Any]:
    """A tiny valid 3-contact grasp: contacts around the origin, each moved by its own three
    joints (nq = 9) driven by three synergies (nz = 3).

    It does not hold (BF PGR ~3e-12): use it where only validity, shapes, counts or ids matter
    (hostile-input tests), and :func:`held_grasp_row` where numbers are compared."""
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


@functools.cache
def _examples() -> dict[str, dict[str, Any]]:
    return {r["grasp_id"]: r for r in pq.read_table(EXAMPLES).to_pylist()}


# Example grasps that hold in both frames: BF PGR 4.17, 3.36, 2.97, 1.80, 1.15 (default frame),
# 49.6, 35.5, 46.5, 40.2, 33.7 (--compat syngrasp)
HELD = ("cube-83-5", "cube-80-25", "cube50", "cube-71-5", "cube-yaw5")


def held_grasp_row(grasp_id: str = "held", example: str = "cube-83-5", **overrides: Any) -> dict[str, Any]:
    """A grasp that holds: one executed cube grasp of ``grasps/example.parquet`` (the Vizzy hand
    closed on a 60 mm cube, 5-6 contacts, 13 joints, 3 synergies; mu/fmin/fmax 0.8/1/30), renamed
    ``grasp_id``. The default, ``cube-83-5``, has BF PGR 4.17 (49.6 with ``--compat syngrasp``)."""
    row = dict(_examples()[example], grasp_id=grasp_id)
    row.update(overrides)
    return row


def spec_count(h: str, nc: int, kg: int = 3) -> int:
    """Size of a combination set by the closed forms of SPEC §5 (h4 is bf below 4 contacts)."""
    return {
        "bf": 3**nc,
        "h2": comb(nc, kg),
        "h3": comb(nc, kg) * 2 ** (nc - kg) if nc >= kg else 0,
        "h4": comb(nc, 2) * (comb(nc - 2, 2) + comb(nc - 2, 3)) if nc >= 4 else 3**nc,
    }[h]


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


def run_ok(*args: object) -> str:
    """:func:`run_pgr` that must succeed; its stdout."""
    done = run_pgr(*args)
    assert done.returncode == 0, done.stderr
    return done.stdout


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
        "points": points,
        "normals": normals,
        "center": center,
        "jacobian": np.ascontiguousarray(jacobian),
        "synergy": rng.normal(size=(nq, nz)) * 0.5,
        "mu": float(rng.uniform(0.4, 1.2)),
        "fmin": 1.0,
        "fmax": 30.0,
    }
