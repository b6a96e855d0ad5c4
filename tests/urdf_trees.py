"""Random URDF trees for the URDF-hand tests: written as text by the tests, so the
project ships no URDF but its own hand's."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def random_tree(rng: np.random.Generator, n_movable: int, mimic: bool = False, unit_axes: bool = True) -> str:
    """A URDF whose links hang off random earlier links (a branching tree under ``palm``), with
    ``n_movable`` revolute, continuous and prismatic joints about skew axes, fixed joints in
    between, random origins (xyz ±5 cm, rpy ±π); with ``mimic``, the second and third movable
    joint of every three mimic the movable joint before them (chains: a mimic of a mimic);
    without ``unit_axes``, each axis has a random length from 0.2 to 5 (a URDF axis is
    normalised by its reader)."""
    links = ["palm"]
    out = ['<?xml version="1.0"?>', '<robot name="random">', '  <link name="palm"/>']
    movable: list[str] = []
    k = 0
    while len(movable) < n_movable:
        k += 1
        parent = links[int(rng.integers(len(links)))] if len(links) > 1 and rng.random() < 0.5 else links[-1]
        child = f"l{k}"
        links.append(child)
        out.append(f'  <link name="{child}"/>')
        xyz = " ".join(f"{v:.17g}" for v in rng.uniform(-0.05, 0.05, 3))
        rpy = " ".join(f"{v:.17g}" for v in rng.uniform(-math.pi, math.pi, 3))
        kind = "fixed" if rng.random() < 0.25 else str(rng.choice(["revolute", "continuous", "prismatic"]))
        out.append(f'  <joint name="j{k}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>')
        out.append(f'    <origin xyz="{xyz}" rpy="{rpy}"/>')
        if kind != "fixed":
            axis = rng.normal(size=3)
            length = 1.0 if unit_axes else rng.uniform(0.2, 5.0)
            out.append('    <axis xyz="{}"/>'.format(" ".join(f"{v:.17g}" for v in length * axis / np.linalg.norm(axis))))
            if kind == "revolute":
                out.append('    <limit lower="-3" upper="3" effort="1" velocity="1"/>')
            elif kind == "prismatic":
                out.append('    <limit lower="-0.05" upper="0.05" effort="1" velocity="1"/>')
            if mimic and len(movable) % 3 != 0:
                out.append(f'    <mimic joint="{movable[-1]}" multiplier="{rng.uniform(-1.5, 1.5):.17g}" offset="{rng.uniform(-0.2, 0.2):.17g}"/>')
            movable.append(f"j{k}")
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def hand_file(tmp: Path, urdf_text: str, name: str = "hand", extra: str = "") -> Path:
    """A hand file for ``urdf_text`` (palm ``palm``) in ``tmp``; ``extra``: more YAML lines."""
    (tmp / f"{name}.urdf").write_text(urdf_text)
    path = tmp / f"{name}.yaml"
    path.write_text(f"name: {name}\nurdf: {name}.urdf\npalm: palm\n{extra}")
    return path
