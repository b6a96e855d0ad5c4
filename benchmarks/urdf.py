"""URDF hands (issue 12): the cost of loading a URDF hand, and grasp execution and PGR per pose
of the Vizzy hand as URDF (grasps/hands/vizzy_urdf.yaml) against the same hand as DH
(grasps/hands/vizzy.yaml): the same model (13 joints, wrist included, 3 motors, 4 fingers; its
`origins` are SPEC §7's base matrices verbatim), so both execute and score the same grasps.

    python benchmarks/urdf.py [--repeat N]

Prints one markdown table (rows: what is timed, DH seconds, URDF seconds, ratio). Wall-clock
medians of N runs on this machine; nothing asserts a time. The 60 poses are the cube grid of
grasps/cube60.yaml (x 65:3:83, y -25:4:3, z 30.5): execution = ``_core.execute_grasps`` on all,
PGR = ``_core.posegrid`` with psi = 1e9 (each cell's own grasp executed and scored by BF,
``--compat syngrasp``). Loading = ``handfile.load_hand`` (read, parse, build and check) of a
random 30-joint URDF tree (tests/urdf_trees.py) and of vizzy_urdf.yaml.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

from pgr_cli import _core  # noqa: E402
from pgr_cli.handfile import load_hand  # noqa: E402
from urdf_trees import hand_file, random_tree  # noqa: E402

HANDS = REPO / "grasps" / "hands"
CUBE = {"type": "cube", "dims": [60.0, 60.0, 60.0]}
THREADS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def median_seconds(call, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    dh, urdf = load_hand(HANDS / "vizzy.yaml"), load_hand(HANDS / "vizzy_urdf.yaml")
    centers = np.array([(x, y, 30.5) for y in range(-25, 4, 4) for x in range(65, 84, 3)], dtype=float)
    objects = [dict(CUBE, center=list(c)) for c in centers]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tree = hand_file(Path(tmp), random_tree(np.random.default_rng(0), 30))
        rows.append(("load a 30-joint URDF hand (ms)", None, 1e3 * median_seconds(lambda: load_hand(tree), args.repeat)))
    rows.append(("load the hand file (ms)", 1e3 * median_seconds(lambda: load_hand(HANDS / "vizzy.yaml"), args.repeat),
                 1e3 * median_seconds(lambda: load_hand(HANDS / "vizzy_urdf.yaml"), args.repeat)))
    for label, call in (
        (f"execute {len(objects)} cube poses (ms per pose)",
         lambda h: _core.execute_grasps(h.core(), objects, h.closing_core(), threads=THREADS)),
        (f"execute + BF PGR, {len(centers)} poses (ms per pose)",
         lambda h: _core.posegrid(h.core(), CUBE, centers, h.closing_core(), {"psi": 1e9}, "bf", compat=True, threads=THREADS)),
    ):
        rows.append((label, *(1e3 * median_seconds(lambda h=h: call(h), args.repeat) / len(centers) for h in (dh, urdf))))
    print(f"| URDF hands ({THREADS} threads, median of {args.repeat}) | DH (vizzy.yaml) | URDF (vizzy_urdf.yaml) | URDF / DH |")
    print("|---|---|---|---|")
    for label, a, b in rows:
        ratio = f"{b / a:.2f}" if a else "—"
        print(f"| {label} | {'—' if a is None else f'{a:.3g}'} | {b:.3g} | {ratio} |")


if __name__ == "__main__":
    main()
