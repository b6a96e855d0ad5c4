"""URDF hands: the cost of loading a URDF hand, and grasp execution and PGR per pose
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

from urdf_trees import hand_file, random_tree  # noqa: E402

from pgr_cli import _core  # noqa: E402
from pgr_cli.handfile import load_hand  # noqa: E402

HANDS = REPO / "grasps" / "hands"
CUBE = {"type": "cube", "dims": [60.0, 60.0, 60.0]}
THREADS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def interleaved(calls, repeat: int) -> list[float]:
    """Median seconds of each call, the calls run in turn ``repeat`` times (so that a load on
    the machine hits them alike)."""
    times: list[list[float]] = [[] for _ in calls]
    for _ in range(repeat):
        for t, call in zip(times, calls):
            start = time.perf_counter()
            call()
            t.append(time.perf_counter() - start)
    return [statistics.median(t) for t in times]


TITLE = "URDF hands: the Vizzy hand as URDF (vizzy_urdf.yaml) against its DH file (vizzy.yaml), the same 13 joints and grasps"
COLUMNS = ["what", "DH", "URDF", "URDF / DH"]


def urdf_rows(repeat: int = 5) -> list[list[str]]:
    """The table's rows: loading a random 30-joint URDF hand; loading each Vizzy file; executing
    the 56 poses of the cube60 grid and executing + BF PGR, per pose (medians, interleaved)."""
    dh, urdf = load_hand(HANDS / "vizzy.yaml"), load_hand(HANDS / "vizzy_urdf.yaml")
    centers = np.array([(x, y, 30.5) for y in range(-25, 4, 4) for x in range(65, 84, 3)], dtype=float)
    objects = [dict(CUBE, center=list(c)) for c in centers]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tree = hand_file(Path(tmp), random_tree(np.random.default_rng(0), 30))
        rows.append(("load a 30-joint URDF hand (ms)", None, 1e3 * interleaved([lambda: load_hand(tree)], repeat)[0]))
    a, b = interleaved([lambda: load_hand(HANDS / "vizzy.yaml"), lambda: load_hand(HANDS / "vizzy_urdf.yaml")], repeat)
    rows.append(("load the hand file (ms)", 1e3 * a, 1e3 * b))
    for label, call in (
        (
            f"execute {len(objects)} cube poses (ms per pose, {THREADS} threads)",
            lambda h: _core.execute_grasps(h.core(), objects, h.closing_core(), threads=THREADS),
        ),
        (
            f"execute + BF PGR, {len(centers)} poses (ms per pose, {THREADS} threads)",
            lambda h: _core.posegrid(h.core(), CUBE, centers, h.closing_core(), {"psi": 1e9}, "bf", compat=True, threads=THREADS),
        ),
    ):
        a, b = interleaved([lambda: call(dh), lambda: call(urdf)], repeat)
        rows.append((label, 1e3 * a / len(centers), 1e3 * b / len(centers)))
    return [[label, "—" if a is None else f"{a:.3g}", f"{b:.3g}", f"{b / a:.2f}" if a else "—"] for label, a, b in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"| {' | '.join(COLUMNS)} |")
    print("|" + "---|" * len(COLUMNS))
    for row in urdf_rows(args.repeat):
        print(f"| {' | '.join(row)} |")


if __name__ == "__main__":
    main()
