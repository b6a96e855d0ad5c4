"""``pgr example-grasps``: a few valid grasps of the Vizzy hand (SPEC §7), for the shipped
``grasps/example.parquet``.

The hand is posed by motor angles through the piecewise-linear motor -> joint tables; contacts
sit at a fraction of a link; the object centre is the mean of the contacts and every normal
points from its contact to that centre. No hand-closing simulation: the contacts are chosen,
not found (grasp execution, SPEC §8, will replace this).
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
import pyarrow as pa

from . import _core
from .io import atomic_write_table
from .schema import GRASP_SCHEMA

# DH rows (alpha, a, d) per finger; theta is the joint angle.
VIZZY_DH = (
    ((math.pi / 2, -22.5, 0.0), (0.0, -33.0, 0.0), (0.0, -28.48, 0.0)),  # thumb
    ((0.0, -33.0, 0.0), (0.0, -26.5, 0.0), (0.0, -28.48, 0.0)),  # index
    ((0.0, -33.0, 0.0), (0.0, -26.5, 0.0), (0.0, -28.48, 0.0)),  # middle
    ((0.0, -33.0, 0.0), (0.0, -26.5, 0.0), (0.0, -28.48, 0.0)),  # ring
)

VIZZY_BASES = (
    ((-0.2982, 0.0799, -0.9512, 17.5949), (0.9187, -0.2462, -0.3087, -54.2112), (-0.2588, -0.9659, 0.0, -4.5)),
    ((-0.9885, 0.0, -0.1513, 121.4548), (0.1513, 0.0, -0.9885, -18.5950), (0.0, -1.0, 0.0, -4.5)),
    ((-0.9966, 0.0, 0.0829, 126.2000), (-0.0829, 0.0, -0.9966, 10.5000), (0.0, -1.0, 0.0, -4.5)),
    ((-0.9470, 0.0, 0.3213, 120.6651), (-0.3213, 0.0, -0.9470, 40.9395), (0.0, -1.0, 0.0, -4.5)),
)

# Motor -> joint tables: segments (xmin, xmax, slope, b), q = slope * m + b for xmin < m < xmax.
_THUMB = (
    ((0.000000, 1.810484, 0.579028, 0.275135), (1.810484, 3.141593, 0.294205, 0.752880)),
    ((0.000000, 1.192873, 0.190406, 0.083243), (1.192873, 1.894231, 0.458570, -0.227541),
     (1.894231, 3.141593, 0.551197, -0.392337)),
    ((0.000000, 0.813940, -0.105613, 0.091279), (0.813940, 1.315092, 0.032859, -0.018439),
     (1.315092, 2.328917, 0.139323, -0.155778), (2.328917, 3.141593, 0.568184, -1.154506)),
)
_INDEX = (
    ((0.000000, 0.368213, -0.010687, 0.491122), (0.368213, 2.031109, 0.701941, 0.237090),
     (2.031109, 3.141593, 0.030511, 1.527349)),
    ((0.000000, 0.375000, 0.000929, -0.011004), (0.375000, 0.947581, 0.283933, -0.101879),
     (0.947581, 1.786290, 0.123278, 0.031678), (1.786290, 2.084677, 0.323322, -0.311375),
     (2.084677, 3.141593, 0.750463, -1.171696)),
    ((0.000000, 0.342742, 0.000090, -0.058196), (0.342742, 0.745968, 0.226523, -0.129435),
     (0.745968, 1.600806, 0.145127, -0.078231), (1.600806, 2.076613, 0.269532, -0.267570),
     (2.076613, 3.141593, 0.316310, -0.337549)),
)
_MIDDLE = (
    ((0.000000, 1.535068, 0.484096, 0.445686), (1.535068, 2.145928, 0.537484, 0.394534),
     (2.145928, 3.141593, 0.199398, 1.101102)),
    ((0.000000, 1.443548, 0.401235, -0.384232), (1.443548, 1.941244, 0.191752, -0.092145),
     (1.941244, 3.141593, 0.588012, -0.884812)),
    ((0.000000, 3.141593, 0.256112, -0.215066),),
)
# Per finger: (motor index, tables of its joints 1-3); the ring finger copies the middle.
VIZZY_FINGERS = ((0, _THUMB), (1, _INDEX), (2, _MIDDLE), (2, _MIDDLE))

# Joint order: wrist, thumb 1-3, index 1-3, middle 1-3, ring 1-3.
JOINT_FINGER = np.array([0] + [f for f in (1, 2, 3, 4) for _ in range(3)], dtype=np.int64)
JOINT_INDEX = np.array([0] + [1, 2, 3] * 4, dtype=np.int64)

# (grasp_id, motor angles (thumb, index, middle+ring) in rad, contacts (finger, link, alpha))
EXAMPLES: tuple[tuple[str, tuple[float, float, float], tuple[tuple[int, int, float], ...]], ...] = (
    ("pinch-4", (1.9, 1.4, 0.6), ((1, 2, 0.5), (1, 3, 0.5), (2, 2, 0.5), (2, 3, 0.5))),
    ("tripod-5", (1.9, 1.3, 1.3), ((1, 3, 0.5), (2, 2, 0.5), (2, 3, 0.5), (3, 2, 0.5), (3, 3, 0.5))),
    ("tips-5", (2.0, 1.5, 1.5), ((1, 3, 0.8), (2, 3, 0.8), (3, 3, 0.8), (4, 3, 0.8), (1, 2, 0.5))),
    ("power-6", (1.6, 1.8, 1.8), ((1, 2, 0.5), (1, 3, 0.5), (2, 2, 0.5), (2, 3, 0.5), (3, 2, 0.5), (3, 3, 0.5))),
    ("wrap-6", (1.2, 2.2, 2.2), ((1, 3, 0.5), (2, 1, 0.7), (2, 2, 0.5), (3, 1, 0.7), (3, 2, 0.5), (4, 2, 0.5))),
    ("power-7", (1.7, 1.9, 2.0),
     ((1, 2, 0.5), (1, 3, 0.5), (2, 2, 0.5), (2, 3, 0.5), (3, 2, 0.5), (3, 3, 0.5), (4, 3, 0.5))),
    ("power-8", (1.8, 2.0, 2.0),
     ((1, 2, 0.5), (1, 3, 0.5), (2, 2, 0.5), (2, 3, 0.5), (3, 2, 0.5), (3, 3, 0.5), (4, 2, 0.5), (4, 3, 0.5))),
)


def _segment(table: tuple[tuple[float, float, float, float], ...], m: float) -> tuple[float, float]:
    """(slope, b) of the segment with xmin < m < xmax, or (0, 0) when there is none."""
    for xmin, xmax, slope, b in table:
        if xmin < m < xmax:
            return slope, b
    return 0.0, 0.0


def vizzy_pose(motors: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles q (13,) and the local synergy matrix S (13 x 3) at the motor angles."""
    q = np.zeros(len(JOINT_FINGER))
    synergy = np.zeros((len(JOINT_FINGER), 3))
    j = 1  # joint 0 is the wrist: it never moves
    for motor, tables in VIZZY_FINGERS:
        for table in tables:
            slope, b = _segment(table, motors[motor])
            q[j] = slope * motors[motor] + b
            synergy[j, motor] = slope
            j += 1
    return q, synergy


def vizzy_hand(q: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """(bases, DH rows (alpha, a, theta, d)) of the four fingers at joint angles ``q``."""
    bases = [np.vstack([np.array(b), [0.0, 0.0, 0.0, 1.0]]) for b in VIZZY_BASES]
    dh = []
    for f, rows in enumerate(VIZZY_DH, start=1):
        theta = q[JOINT_FINGER == f]
        dh.append(np.array([(al, a, th, d) for (al, a, d), th in zip(rows, theta)], dtype=np.float64))
    return bases, dh


def example_row(grasp_id: str, motors: tuple[float, float, float], contacts) -> dict[str, Any]:
    q, synergy = vizzy_pose(motors)
    bases, dh = vizzy_hand(q)
    finger, link, alpha = (np.array(c, dtype=t) for c, t in zip(zip(*contacts), (np.int64, np.int64, np.float64)))
    points = _core.link_points(bases, dh, finger, link, alpha)
    center = points.mean(axis=0)
    normals = center - points
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    jacobian = _core.hand_jacobian(bases, dh, JOINT_FINGER, JOINT_INDEX, points, finger, link)
    nc = len(points)
    return {
        "grasp_id": grasp_id,
        "points": points.tolist(),
        "normals": normals.tolist(),
        "center": center.tolist(),
        "jacobian": jacobian.tolist(),
        "synergy": synergy.tolist(),
        "kq": np.eye(len(q)).tolist(),
        "kz": np.eye(3).tolist(),
        "kc": np.ones(nc).tolist(),
        "finger": finger.tolist(),
        "link": link.tolist(),
        "alpha": alpha.tolist(),
        "source": "pgr example-grasps: Vizzy hand at motors ({:.2f}, {:.2f}, {:.2f}) rad".format(*motors),
    }


def example_table() -> pa.Table:
    return pa.Table.from_pylist([example_row(*e) for e in EXAMPLES], schema=GRASP_SCHEMA)


def write_examples(path: str | os.PathLike[str]) -> int:
    table = example_table()
    atomic_write_table(table, path)
    return table.num_rows
