"""The objects of ``pgr grasp`` and ``pgr posegrid`` configs: a cube (any box), sphere,
cylinder, capsule or triangle mesh (read by :mod:`pgr_cli.mesh`; or its convex hull), its orientation, its volume and centre of mass
for a weight from a density, and the object dict of the Rust core (``_core.pyi``)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Optional

import numpy as np
from pydantic import Field, PrivateAttr, model_validator

from . import core
from .mesh import MeshData, Origin, Units, load_mesh
from .paths import check_input
from .vocabulary import ObjectType
from .yamlfile import Path3, Strict


class ObjectSpec(Strict):
    type: ObjectType
    dims: Optional[Path3] = None
    radius: Optional[float] = Field(None, gt=0)
    height: Optional[float] = Field(None, gt=0, description="cylinder: its height along local z, mm")
    length: Optional[float] = Field(None, gt=0, description="capsule: the length of its axis segment along local z, mm (its height is length + 2 radius)")
    rpy_deg: Path3 = (0.0, 0.0, 0.0)
    file: Optional[str] = Field(None, description="mesh: an STL, OBJ or PLY file, relative to this file")
    scale: float = Field(1.0, gt=0, description="mesh: the file's coordinates are multiplied by it")
    units: Units = Field("mm", description="mesh: the unit of the file's coordinates (after scale)")
    origin: Origin = Field("center_mass", description="mesh: the object frame's origin, the centre of mass or the file's")
    convex_hull: bool = Field(False, description="mesh: grasp the convex hull of the file's triangles (trimesh)")
    density_kg_m3: Optional[float] = Field(None, gt=0, le=1e5, description="the object's density: its mass is density x volume (a mesh: watertight)")
    _mesh: Optional[MeshData] = PrivateAttr(None)

    @model_validator(mode="after")
    def _sizes(self) -> ObjectSpec:
        need = {"cube": ("dims",), "sphere": ("radius",), "cylinder": ("radius", "height"), "capsule": ("radius", "length"), "mesh": ("file",)}[self.type]
        for k in need:
            if getattr(self, k) is None:
                raise ValueError(f"a {self.type} needs '{k}'")
        for k in ("dims", "radius", "height", "length"):
            if k not in need and getattr(self, k) is not None:
                raise ValueError(f"'{k}' does not belong to a {self.type}")
        if self.type != "mesh" and self.convex_hull:
            raise ValueError("'convex_hull' belongs to a mesh object (type: mesh)")
        if self.type != "mesh" and self.file is not None:
            raise ValueError("'file' belongs to a mesh object (type: mesh)")
        if self.dims is not None and min(self.dims) <= 0:
            raise ValueError("edge lengths must be > 0")
        return self

    def load(self, base: Path) -> None:
        """Read a mesh object's file (relative to ``base``); nothing for the other shapes."""
        if self.type == "mesh" and self._mesh is None:
            path = base / (self.file or "")
            check_input(path)
            self._mesh = load_mesh(path, self.scale, self.units, self.origin, self.convex_hull)

    def volume_mm3(self) -> float:
        """The object's volume (mm³); a mesh that is not watertight has none (0)."""
        # each shape has its sizes (_sizes)
        if self.type == "cube":
            assert self.dims is not None
            return float(np.prod(self.dims))
        if self.type == "sphere":
            assert self.radius is not None
            return 4.0 / 3.0 * math.pi * self.radius**3
        if self.type == "cylinder":
            assert self.radius is not None and self.height is not None
            return math.pi * self.radius**2 * self.height
        if self.type == "capsule":
            assert self.radius is not None and self.length is not None
            return math.pi * self.radius**2 * self.length + 4.0 / 3.0 * math.pi * self.radius**3
        return self._mesh.volume_mm3 if self._mesh is not None else 0.0

    def center_of_mass_mm(self) -> tuple[float, float, float]:
        """The centre of mass in the object frame: its origin, except a mesh placed by the
        file's origin."""
        if self.type == "mesh" and self.origin == "file" and self._mesh is not None:
            x, y, z = (float(v) for v in self._mesh.center_mass)
            return (x, y, z)
        return (0.0, 0.0, 0.0)

    def mesh_path(self, base: Path) -> str | None:
        return os.fspath(base / self.file) if self.type == "mesh" and self.file else None

    def core(self, center: Path3 | None = None, rpy_deg: Path3 | None = None) -> core.ObjectDict:
        d: core.ObjectDict = {"type": self.type, **self._mesh.core()} if self._mesh is not None else {"type": self.type}
        if self.dims is not None:
            d["dims"] = list(self.dims)
        if self.radius is not None:
            d["radius"] = self.radius
        if self.height is not None:
            d["height"] = self.height
        if self.length is not None:
            d["length"] = self.length
        d["rpy"] = [math.radians(a) for a in (rpy_deg if rpy_deg is not None else self.rpy_deg)]
        if center is not None:
            d["center"] = list(center)
        return d
