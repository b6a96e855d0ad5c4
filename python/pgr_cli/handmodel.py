"""The model file of a tree hand (``urdf:`` or ``mjcf:`` of a hand file): reading it (the kind
the key names; MJCF through ``mjcf.py``), building the hand in the core, and the collision
meshes a URDF names (found through ``package_dirs``, read with trimesh). The hand file itself,
its keys and their checks, is ``handfile.py``."""

from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any, Optional

import numpy as np

from . import core
from .errors import InputError
from .paths import check_input
from .yamlfile import read_text

log = logging.getLogger("pgr")


def _root_element(text: str) -> str:
    """The name of an XML document's root element ('' when there is none, or the document is
    not XML before it): the parser stops at the root's start tag, so nothing below it is read."""
    import io
    import xml.etree.ElementTree as ET

    try:
        for _, element in ET.iterparse(io.StringIO(text), events=("start",)):
            return element.tag.rpartition("}")[2]
    except ET.ParseError:
        pass
    return ""


def read_model(h: Any) -> None:
    """Read the URDF (or compile the MJCF model) that the tree hand file ``h`` (a
    ``handfile.HandSpec``) names: a file of the other kind, or an unexpanded xacro, is refused
    naming the key to use; a problem of the model file names it."""
    path = h.model_path()
    try:
        check_input(path)
    except InputError as e:
        raise h.error((h.model_key,), f"{h.model_kind} file {path}: {e.message}") from None
    text = read_text(path)
    root = _root_element(text)
    if h.mjcf is None and (root == "mujoco" or "<xacro:" in text):
        what = (
            "an MJCF model (root <mujoco>): give it as 'mjcf:'"
            if root == "mujoco"
            else "an unexpanded xacro file: expand it first (xacro FILE > FILE.urdf) and give the URDF"
        )
        raise h.error(("urdf",), f"{path} is {what}")
    if h.mjcf is not None:
        if root != "mujoco":
            what = "a URDF (root <robot>): give it as 'urdf:'" if root == "robot" else f"not an MJCF model (root <{root or '?'}>, not <mujoco>)"
            raise h.error(("mjcf",), f"{path} is {what}")
        from . import mjcf

        h._mjcf = mjcf.read(mjcf.compile_model(path), h.palm or "", h.error, path)
        for k, name in enumerate(h.tips or ()):
            if name not in h._mjcf.bodies:
                raise h.error(("tips", k), f"body '{name}' is not below the palm '{h.palm}' in the model")
        if h.link_geometry == "collision":
            h._meshes = h._mjcf.meshes
    else:
        h._urdf_text = text


def build(h: Any) -> None:
    """Build the tree hand of ``h`` in the core (every check of the tree and of palm, tips,
    motors, fixed, base, origins; a problem of the model file names it and the joint or link, one
    of the hand file its key), reading the URDF's collision meshes when the core asks for them;
    warns about the geometry it leaves out and the fingers without a length."""
    path = h.model_path()

    def build() -> None:
        with core.errors_at(core.HandFile(h)):
            h._info = core.hand_info(h.core())

    build()
    if h._info["ignored_meshes"] and h.mjcf is None:  # link_geometry: collision, and the URDF has collision meshes
        h._meshes = _read_meshes(h, path, h._info["ignored_meshes"])
        build()
    if h._info["has_geometry"] and h.link_geometry == "capsule":
        log.warning(
            "%s: %s ignored (links are capsules: segment and link_radius; 'link_geometry: collision' takes the collision shapes)",
            path,
            "collision geoms" if h.mjcf else "visual and collision geometry",
        )
    if h._mjcf is not None and h._mjcf.passive and h.motors is None and h.synergies is None:
        log.warning("%s: joints %s have no actuator and follow no joint: held at 0 (give 'motors' or 'fixed' in %s)", path, ", ".join(h._mjcf.passive), h._file)
    for tip in h._info["zero_length_tips"]:
        log.warning(
            "%s: the last link of finger '%s' has no length (no frame after its last joint): give its end as 'tip: {%s: [x, y, z]}' (mm, in the link's frame)",
            h._file,
            tip,
            tip,
        )


def mesh_file(name: str, urdf: str, package_dirs: list[str]) -> tuple[Optional[str], list[str]]:
    """Where a URDF's mesh file name points: ``package://PKG/REST`` is ``DIR/PKG/REST`` for the
    first of ``package_dirs``, then of the URDF's directory and its parents, where it exists
    (or ``DIR/REST`` when DIR itself is named PKG); ``file://`` names and plain paths are
    absolute or relative to the URDF's directory. Returns the path (None: not found) and the
    places looked at."""
    here = Path(urdf).resolve().parent
    if not name.startswith("package://"):
        p = Path(name.removeprefix("file://"))
        p = p if p.is_absolute() else here / p
        return (os.fspath(p) if p.is_file() else None), [os.fspath(p)]
    pkg, _, rest = name.removeprefix("package://").partition("/")
    tried = []
    for d in [Path(x) for x in package_dirs] + [here, *here.parents]:
        for p in [d / pkg / rest] + ([d / rest] if d.name == pkg else []):
            tried.append(os.fspath(p))
            if p.is_file():
                return os.fspath(p), tried
    return None, tried


def _read_meshes(h: Any, urdf: str, wanted: list) -> list[tuple[str, np.ndarray]]:
    """The vertices of every collision mesh the core asked for ((link, mesh name) pairs), read
    with trimesh; a mesh not found or unreadable names the URDF, the link and the file."""
    from .mesh import load_points

    base = Path(h._file).parent
    dirs = [os.fspath(base / d) for d in h.package_dirs]
    out: list[tuple[str, np.ndarray]] = []
    for link, name in dict.fromkeys(tuple(w) for w in wanted):
        if any(n == name for n, _ in out):
            continue
        path, tried = mesh_file(name, urdf, dirs)
        if path is None:
            where = "; give the directory that holds its package in 'package_dirs' of " + h._file if name.startswith("package://") else ""
            raise InputError(
                urdf,
                f"link '{link}': collision mesh {name} not found (looked for {tried[0]}"
                + (f" and {len(tried) - 1} more places" if len(tried) > 1 else "")
                + f"){where}",
            )
        try:
            out.append((name, load_points(path)))
        except InputError as e:
            raise InputError(urdf, f"link '{link}': collision mesh {path}: {e.message}") from None
    return out
