"""YAML configuration files: hand models, ``pgr grasp`` pose lists, ``pgr posegrid`` studies.

Files are parsed with the YAML node marks kept, validated with pydantic, and every error names
the file, the line and the key: ``FILE: line N: key 'grid.x.step': message`` (an InputError,
exit code 2). The models convert to the plain dicts the Rust core takes (``_core.pyi``).
"""

from __future__ import annotations

import codecs
import math
import os
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, field_validator, model_validator

from .api import check_bounds
from .errors import InputError, OptionError
from .limits import DEFAULT_MAX_CELLS, DEFAULT_MAX_POSES, DEFAULT_MAX_SAMPLES, MAX_ALIAS_VALUES, MAX_YAML_BYTES
from .paths import check_input
from .vocabulary import DEFAULT_FMAX, DEFAULT_FMIN, DEFAULT_GRAVITY, DEFAULT_MU, HEURISTICS, VARIATION_DEFAULTS, Heuristic, Method, Objective, ObjectType

Path3 = tuple[float, float, float]


# --- YAML with line numbers -------------------------------------------------------------------

_MAP_TAG, _SEQ_TAG = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"


class _YamlProblem(Exception):
    def __init__(self, line: int, message: str) -> None:
        super().__init__(f"line {line}: {message}")


class _Builder:
    """The Python value of a composed YAML node graph, with the line of every key path.

    PyYAML's SafeLoader parses (and constructs the scalars); the collections are built here,
    so that a duplicate key (refused, naming both lines), a non-scalar key, a collection that
    contains itself (a recursive alias) and an alias bomb (aliases repeating more than
    MAX_ALIAS_VALUES values) stop with one located line instead of silently or by exhaustion.
    """

    def __init__(self, loader: yaml.SafeLoader) -> None:
        self.loader = loader
        self.lines: dict[tuple, int] = {}
        self.seen: set[int] = set()  # nodes built at least once
        self.open: set[int] = set()  # collections being built (the current branch)
        self.built = 0  # values built, alias repeats included

    def build(self, node: yaml.Node, path: tuple = ()) -> Any:
        line = node.start_mark.line + 1
        self.lines.setdefault(path, line)
        self.built += 1
        self.seen.add(id(node))
        if self.built - len(self.seen) > MAX_ALIAS_VALUES:
            raise _YamlProblem(line, f"aliases repeat more than {MAX_ALIAS_VALUES:,} values (an alias bomb?); refused")
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node)
        if id(node) in self.open:
            raise _YamlProblem(line, "recursive alias: a list or mapping contains itself")
        if node.tag not in (_MAP_TAG, _SEQ_TAG):
            raise _YamlProblem(line, f"tag {node.tag!r} is not supported here")
        self.open.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return [self.build(v, path + (i,)) for i, v in enumerate(node.value)]
            out: dict[Any, Any] = {}
            first: dict[Any, int] = {}
            for k, v in node.value:
                key_line = k.start_mark.line + 1
                if not isinstance(k, yaml.ScalarNode):
                    raise _YamlProblem(key_line, "a key must be a plain value (a name or a number), not a list or mapping")
                key = self.scalar(k)
                if key in first:
                    raise _YamlProblem(key_line, f"key {key!r} is repeated (first at line {first[key]})")
                first[key] = key_line
                self.lines[path + (key,)] = key_line
                out[key] = self.build(v, path + (key,))
            return out
        finally:
            self.open.discard(id(node))

    def scalar(self, node: yaml.ScalarNode) -> Any:
        try:
            return self.loader.construct_object(node, deep=True)
        except (ValueError, OverflowError) as e:  # e.g. the date 2001-13-01
            raise _YamlProblem(node.start_mark.line + 1, f"cannot read the value {node.value!r}: {e}") from None


def _read_text(path: str | os.PathLike[str]) -> str:
    check_input(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_YAML_BYTES + 1)
    except OSError as e:
        raise InputError(path, f"cannot read: {e.strerror or e}") from None
    if len(data) > MAX_YAML_BYTES:
        raise InputError(path, f"larger than {MAX_YAML_BYTES // 2**20} MiB: refused (not a config or hand file?)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        utf16 = data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE))
        hint = "the file is UTF-16: save it as UTF-8" if utf16 else "save the file as UTF-8"
        raise InputError(path, f"line {line}: not UTF-8 text (byte 0x{data[e.start]:02x}); {hint}") from None


def _yaml_problem(e: yaml.YAMLError, text: str) -> str:
    mark = getattr(e, "problem_mark", None)
    if mark is not None:
        context, where = getattr(e, "context", None), getattr(e, "context_mark", None)
        if context and where is not None:
            context += f" (line {where.line + 1})"
        problem = ", ".join(p for p in (context, getattr(e, "problem", None)) if p) or str(e)
        return f"line {mark.line + 1}: not valid YAML: {problem}"
    if isinstance(e, yaml.reader.ReaderError):
        line = text.count("\n", 0, e.position) + 1
        return f"line {line}: character {e.character:#06x} is not allowed in YAML"
    return f"not valid YAML: {e}"


def load_yaml(path: str | os.PathLike[str]) -> tuple[Any, dict[tuple, int]]:
    """The document of ``path`` and the line of every key path in it (InputError otherwise)."""
    text = _read_text(path)
    loader = None
    try:
        loader = yaml.SafeLoader(text)
        node = loader.get_single_node()
        if node is None:
            raise InputError(path, "line 1: the file is empty")
        builder = _Builder(loader)
        return builder.build(node), builder.lines
    except yaml.YAMLError as e:
        raise InputError(path, _yaml_problem(e, text)) from None
    except _YamlProblem as e:
        raise InputError(path, str(e)) from None
    except RecursionError:
        raise InputError(path, "lists or mappings nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()


def _config_error(file: str | os.PathLike[str], lines: dict[tuple, int], loc: tuple, message: str) -> InputError:
    prefix = tuple(loc)
    while prefix and prefix not in lines:
        prefix = prefix[:-1]
    line = lines.get(prefix, 1)
    key = ".".join(str(k) for k in loc) or "(document)"
    return InputError(file, f"line {line}: key {key!r}: {message}")


def _validate(model: type[BaseModel], file: str | os.PathLike[str]) -> tuple[Any, dict[tuple, int]]:
    data, lines = load_yaml(file)
    try:
        return model.model_validate(data), lines
    except ValidationError as e:
        err = e.errors()[0]
        loc = tuple(k for k in err["loc"] if not (isinstance(k, str) and k.startswith(("function-", "tagged-union"))))
        msg = err["msg"].removeprefix("Value error, ")
        raise _config_error(file, lines, loc, msg) from None


MAX_INT = 2**31 - 1  # every integer key is bounded (the core takes 32-bit counts and labels)
Count = Annotated[int, Field(ge=1, le=MAX_INT)]
Label = Annotated[int, Field(ge=0, le=MAX_INT)]
Alpha = Annotated[float, Field(ge=0, le=1, description="fraction of a link in [0, 1]; SPEC §11 puts contacts at 0, a link's start")]


class _Strict(BaseModel):
    """Base of every config and hand-file model: unknown keys are refused, and so is a
    non-finite number (.nan, .inf) in any float, at any depth."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


# --- hand files --------------------------------------------------------------------------------

Seg = tuple[float, float, float, float]


class JointSpec(_Strict):
    dh: tuple[float, float, float, float] = Field(description="alpha, a, theta offset, d")
    motor: Optional[str] = None
    segments: Optional[list[Seg]] = None
    linear: Optional[tuple[float, float]] = None
    synergies: Optional[list[float]] = Field(None, description="q = offset + Σ synergies[i] · motor i")
    offset: float = 0.0

    @model_validator(mode="after")
    def _one_coupling(self) -> "JointSpec":
        if self.segments is not None and self.linear is not None:
            raise ValueError("give either 'segments' or 'linear', not both")
        if self.synergies is not None and (self.motor is not None or self.segments is not None or self.linear is not None):
            raise ValueError("'synergies' (with 'offset') replaces 'motor', 'segments' and 'linear'")
        if self.synergies is None and self.motor is None:
            raise ValueError("give 'motor' (one-motor coupling) or 'synergies' (linear in every motor)")
        if self.synergies is None and self.offset != 0.0:
            raise ValueError("'offset' goes with 'synergies' (use 'linear: [slope, b]' for one motor)")
        for s in self.segments or ():
            if not s[0] < s[1]:
                raise ValueError(f"segment {list(s)}: xmin must be < xmax")
        return self

    def table(self) -> np.ndarray:
        if self.synergies is not None:
            return np.zeros((0, 4))
        if self.segments is not None:
            return np.array(self.segments, dtype=np.float64).reshape(-1, 4)
        slope, b = self.linear if self.linear is not None else (1.0, 0.0)
        return np.array([[-math.inf, math.inf, slope, b]])


class FingerSpec(_Strict):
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


class SlowDownSpec(_Strict):
    motor: str
    above: float
    step: float = Field(gt=0)


class ClosingSpec(_Strict):
    start: Optional[list[float]] = None
    step: float = Field(0.783, gt=0)
    stop_step: float = Field(0.00875, gt=0)
    max_motor: float = 3.14
    restart_step: float = Field(0.0175, gt=0)
    max_rounds: Count = Field(1000, le=1_000_000)
    slow_down: list[SlowDownSpec] = []
    palm: bool = True


class HandSpec(_Strict):
    _file: str = PrivateAttr("")
    _lines: dict = PrivateAttr(default_factory=dict)

    name: str = "hand"
    motors: list[str] = Field(min_length=1)
    fingers: list[FingerSpec] = Field(min_length=1)
    palm_origin: Path3 = Field((0.0, 0.0, 0.0), description="start of the palm-contact segments, mm")
    closing: ClosingSpec = ClosingSpec()

    def core(self) -> dict[str, Any]:
        """The hand dict of ``_core.execute_grasps`` / ``_core.posegrid``."""
        index = {m: i for i, m in enumerate(self.motors)}
        return {
            "n_motors": len(self.motors),
            "palm_origin": list(self.palm_origin),
            "fingers": [
                {
                    "base": np.array(f.base, dtype=np.float64),
                    "dh": np.array([j.dh for j in f.joints], dtype=np.float64),
                    "motor": np.array([index.get(j.motor, 0) for j in f.joints], dtype=np.float64),
                    "segments": [j.table() for j in f.joints],
                    "linear": [None if j.synergies is None else np.array([j.offset, *j.synergies]) for j in f.joints],
                }
                for f in self.fingers
            ],
        }

    def error(self, loc: tuple, message: str) -> InputError:
        """An InputError located at key ``loc`` of the hand file."""
        return _config_error(self._file, self._lines, loc, message)

    def core_error_loc(self, e: Any) -> tuple:
        """The hand-file key of a core error about the hand or its closing options."""
        if e.input == "closing":
            return ("closing", e.field)
        where = e.where_ or ()
        if where and where[0] == "joint":
            return ("fingers", where[1] - 1, "joints", where[2] - 1) + ((e.field,) if e.field in ("dh", "motor", "segments", "linear", "synergies") else ())
        if where and where[0] == "finger":
            return ("fingers", where[1] - 1) + ((e.field,) if e.field == "base" else ())
        return (e.field,) if e.field in ("palm_origin", "motors", "fingers") else ()

    def closing_core(self, reference_quirks: bool = True) -> dict[str, Any]:
        c = self.closing
        index = {m: i for i, m in enumerate(self.motors)}
        out: dict[str, Any] = {
            k: getattr(c, k) for k in ("step", "stop_step", "max_motor", "restart_step", "max_rounds", "palm")
            if getattr(c, k) is not None
        }
        out["quirk_previous_pose"] = reference_quirks
        out["slow_down"] = np.array([[index[s.motor], s.above, s.step] for s in c.slow_down], dtype=np.float64).reshape(-1, 3)
        if c.start is not None:
            out["start"] = np.array(c.start, dtype=np.float64)
        return out


def _check_hand(h: HandSpec, file: str | os.PathLike[str], lines: dict[tuple, int]) -> None:
    """Cross-key checks, located at the offending key."""
    def fail(loc: tuple, msg: str) -> None:
        raise _config_error(file, lines, loc, msg)

    if len(set(h.motors)) != len(h.motors):
        fail(("motors",), "motor names must be unique")
    known = f"(motors: {', '.join(h.motors)})"
    for f, finger in enumerate(h.fingers):
        for j, joint in enumerate(finger.joints):
            if joint.synergies is not None:
                if len(joint.synergies) != len(h.motors):
                    fail(("fingers", f, "joints", j, "synergies"), f"needs {len(h.motors)} slopes, one per motor {known}")
            elif joint.motor not in h.motors:
                fail(("fingers", f, "joints", j, "motor"), f"unknown motor {joint.motor!r} {known}")
    for k, s in enumerate(h.closing.slow_down):
        if s.motor not in h.motors:
            fail(("closing", "slow_down", k, "motor"), f"unknown motor {s.motor!r} {known}")
    if h.closing.start is not None and len(h.closing.start) != len(h.motors):
        fail(("closing", "start"), f"needs {len(h.motors)} motor angles, one per motor")


def load_hand(path: str | os.PathLike[str]) -> HandSpec:
    spec, lines = _validate(HandSpec, path)
    _check_hand(spec, path, lines)
    spec._file, spec._lines = os.fspath(path), lines
    return spec


# --- objects, pose lists, grids ----------------------------------------------------------------

class ObjectSpec(_Strict):
    type: ObjectType
    dims: Optional[Path3] = None
    radius: Optional[float] = Field(None, gt=0)
    height: Optional[float] = Field(None, gt=0)
    rpy_deg: Path3 = (0.0, 0.0, 0.0)

    @model_validator(mode="after")
    def _sizes(self) -> "ObjectSpec":
        need = {"cube": ("dims",), "sphere": ("radius",), "cylinder": ("radius", "height")}[self.type]
        for k in need:
            if getattr(self, k) is None:
                raise ValueError(f"a {self.type} needs '{k}'")
        if self.dims is not None and min(self.dims) <= 0:
            raise ValueError("edge lengths must be > 0")
        return self

    def core(self, center: Path3 | None = None, rpy_deg: Path3 | None = None) -> dict[str, Any]:
        d: dict[str, Any] = {"type": self.type}
        if self.dims is not None:
            d["dims"] = list(self.dims)
        if self.radius is not None:
            d["radius"] = self.radius
        if self.height is not None:
            d["height"] = self.height
        d["rpy"] = [math.radians(a) for a in (rpy_deg if rpy_deg is not None else self.rpy_deg)]
        if center is not None:
            d["center"] = list(center)
        return d


class _Common(_Strict):
    _file: str = PrivateAttr("")
    _lines: dict = PrivateAttr(default_factory=dict)
    _hand_file: str = PrivateAttr("")

    hand: str = Field(description="hand file, relative to this file")
    object: Optional[ObjectSpec] = None
    mu: float = Field(DEFAULT_MU, description="checked by api.check_bounds, as the options of pgr evaluate")
    fmin: float = DEFAULT_FMIN
    fmax: float = DEFAULT_FMAX
    reference_quirks: bool = Field(True, description="ring finger tested at the previous pose (SPEC §8)")
    mass_kg: float = Field(0.0, ge=0, description="the object's mass: executed grasps carry its weight as their wrench")
    com_offset_mm: Path3 = Field((0.0, 0.0, 0.0), description="centre of mass from the object centre, object frame")
    gravity: Path3 = Field(DEFAULT_GRAVITY, description="m/s², world frame")

    def error(self, loc: tuple, message: str) -> InputError:
        """An InputError located at key ``loc`` of the file this config was read from."""
        return _config_error(self._file, self._lines, loc, message)

    def weight_core(self) -> dict[str, Any] | None:
        """The weight dict of ``_core.execute_grasps`` / ``_core.posegrid`` (None: no load)."""
        if self.mass_kg == 0:
            return None
        return {"mass_kg": self.mass_kg, "gravity": list(self.gravity), "com_offset_mm": list(self.com_offset_mm)}

    def inputs(self) -> dict[str, str]:
        """The files the run reads, with their roles (for ``paths.check_output``)."""
        return {self._file: "the config", self._hand_file: "the hand file"}


class PoseSpec(_Strict):
    id: str
    center: Path3
    rpy_deg: Path3 = (0.0, 0.0, 0.0)
    object: Optional[ObjectSpec] = None


class ContactGraspSpec(_Strict):
    id: str
    contacts: list[tuple[Label, Label, Alpha]] = Field(min_length=1, description="(finger, link, alpha); link 0 = palm")
    center: Optional[Path3] = Field(None, description="object centre; default the mean of the contacts")
    normals: Optional[list[Path3]] = Field(None, description="default: from each contact towards the centre")

    @model_validator(mode="after")
    def _normals(self) -> "ContactGraspSpec":
        if self.normals is not None and len(self.normals) != len(self.contacts):
            raise ValueError(f"{len(self.normals)} normals for {len(self.contacts)} contacts")
        return self


def _whole_steps(span: float, step: float) -> int | float:
    """floor(span / step), as the core counts steps (1e-9 slack); +inf when it overflows."""
    ratio = span / step
    return math.floor(ratio + 1e-9) if math.isfinite(ratio) else math.inf


def _shown(n: int | float) -> str:
    return f"{n:,}" if n < 10**15 else "more than 10^15"


def _check_limit(cfg: "_Common", loc: tuple, count: int | float, limit: int, what: str, option: str) -> None:
    if count > limit:
        raise cfg.error(loc, f"{what.format(_shown(count))}, over {option} {limit:,}; raise the option to run it")


class GraspConfig(_Common):
    """``pgr grasp``: either ``poses`` of the object (the hand closes on it, SPEC §8) or
    ``contact_grasps`` given by their contacts (SPEC §11) with the hand at ``motors``."""

    poses: Optional[list[PoseSpec]] = Field(None, min_length=1)
    contact_grasps: Optional[list[ContactGraspSpec]] = Field(None, min_length=1)
    motors: Optional[list[float]] = Field(None, description="hand pose of contact_grasps; default the closing start, else zeros")

    @model_validator(mode="after")
    def _one_kind(self) -> "GraspConfig":
        if (self.poses is None) == (self.contact_grasps is None):
            raise ValueError("give either 'poses' (hand closing on the object) or 'contact_grasps' (explicit contacts)")
        if self.poses is not None and self.object is None and any(p.object is None for p in self.poses):
            raise ValueError("'poses' need an 'object' (at the top or in every pose)")
        return self

    def check_limits(self, max_poses: int = DEFAULT_MAX_POSES) -> None:
        """Refuse more than ``max_poses`` poses (or contact grasps)."""
        key, items = ("poses", self.poses) if self.poses is not None else ("contact_grasps", self.contact_grasps)
        _check_limit(self, (key,), len(items or ()), max_poses, f"{{}} {key.replace('_', ' ')}", "--max-poses")


class RangeSpec(_Strict):
    start: float
    stop: float
    step: float = Field(gt=0)

    @model_validator(mode="after")
    def _order(self) -> "RangeSpec":
        if self.stop < self.start:
            raise ValueError("stop must be >= start")
        return self

    def count(self) -> int | float:
        """Number of values (stop included), computed, not listed: +inf when it overflows."""
        return _whole_steps(self.stop - self.start, self.step) + 1

    def values(self) -> np.ndarray:
        return self.start + self.step * np.arange(self.count())


class GridSpec(_Strict):
    x: RangeSpec
    y: RangeSpec
    z: float


class VariationSpec(_Strict):
    """SPEC §9's variation study; a missing key keeps the core's default
    (``vocabulary.VARIATION_DEFAULTS``: symmetric, 3 mm, 1.6°, kmax 10, psi 3; window 5 mm / 1 mm,
    5° / 1°)."""

    method: Optional[Method] = None
    pos_step_mm: Optional[float] = Field(None, gt=0)
    rot_step_deg: Optional[float] = Field(None, gt=0)
    kmax: Optional[Count] = None
    psi: Optional[float] = Field(None, ge=0)
    palm_lift: Optional[bool] = Field(None, description="default: true for power grasps (object on the palm)")
    window_pos_half_mm: Optional[float] = Field(None, gt=0)
    window_pos_step_mm: Optional[float] = Field(None, gt=0)
    window_rot_half_deg: Optional[float] = Field(None, gt=0)
    window_rot_step_deg: Optional[float] = Field(None, gt=0)

    def value(self, key: str) -> Any:
        """The value of ``key`` (config units: mm, deg), the core's default when not given."""
        v = getattr(self, key)
        if v is not None:
            return v
        core_key = key.removesuffix("_mm").removesuffix("_deg")
        d = VARIATION_DEFAULTS[core_key]
        return math.degrees(d) if key.endswith("_deg") else d

    def samples_per_cell(self, precision: bool) -> int | float:
        """Most grasp executions of one cell: the initial pose, then up to n displaced poses on
        each side of each varied axis (x, y, z if precision; roll, pitch, yaw)."""
        if self.value("method") == "window":
            n_pos = _whole_steps(self.value("window_pos_half_mm"), self.value("window_pos_step_mm"))
            n_rot = _whole_steps(self.value("window_rot_half_deg"), self.value("window_rot_step_deg"))
        else:
            n_pos = n_rot = self.value("kmax")
        return 1 + 2 * ((3 if precision else 2) * n_pos + 3 * n_rot)


class NoiseSpec(_Strict):
    """Monte Carlo pose noise of every cell (issue 13): Gaussian σ per axis, samples, seed, ψ."""

    pos_sigma_mm: Path3 = Field((1.0, 1.0, 0.0), description="σ of x, y, z, mm")
    rot_sigma_deg: Path3 = Field((1.0, 1.0, 1.0), description="σ of roll, pitch, yaw, degrees")
    samples: int = Field(100, ge=1, le=100_000)
    seed: int = Field(0, ge=0, lt=2**63)
    psi: Optional[float] = Field(None, ge=0, description="success: PGR >= PGR - psi; default the variation's psi")

    @field_validator("pos_sigma_mm", "rot_sigma_deg")
    @classmethod
    def _non_negative(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if any(x < 0 for x in v):
            raise ValueError("a σ is >= 0")
        return v


class PosegridConfig(_Common):
    object: ObjectSpec
    grid: GridSpec
    grasp_type: Literal["power", "precision"] = "power"
    variation: VariationSpec = VariationSpec()
    heuristic: Union[Heuristic, str] = Field("bf", description="bf, h1..h4, or a heuristic file of pgr learn (relative to this file)")
    objective: Objective = "syngrasp"
    compat: Optional[Literal["syngrasp"]] = None
    plot_cell: Optional[tuple[float, float]] = Field(None, description="(x, y) of the 3D picture; default: best PGRPoseVar")
    noise: Optional[NoiseSpec] = None
    _learned: Any = PrivateAttr(None)  # the LearnedHeuristic of a heuristic file

    def heuristic_core(self) -> dict[str, Any]:
        """The heuristic arguments of ``_core.posegrid``: a name, or "learned" and its patterns."""
        if self._learned is None or self.heuristic in HEURISTICS:  # (-H on the command line wins)
            return {"heuristic": self.heuristic}
        return {"heuristic": "learned", "patterns": list(self._learned.patterns)}

    def inputs(self) -> dict[str, str]:
        files = super().inputs()
        if self._learned is not None and self.heuristic not in HEURISTICS:
            files[self._learned.path] = "the heuristic file"
        return files

    def noise_core(self) -> dict[str, Any] | None:
        """The noise dict of ``_core.posegrid`` (rad), None without a ``noise`` section."""
        n = self.noise
        if n is None:
            return None
        return {"pos_sigma_mm": list(n.pos_sigma_mm), "rot_sigma": [math.radians(v) for v in n.rot_sigma_deg],
                "samples": n.samples, "seed": n.seed, "psi": n.psi if n.psi is not None else self.variation.value("psi")}

    def n_cells(self) -> int | float:
        return self.grid.x.count() * self.grid.y.count()

    def check_limits(self, max_cells: int = DEFAULT_MAX_CELLS, max_samples: int = DEFAULT_MAX_SAMPLES) -> None:
        """Refuse, before anything is allocated, a grid with more than ``max_cells`` cells or a
        variation of more than ``max_samples`` grasp executions per cell."""
        x, y = self.grid.x.count(), self.grid.y.count()
        sizes = f"{x:,} x {y:,} = " if x * y < 10**15 else ""
        _check_limit(self, ("grid",), x * y, max_cells, sizes + "{} cells", "--max-cells")
        samples = self.variation.samples_per_cell(self.grasp_type == "precision")
        _check_limit(self, ("variation",), samples, max_samples, "up to {} grasp executions per cell", "--max-samples")

    def centers(self) -> np.ndarray:
        xs, ys = self.grid.x.values(), self.grid.y.values()
        return np.array([(x, y, self.grid.z) for y in ys for x in xs], dtype=np.float64).reshape(-1, 3)

    def variation_core(self) -> dict[str, Any]:
        """The variation dict of ``_core.posegrid``: the keys given, in mm and rad (the core
        keeps its defaults for the others), the grasp type and the palm lift."""
        v = self.variation
        out: dict[str, Any] = {}
        for key in ("method", "pos_step_mm", "rot_step_deg", "kmax", "psi", "window_pos_half_mm", "window_pos_step_mm",
                    "window_rot_half_deg", "window_rot_step_deg"):
            value = getattr(v, key)
            if value is not None:
                out[key.removesuffix("_mm").removesuffix("_deg")] = math.radians(value) if key.endswith("_deg") else value
        out["palm_lift"] = v.palm_lift if v.palm_lift is not None else self.grasp_type == "power"
        out["precision"] = self.grasp_type == "precision"
        return out


def _with_hand(model: type[_Common], path: str | os.PathLike[str]):
    cfg, lines = _validate(model, path)
    cfg._file, cfg._lines = os.fspath(path), lines
    try:
        check_bounds(cfg.mu, cfg.fmin, cfg.fmax, names={k: k for k in ("mu", "fmin", "fmax")})
    except OptionError as e:
        raise cfg.error((e.option,), e.message) from None
    hand_path = Path(path).parent / cfg.hand
    try:
        check_input(hand_path)
    except InputError as e:
        raise cfg.error(("hand",), f"hand file {hand_path}: {e.message}") from None
    cfg._hand_file = os.fspath(hand_path)
    return cfg, load_hand(hand_path)


def load_grasp_config(path: str | os.PathLike[str]) -> tuple[GraspConfig, HandSpec]:
    return _with_hand(GraspConfig, path)


def load_posegrid_config(path: str | os.PathLike[str]) -> tuple[PosegridConfig, HandSpec]:
    cfg, hand = _with_hand(PosegridConfig, path)
    if cfg.heuristic not in HEURISTICS:  # a learned heuristic's file (pgr learn)
        from .learn import load_heuristic

        learned = Path(path).parent / cfg.heuristic
        if not learned.is_file():
            raise cfg.error(("heuristic",), f"{cfg.heuristic!r} is neither {', '.join(HEURISTICS)} nor a heuristic file ({learned}: no such file)")
        cfg._learned = load_heuristic(learned)
    return cfg, hand
