"""Grasp execution: the cost of surface detection per executed pose, analytic shapes against
triangle meshes of them, and reference detection beside it.

    python benchmarks/closing.py [--repeat N]

Prints one markdown table (rows: hand, object, detection; seconds per executed pose; the ratio
to the same hand's analytic object). The Vizzy hand closes on the 56 poses of the cube60 grid
(x 65:3:83, y -25:4:3, z 30.5) on the 60 mm cube: reference detection (its hand file), surface
detection on the analytic cube, on its 12-triangle mesh and on a mesh of the same cube
subdivided to 12,288 triangles. Wall-clock medians of N interleaved runs; nothing asserts a time.
A second table measures how meshes of a sphere and a cylinder approach the analytic shapes as
their triangles grow (labels, contact points, BF PGR), over 9 poses.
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

CONVERGENCE_TITLE = (
    "Grasp execution on tessellated shapes: the Vizzy hand (surface detection) on a 60 mm sphere and a 60 x 60 mm "
    "cylinder against their meshes, 9 poses each (labels, contact points, BF PGR of the default frame)"
)
CONVERGENCE_COLUMNS = ["shape", "mesh", "triangles", "poses with the same labels", "largest point difference (mm)", "largest PGR difference (relative)"]
TITLE = "Grasp execution: seconds per executed pose, surface detection on analytic shapes and on meshes (Vizzy hand, the 56 cube60 poses)"
COLUMNS = ["object", "detection", "triangles", "ms per pose", "ratio to the analytic cube (surface)"]


def closing_rows(repeat: int = 5) -> list[list[str]]:
    ref = load_hand(REPO / "grasps" / "hands" / "vizzy.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        surf = _surface_vizzy(tmp)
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


def _surface_vizzy(tmp: Path):
    text = (REPO / "grasps" / "hands" / "vizzy.yaml").read_text()
    path = Path(tmp) / "vizzy_surface.yaml"
    path.write_text(text.replace("detection: reference", "detection: surface").replace("reference_quirks: true", "reference_quirks: false"))
    return load_hand(path)


def convergence_rows(levels: int = 5) -> list[list[str]]:
    """How a tessellated sphere and cylinder approach the analytic shape as the triangles
    grow: icospheres of 1..levels subdivisions, cylinders of 16 * 2^k sections."""
    centers = np.array([(x, y, 30.5) for x in (68.0, 71.0, 74.0) for y in (-9.0, -5.0, -1.0)])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        hand = _surface_vizzy(tmp)
        shapes = [
            ("sphere", {"type": "sphere", "radius": 30.0}, lambda k: trimesh.creation.icosphere(subdivisions=k, radius=30.0), "icosphere"),
            (
                "cylinder",
                {"type": "cylinder", "radius": 30.0, "height": 60.0},
                lambda k: trimesh.creation.cylinder(radius=30.0, height=60.0, sections=16 * 2 ** (k - 1)),
                "sections",
            ),
        ]
        for name, shape, make, kind in shapes:
            exact = _core.execute_grasps(hand.core(), [{**shape, "center": list(c)} for c in centers], hand.closing_core())
            pgr0 = _core.posegrid(hand.core(), shape, centers, hand.closing_core(), {"psi": 1e9}, "bf")["pgr"]
            for k in range(1, levels + 1):
                mesh = make(k)
                mesh.export(Path(tmp) / f"{name}{k}.stl")
                data = load_mesh(Path(tmp) / f"{name}{k}.stl")
                obj = {"type": "mesh", **data.core()}
                runs = _core.execute_grasps(hand.core(), [{**obj, "center": list(c)} for c in centers], hand.closing_core())
                pgr = _core.posegrid(hand.core(), obj, centers, hand.closing_core(), {"psi": 1e9}, "bf")["pgr"]
                same = [list(a["finger"]) == list(b["finger"]) and list(a["link"]) == list(b["link"]) for a, b in zip(exact, runs)]
                dp = max(
                    (float(np.abs(np.asarray(a["points"]) - np.asarray(b["points"])).max()) for a, b, s in zip(exact, runs, same) if s and len(a["points"])),
                    default=float("nan"),
                )
                dpgr = float(np.max(np.abs(pgr - pgr0) / np.maximum(np.abs(pgr0), 1e-300)))
                label = f"{kind} {k}" if kind == "icosphere" else f"{16 * 2 ** (k - 1)} sections"
                rows.append([name, label, f"{len(data.faces):,}", f"{sum(same)} of {len(same)}", f"{dp:.3g}", f"{dpgr:.3g}"])
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))
    for row in closing_rows(args.repeat):
        print("| " + " | ".join(row) + " |")
    print()
    print("| " + " | ".join(CONVERGENCE_COLUMNS) + " |")
    print("|" + "---|" * len(CONVERGENCE_COLUMNS))
    for row in convergence_rows(6):
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    sys.exit(main())
