"""Hand files (SPEC §7): fingers as DH chains, motors, the joint coupling (piecewise, linear or
synergies) and the closing procedure of SPEC §8; or a URDF (``urdf: PATH``) or an MJCF model
(``mjcf: PATH``, compiled by MuJoCo, ``mjcf.py``) with the palm, tips, motors and fixed joints it
does not carry. Converted to the dicts of ``_core.pyi``; a URDF or MJCF hand is built (and
checked) by the core when the file is loaded."""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Optional, Union

import numpy as np
from pydantic import Field, PrivateAttr, field_validator, model_validator

from . import core, handmodel
from .errors import InputError
from .vocabulary import Detection
from .yamlfile import Count, Path3, Strict, config_error, validate_file

if TYPE_CHECKING:
    from .core import ClosingDict, UrdfHandDict  # (inside HandSpec, `core` is its method)
    from .mjcf import MjcfTree

log = logging.getLogger("pgr")


# --- hand files --------------------------------------------------------------------------------

Seg = tuple[float, float, float, float]


class JointSpec(Strict):
    dh: tuple[float, float, float, float] = Field(description="alpha, a, theta offset, d")
    motor: Optional[str] = None
    segments: Optional[list[Seg]] = None
    linear: Optional[tuple[float, float]] = None
    synergies: Optional[list[float]] = Field(None, description="q = offset + Σ synergies[i] · motor i")
    offset: float = 0.0

    @model_validator(mode="after")
    def _one_coupling(self) -> JointSpec:
        if self.segments is not None and self.linear is not None:
            raise ValueError("give either 'segments' or 'linear', not both")
        if self.synergies is not None and (self.motor is not None or self.segments is not None or self.linear is not None):
            raise ValueError("'synergies' (with 'offset') replaces 'motor', 'segments' and 'linear'")
        if self.synergies is None and self.motor is None:
            raise ValueError("give 'motor' (one-motor coupling) or 'synergies' (linear in every motor)")
        if self.synergies is None and self.offset != 0.0:
            raise ValueError("'offset' goes with 'synergies' (use 'linear: [slope, b]' for one motor)")
        _check_segments(self.segments)
        return self

    def table(self) -> np.ndarray:
        if self.synergies is not None:
            return np.zeros((0, 4))
        return _table(self.segments, self.linear)


def _check_segments(segments: Optional[list[Seg]]) -> None:
    for s in segments or ():
        if not s[0] < s[1]:
            raise ValueError(f"segment {list(s)}: xmin must be < xmax")


def _table(segments: Optional[list[Seg]], linear: Optional[tuple[float, float]]) -> np.ndarray:
    """The (k, 4) coupling table of one motor: the segments, one segment over every motor angle
    (``linear: [slope, b]``), or the identity."""
    if segments is not None:
        return np.array(segments, dtype=np.float64).reshape(-1, 4)
    slope, b = linear if linear is not None else (1.0, 0.0)
    return np.array([[-math.inf, math.inf, slope, b]])


class TableSpec(Strict):
    """A URDF joint's coupling table (overrides its mimic): one motor, ``segments`` or ``linear``."""

    motor: str
    segments: Optional[list[Seg]] = None
    linear: Optional[tuple[float, float]] = None

    @model_validator(mode="after")
    def _one_form(self) -> TableSpec:
        if self.segments is not None and self.linear is not None:
            raise ValueError("give either 'segments' or 'linear', not both")
        _check_segments(self.segments)
        return self


class FingerSpec(Strict):
    name: str
    base: list[list[float]]
    joints: list[JointSpec] = Field(min_length=1)

    @field_validator("base")
    @classmethod
    def _four_by_four(cls, v: list[list[float]]) -> list[list[float]]:
        if len(v) == 3:
            v = [*v, [0.0, 0.0, 0.0, 1.0]]
        if len(v) != 4 or any(len(r) != 4 for r in v):
            raise ValueError("a 4x4 (or 3x4) homogeneous matrix")
        return v


class SlowDownSpec(Strict):
    motor: str
    above: float
    step: float = Field(gt=0)


class ClosingSpec(Strict):
    """How the hand closes on an object (docs: grasp execution). Keys left out keep the core's
    defaults (``_core.defaults()["closing"]``)."""

    detection: Detection = Field("surface", description="surface: capsule links on the exact object; reference: SPEC §8's procedure (the Vizzy reference)")
    reference_quirks: bool = Field(False, description="the reference's quirks (reference detection; the Vizzy hand files)")
    direction: Optional[dict[str, Literal[-1, 0, 1]]] = Field(None, description="motor -> closing direction; 0 or missing: from the joint limits")
    tolerance: Optional[float] = Field(None, gt=0, le=10, description="surface detection: a link this close (mm) touches")
    merge_distance: Optional[float] = Field(None, ge=0, le=1000, description="surface detection: contacts closer than this (mm) are one")
    start: Optional[list[float]] = None
    step: float = Field(0.783, gt=0)
    stop_step: float = Field(0.00875, gt=0)
    max_motor: float = 3.14
    restart_step: float = Field(0.0175, gt=0)
    max_rounds: Count = Field(1000, le=1_000_000)
    slow_down: list[SlowDownSpec] = []
    palm: bool = True


def _no_info() -> core.HandInfo:
    return {}


class HandSpec(Strict):
    _file: str = PrivateAttr("")
    _lines: dict = PrivateAttr(default_factory=dict)
    _urdf_text: str = PrivateAttr("")
    _info: core.HandInfo = PrivateAttr(default_factory=_no_info)  # _core.hand_info of a URDF hand at rest
    _meshes: list[tuple[str, np.ndarray]] = PrivateAttr(default_factory=list)  # (URDF mesh name, vertices): the collision meshes read
    _mjcf: Optional[MjcfTree] = PrivateAttr(None)  # an MJCF hand's model

    name: str = "hand"
    # DH form: motors and fingers; URDF or MJCF form: urdf or mjcf, and palm (motors optional: leader joints)
    motors: Optional[list[str]] = Field(None, min_length=1)
    fingers: Optional[list[FingerSpec]] = Field(None, min_length=1)
    urdf: Optional[str] = Field(None, description="URDF file, relative to this file")
    mjcf: Optional[str] = Field(
        None, description="MuJoCo MJCF file, relative to this file, compiled by MuJoCo (the extra pgr[mujoco]); its bodies are the links"
    )
    palm: Optional[str] = Field(None, description="the palm link (an MJCF hand: the palm body): the root of the fingers, the grasp's world frame")
    tips: Optional[list[str]] = Field(None, min_length=1, description="tip links, one per finger")
    synergies: Optional[dict[str, dict[str, float]]] = Field(None, min_length=1, description="motor -> {leader joint: weight}")
    fixed: dict[str, float] = Field({}, description="leader joints held at a value (rad, mm)")
    base: Optional[list[list[float]]] = Field(None, description="the palm frame in the world, 4x4 (mm)")
    origins: Optional[dict[str, list[list[float]]]] = Field(
        None,
        min_length=1,
        description="URDF joint -> its origin as a 4x4 (or 3x4) matrix, mm, verbatim: replaces the URDF's xyz/rpy (a calibration that is not exactly rigid)",
    )
    couplings: Optional[dict[str, TableSpec]] = Field(None, min_length=1, description="URDF joint -> its coupling table")
    wrist: bool = Field(False, description="SPEC §2's virtual wrist column (a reference hand written as URDF)")
    link_radius: Union[float, dict[str, float]] = Field(0.0, description="link radius for contact detection, mm: one for every finger or per tip link")
    link_geometry: Literal["capsule", "collision"] = Field(
        "capsule",
        description="capsule: each link its segment and link_radius; collision: the URDF's <collision> boxes, cylinders, capsules, spheres and the convex hulls of its meshes (a link without one: its capsule)",
    )
    package_dirs: list[str] = Field(
        [],
        description="directories (relative to this file) holding the packages that package:// mesh names of the URDF refer to; the URDF's own directory and its parents are searched after them",
    )
    tip: Optional[dict[str, Path3]] = Field(
        None, min_length=1, description="tip link -> the end of its finger's last link in the link's frame, mm (a distal link without a frame after it)"
    )
    palm_origin: Optional[Path3] = Field(None, description="start of the palm-contact segments, mm")
    closing: ClosingSpec = ClosingSpec()

    @model_validator(mode="after")
    def _one_form(self) -> HandSpec:
        if self.urdf is not None and self.mjcf is not None:
            raise ValueError("give either 'urdf' or 'mjcf', not both")
        if self.mjcf is not None:
            for k in ("origins", "package_dirs"):
                if getattr(self, k) not in (None, []):
                    raise ValueError(f"'{k}' belongs to a URDF hand (MuJoCo places an MJCF model's bodies and finds its meshes)")
        if not self.is_tree:
            for k in ("palm", "tips", "synergies", "base", "origins", "couplings", "tip", "package_dirs"):
                if getattr(self, k) not in (None, []):
                    form = "a URDF hand (give 'urdf')" if k in ("origins", "package_dirs") else "a URDF or MJCF hand (give 'urdf' or 'mjcf')"
                    raise ValueError(f"'{k}' belongs to {form}")
            if self.link_geometry != "capsule":
                raise ValueError("'link_geometry' belongs to a URDF or MJCF hand (give 'urdf' or 'mjcf')")
            for k in ("fixed", "wrist", "link_radius"):
                if getattr(self, k):
                    raise ValueError(f"'{k}' belongs to a URDF or MJCF hand (give 'urdf' or 'mjcf')")
            if self.motors is None or self.fingers is None:
                raise ValueError("a hand file gives either 'motors' and 'fingers' (DH chains) or 'urdf' (or 'mjcf') and 'palm'")
        else:
            if self.fingers is not None:
                raise ValueError(f"give either 'fingers' (DH chains) or '{self.model_key}', not both")
            if self.palm is None:
                raise ValueError(f"a {self.model_kind} hand needs 'palm' (the {'body' if self.mjcf else 'link'} the fingers grow from)")
            if self.motors is not None and self.synergies is not None:
                raise ValueError("give either 'motors' (leader joints) or 'synergies', not both")
            if self.couplings is not None and self.motors is None:
                raise ValueError("'couplings' need 'motors' (the names their tables use)")
        if self.base is not None and (len(self.base) not in (3, 4) or any(len(r) != 4 for r in self.base)):
            raise ValueError("'base': a 4x4 (or 3x4) homogeneous matrix")
        return self

    @property
    def is_tree(self) -> bool:
        """A URDF or MJCF hand (a tree of links), not DH chains."""
        return self.urdf is not None or self.mjcf is not None

    @property
    def model_key(self) -> str:
        return "mjcf" if self.mjcf is not None else "urdf"

    @property
    def model_kind(self) -> str:
        return "MJCF" if self.mjcf is not None else "URDF"

    def motor_names(self) -> list[str]:
        return list(self._info["motors"]) if self.is_tree else list(self.motors or ())

    def finger_names(self) -> list[str]:
        return list(self._info["tips"]) if self.is_tree else [f.name for f in self.fingers or ()]

    def nq(self) -> int:
        """Columns of the hand Jacobian: a DH hand's joints and wrist, a URDF hand's movable joints."""
        return len(self._info["joints"]) if self.is_tree else 1 + sum(len(f.joints) for f in self.fingers or ())

    def link_names(self, finger: list[int], link: list[int]) -> list[str] | None:
        """The URDF link (MJCF body) of each contact label (the palm link for link 0); None for a DH hand."""
        if not self.is_tree:
            return None
        assert self.palm is not None  # a tree hand has its palm (_one_form)
        links = self._info["finger_links"]
        return [self.palm if k == 0 else links[f - 1][k - 1] for f, k in zip(finger, link)]

    def model_path(self) -> str:
        """The URDF or MJCF file, as the hand file names it."""
        return os.fspath(Path(self._file).parent / (self.mjcf or self.urdf or ""))

    def core(self) -> core.AnyHand:
        """The hand dict of ``_core.execute_grasps`` / ``_core.posegrid``."""
        if self.is_tree:
            return self._urdf_core()
        assert self.motors is not None  # a DH hand has its motors (_one_form)
        index: dict[str | None, int] = {m: i for i, m in enumerate(self.motors)}  # a joint of synergies has no motor: 0
        fingers: list[core.FingerDictLinear] = [
            {
                "base": np.array(f.base, dtype=np.float64),
                "dh": np.array([j.dh for j in f.joints], dtype=np.float64),
                "motor": np.array([index.get(j.motor, 0) for j in f.joints], dtype=np.float64),
                "segments": [j.table() for j in f.joints],
                "linear": [None if j.synergies is None else np.array([j.offset, *j.synergies]) for j in f.joints],
            }
            for f in self.fingers or ()
        ]
        return {"n_motors": len(self.motors), "palm_origin": list(self.palm_origin or (0.0, 0.0, 0.0)), "fingers": fingers}

    def _urdf_core(self) -> UrdfHandDict:
        assert self.palm is not None  # a tree hand has its palm (_one_form)
        base = None
        if self.base is not None:
            base = np.array(self.base if len(self.base) == 4 else [*self.base, [0.0, 0.0, 0.0, 1.0]], dtype=np.float64)
        motors: Optional[list[tuple[str, list[tuple[str, float]]]]]
        if self.synergies is not None:
            motors = [(name, list(w.items())) for name, w in self.synergies.items()]
        elif self.motors is not None:
            motors = [(m, [(m, 1.0)]) for m in self.motors]
        else:
            motors = self._mjcf.motors if self._mjcf is not None else None
        origins: list[tuple[str, np.ndarray | list[list[float]]]] = [*(self.origins or {}).items(), *(self._mjcf.origins if self._mjcf is not None else [])]
        origin = self.palm_origin if self.palm_origin is not None else (tuple(base[:3, 3]) if base is not None else (0.0, 0.0, 0.0))
        tables = [(j, t.motor, _table(t.segments, t.linear)) for j, t in (self.couplings or {}).items()]
        hand: core.UrdfHandDict = {
            "palm": self.palm,
            "tips": self.tips,
            "motors": motors,
            "fixed": list(self.fixed.items()),
            "base": base,
            "palm_origin": list(origin),
            "origins": origins,
            "tables": tables,
            "wrist": self.wrist,
            "radius": self.link_radius if isinstance(self.link_radius, float) else 0.0,
            "radii": list(self.link_radius.items()) if isinstance(self.link_radius, dict) else [],
            "tip_points": [(k, list(v)) for k, v in (self.tip or {}).items()],
            "collision": self.link_geometry == "collision",
            "meshes": self._meshes,
        }
        # the model's source first, then the keys above (the order the core has always been given)
        return {"tree": self._mjcf.tree, **hand} if self._mjcf is not None else {"urdf": self._urdf_text, **hand}

    def error(self, loc: tuple, message: str) -> InputError:
        """An InputError located at key ``loc`` of the hand file."""
        return config_error(self._file, self._lines, loc, message)

    def closing_core(self, reference_quirks: Optional[bool] = None, detection: Optional[Detection] = None) -> ClosingDict:
        """The closing dict of the core; ``reference_quirks`` and ``detection`` (a config's
        keys) override the hand file's when given."""
        c = self.closing if detection is None else self.closing.model_copy(update={"detection": detection})
        names = self.motor_names()
        index = {m: i for i, m in enumerate(names)}
        out: core.ClosingDict = {
            "detection": c.detection,
            "step": c.step,
            "stop_step": c.stop_step,
            "max_motor": c.max_motor,
            "restart_step": c.restart_step,
            "max_rounds": c.max_rounds,
            "palm": c.palm,
        }
        if c.tolerance is not None:
            out["tolerance"] = c.tolerance
        if c.merge_distance is not None:
            out["merge_distance"] = c.merge_distance
        out["reference_quirks"] = c.reference_quirks if reference_quirks is None else reference_quirks
        if c.direction is not None:
            out["direction"] = np.array([float(c.direction.get(m, 0)) for m in names], dtype=np.float64)
        out["slow_down"] = np.array([[index[s.motor], s.above, s.step] for s in c.slow_down], dtype=np.float64).reshape(-1, 3)
        if c.start is not None:
            out["start"] = np.array(c.start, dtype=np.float64)
        return out


RIGID_TOL = 1e-3  # largest entry of R Rᵀ − I of an `origins` or `base` matrix (docs/guides/hands.md)
_RIGID_TOL_TEXT = "1e-3"


def _not_rigid(m: Any) -> Optional[str]:
    """Why the rotation part of a 3x4 or 4x4 matrix is not a rotation within RIGID_TOL (a
    reflection, or R Rᵀ off the identity); None when it is, or when the core will refuse the
    matrix for its shape or entries."""
    try:
        a = np.array(m, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if a.ndim != 2 or a.shape not in ((3, 4), (4, 4)) or not np.isfinite(a).all():
        return None
    r = a[:3, :3]
    off = float(np.abs(r @ r.T - np.eye(3)).max())
    if not off <= RIGID_TOL:
        return f"its rotation part is not a rotation: R Rᵀ differs from the identity by {off:.2e} (at most {_RIGID_TOL_TEXT} is accepted)"
    if np.linalg.det(r) < 0:
        return "its rotation part is a reflection (determinant < 0), not a rotation"
    return None


def _check_rigid(h: HandSpec) -> None:
    """A URDF hand's `origins` and `base` (a DH finger's `base`: :func:`_check_hand`): rotations within RIGID_TOL, for the Jacobian's columns
    a × (p − o) treat them as rotations (then J is the derivative of the contact points to about
    that, relative); a calibration rounded to 4 decimals passes."""
    for joint, m in (h.origins or {}).items():
        why = _not_rigid(m)
        if why is not None:
            raise h.error(("origins", joint), f"joint '{joint}': origin matrix: {why}")
    why = _not_rigid(h.base) if h.base is not None else None
    if why is not None:
        raise h.error(("base",), why)


def _check_hand(h: HandSpec, file: str | os.PathLike[str], lines: dict[tuple, int]) -> None:
    """Cross-key checks, located at the offending key."""

    def fail(loc: tuple, msg: str) -> None:
        raise config_error(file, lines, loc, msg)

    motors = h.motor_names()
    if len(set(motors)) != len(motors):
        fail(("motors",), "motor names must be unique")
    known = f"(motors: {', '.join(motors)})"
    names = [finger.name for finger in h.fingers or ()]
    for f, name in enumerate(names):
        if name in names[:f]:
            fail(("fingers", f, "name"), f"finger name {name!r} is given twice (finger {names.index(name) + 1} and {f + 1}): names must be unique")
    for f, finger in enumerate(h.fingers or ()):
        why = _not_rigid(finger.base)
        if why is not None:
            fail(("fingers", f, "base"), f"finger '{finger.name}': base matrix: {why}")
        for j, joint in enumerate(finger.joints):
            if joint.synergies is not None:
                if len(joint.synergies) != len(motors):
                    fail(("fingers", f, "joints", j, "synergies"), f"needs {len(motors)} slopes, one per motor {known}")
            elif joint.motor not in motors:
                fail(("fingers", f, "joints", j, "motor"), f"unknown motor {joint.motor!r} {known}")
    for k, s in enumerate(h.closing.slow_down):
        if s.motor not in motors:
            fail(("closing", "slow_down", k, "motor"), f"unknown motor {s.motor!r} {known}")
    if h.closing.start is not None and len(h.closing.start) != len(motors):
        fail(("closing", "start"), f"needs {len(motors)} motor angles, one per motor")
    for m in h.closing.direction or {}:
        if m not in motors:
            fail(("closing", "direction", m), f"unknown motor {m!r} {known}")


def load_hand(path: str | os.PathLike[str]) -> HandSpec:
    spec, lines = validate_file(HandSpec, path)
    spec._file, spec._lines = os.fspath(path), lines
    if spec.is_tree:
        handmodel.read_model(spec)
        _check_rigid(spec)
        handmodel.build(spec)
    _check_hand(spec, path, lines)
    return spec
