"""Mesh objects: STL (binary or ASCII), OBJ and PLY files read and checked with trimesh, in
millimetres, placed in the object frame. The core builds its collision mesh (parry's BVH) from
the vertices and triangles given here.

Checks, each refused in one line naming the file: unreadable or not a mesh, no triangles, a
non-finite vertex, more than ``MAX_MESH_TRIANGLES`` triangles (or a file over
``MAX_MESH_BYTES``), a mesh with no area (every triangle degenerate). Degenerate triangles
among good ones are dropped with a warning, duplicate vertices merged; a mesh that is not
watertight is accepted with a warning (it has no inside: no volume, no overlap test).
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from typing import Any, Literal, TypedDict

import numpy as np

from .errors import InputError
from .limits import MAX_MESH_BYTES, MAX_MESH_TRIANGLES

log = logging.getLogger("pgr")

Units = Literal["mm", "cm", "m"]
Origin = Literal["center_mass", "file"]
_TO_MM = {"mm": 1.0, "cm": 10.0, "m": 1000.0}


class MeshCore(TypedDict):
    """A mesh object's keys of the core's object dict (``core.ObjectDict``)."""

    vertices: np.ndarray
    faces: np.ndarray


@dataclass(frozen=True)
class MeshData:
    """A checked mesh in the object frame (mm)."""

    vertices: np.ndarray  # (n, 3) float64
    faces: np.ndarray  # (m, 3) int64
    watertight: bool
    volume_mm3: float  # 0 unless watertight
    center_mass: np.ndarray  # in the file's frame scaled to mm (the bounds' centre unless watertight)

    def core(self) -> MeshCore:
        return {"vertices": self.vertices, "faces": self.faces}


def _read(name: str) -> Any:
    """The file's triangles (trimesh, unprocessed): the size caps, something to read, finite
    vertices."""
    import trimesh

    def fail(message: str) -> InputError:
        return InputError(name, message)

    try:
        size = os.path.getsize(name)
    except OSError as e:
        raise fail(f"cannot be read ({e.strerror})") from None
    if size > MAX_MESH_BYTES:
        raise fail(f"{size:,} bytes, over the mesh size cap of {MAX_MESH_BYTES:,}")
    try:
        mesh = trimesh.load(name, force="mesh", process=False)
    except Exception as e:  # trimesh raises many kinds for a file it cannot read
        raise fail(f"not a readable STL, OBJ or PLY file ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else 'no detail'})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise fail("the file holds no triangles")
    if len(mesh.faces) > MAX_MESH_TRIANGLES:
        raise fail(f"{len(mesh.faces):,} triangles, over the cap of {MAX_MESH_TRIANGLES:,}")
    v = np.asarray(mesh.vertices, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
    if bad.size:
        raise fail(f"vertex {bad[0] + 1} is not finite ({v[bad[0]].tolist()})")
    return mesh


def load_points(path: str | os.PathLike[str]) -> np.ndarray:
    """The vertices of a mesh file in its own units (a link's collision mesh: the core takes
    their convex hull), with the checks of :func:`load_mesh` on reading."""
    return np.ascontiguousarray(_read(os.fspath(path)).vertices, dtype=np.float64)


def load_mesh(path: str | os.PathLike[str], scale: float = 1.0, units: Units = "mm", origin: Origin = "center_mass", convex_hull: bool = False) -> MeshData:
    """Read, check and place a mesh: vertices times ``scale`` in ``units`` become mm; with
    ``origin: center_mass`` the frame's origin moves to the centre of mass (of the volume when
    watertight, else of the bounding box), with ``file`` it stays where the file has it. With
    ``convex_hull`` the mesh is replaced by its convex hull (trimesh; closed, so it has a
    volume and an inside)."""
    import trimesh

    name = os.fspath(path)

    def fail(message: str) -> InputError:
        return InputError(name, message)

    mesh = _read(name)
    v = np.asarray(mesh.vertices, dtype=np.float64)
    if not (scale > 0 and np.isfinite(scale)):
        raise fail(f"scale {scale} must be finite and > 0")
    mesh = trimesh.Trimesh(vertices=v * (scale * _TO_MM[units]), faces=np.asarray(mesh.faces), process=True)
    if convex_hull:
        try:
            mesh = mesh.convex_hull
        except Exception as e:  # qhull refuses points that span no volume
            raise fail(f"has no convex hull ({type(e).__name__}: the points span no volume)") from None
    good = mesh.nondegenerate_faces()
    if not good.any():
        raise fail("every triangle is degenerate (the mesh has no area)")
    if not good.all():
        log.warning("%s: mesh: %d degenerate triangles dropped", name, int((~good).sum()))
        mesh.update_faces(good)
        mesh.remove_unreferenced_vertices()
    watertight = bool(mesh.is_watertight)
    if watertight and mesh.volume < 0:
        mesh.invert()  # inward-facing: turn it outward
    if not watertight:
        log.warning("%s: mesh is not watertight: it has no inside (no volume or mass, no overlap test)", name)
    center = np.asarray(mesh.center_mass if watertight else mesh.bounds.mean(axis=0), dtype=np.float64)
    shift = center if origin == "center_mass" else np.zeros(3)
    return MeshData(
        vertices=np.ascontiguousarray(mesh.vertices - shift, dtype=np.float64),
        faces=np.ascontiguousarray(mesh.faces, dtype=np.int64),
        watertight=watertight,
        volume_mm3=float(mesh.volume) if watertight else 0.0,
        center_mass=center,
    )
