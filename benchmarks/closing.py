"""Grasp execution: the cost of surface detection per executed pose, analytic shapes against
triangle meshes of them, and reference detection beside it.

    python benchmarks/closing.py [--repeat N]

Prints one markdown table (rows: hand, object, detection; seconds per executed pose; the ratio
to the same hand's analytic object). The Vizzy hand closes on the 56 poses of the cube60 grid
(x 65:3:83, y -25:4:3, z 30.5) on the 60 mm cube: reference detection (its hand file), surface
detection on the analytic cube, on its 12-triangle mesh and on a mesh of the same cube
subdivided to 12,288 triangles. Wall-clock medians of N interleaved runs; nothing asserts a time.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

REPO = Path(__file__).resolve().parents[1]

from pgr_cli import _core  # noqa: E402
from pgr_cli.handfile import load_hand  # noqa: E402
from pgr_cli.mesh import load_mesh  # noqa: E402

TITLE = "Grasp execution: seconds per executed pose, surface detection on analytic shapes and on meshes (Vizzy hand, the 56 cube60 poses)"
COLUMNS = ["object", "detection", "triangles", "ms per pose", "ratio to the analytic cube (surface)"]


def closing_rows(repeat: int = 5) -> list[list[str]]:
    ref = load_hand(REPO / "grasps" / "hands" / "vizzy.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        text = (REPO / "grasps" / "hands" / "vizzy.yaml").read_text()
        surf_file = Path(tmp) / "vizzy_surface.yaml"
        surf_file.write_text(text.replace("detection: reference", "detection: surface").replace("reference_quirks: true", "reference_quirks: false"))
        surf = load_hand(surf_file)
        box = trimesh.creation.box(extents=(60.0, 60.0, 60.0))
        box.export(Path(tmp) / "box12.stl")
        fine = box
        while len(fine.faces) < 10_000:
            fine = fine.subdivide()
        fine.export(Path(tmp) / "box_fine.stl")
        meshes = {n: load_mesh(Path(tmp) / f"{n}.stl") for n in ("box12", "box_fine")}
    centers = [(x, y, 30.5) for y in range(-25, 4, 4) for x in range(65, 84, 3)]

    def objects(shape: dict) -> list[dict]:
        return [{**shape, "center": list(c)} for c in centers]

    cases = [
        ("60 mm cube", "reference", "", ref, objects({"type": "cube", "dims": [60.0] * 3})),
        ("60 mm cube", "surface", "", surf, objects({"type": "cube", "dims": [60.0] * 3})),
        ("its mesh", "surface", f"{len(meshes['box12'].faces):,}", surf, objects({"type": "mesh", **meshes["box12"].core()})),
        ("its mesh, subdivided", "surface", f"{len(meshes['box_fine'].faces):,}", surf, objects({"type": "mesh", **meshes["box_fine"].core()})),
    ]
    times: list[list[float]] = [[] for _ in cases]
    for _ in range(repeat):
        for t, (_, _, _, hand, objs) in zip(times, cases):
            core, closing = hand.core(), hand.closing_core()
            start = time.perf_counter()
            _core.execute_grasps(core, objs, closing, threads=1)
            t.append((time.perf_counter() - start) / len(objs))
    med = [statistics.median(t) for t in times]
    base = med[1]
    return [[name, det, tri, f"{m * 1e3:.3f}", f"{m / base:.2f}x"] for (name, det, tri, _, _), m in zip(cases, med)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))
    for row in closing_rows(args.repeat):
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    sys.exit(main())
