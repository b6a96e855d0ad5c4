"""The configs of ``pgr grasp`` (pose lists, contact grasps) and ``pgr posegrid`` (grids,
variation, noise), with their loads; their objects are :mod:`pgr_cli.objects`. Read by the one YAML loader of
:mod:`pgr_cli.yamlfile` (errors at file, line and key); hand files are :mod:`pgr_cli.handfile`.
The models convert to the plain dicts the Rust core takes (``_core.pyi``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Annotated, Any, Literal, Optional, TypeVar, Union

import numpy as np
from pydantic import Discriminator, Field, PrivateAttr, Tag, field_validator, model_validator

from . import core
from .errors import InputError, OptionError
from .handfile import HandSpec, load_hand
from .limits import DEFAULT_MAX_CELLS, DEFAULT_MAX_POSES, DEFAULT_MAX_SAMPLES
from .objects import ObjectSpec
from .paths import PathLike, check_input
from .settings import check_bounds
from .vocabulary import DEFAULT_FMAX, DEFAULT_FMIN, DEFAULT_GRAVITY, DEFAULT_MU, HEURISTICS, VARIATION_DEFAULTS, Detection, Heuristic, Method, Objective
from .yamlfile import Alpha, Count, Label, Path3, Strict, config_error, validate_file

__all__ = ["GraspConfig", "HandSpec", "NoiseSpec", "PosegridConfig", "load_grasp_config", "load_hand", "load_posegrid_config"]


# --- pose lists, grids (objects: pgr_cli.objects) ---------------------------------------------


class _Common(Strict):
    _file: str = PrivateAttr("")
    _lines: dict = PrivateAttr(default_factory=dict)
    _hand_file: str = PrivateAttr("")
    _model_file: str = PrivateAttr("")  # a URDF or MJCF hand's model file
    _model_kind: str = PrivateAttr("URDF")
    _mesh_files: list = PrivateAttr(default_factory=list)  # mesh objects' files

    hand: str = Field(description="hand file, relative to this file")
    object: Optional[ObjectSpec] = None
    mu: float = Field(DEFAULT_MU, description="checked as the options --mu, --fmin and --fmax of pgr evaluate")
    fmin: float = DEFAULT_FMIN
    fmax: float = DEFAULT_FMAX
    reference_quirks: Optional[bool] = Field(None, description="the reference's quirks of closing (SPEC §8); default: the hand file's closing.reference_quirks")
    detection: Optional[Detection] = Field(None, description="surface or reference detection; default: the hand file's closing.detection")
    mass_kg: float = Field(0.0, ge=0, description="the object's mass: executed grasps carry its weight as their wrench")
    com_offset_mm: Path3 = Field((0.0, 0.0, 0.0), description="centre of mass from the object centre, object frame")
    gravity: Path3 = Field(DEFAULT_GRAVITY, description="m/s², world frame")

    def error(self, loc: tuple, message: str) -> InputError:
        """An InputError located at key ``loc`` of the file this config was read from."""
        return config_error(self._file, self._lines, loc, message)

    def mass(self) -> float:
        """The object's mass (kg): ``mass_kg``, or its object's density times its volume."""
        if self.object is not None and self.object.density_kg_m3 is not None:
            return self.object.density_kg_m3 * self.object.volume_mm3() * 1e-9
        return self.mass_kg

    def closing_core(self, hand: HandSpec) -> core.ClosingDict:
        """The hand file's closing with this config's overrides (``reference_quirks``, ``detection``)."""
        return hand.closing_core(self.reference_quirks, self.detection)

    def weight_core(self) -> core.WeightDict | None:
        """The weight dict of ``_core.execute_grasps`` / ``_core.posegrid`` (None: no load).
        The centre of mass: ``com_offset_mm`` when given, else the object's own."""
        if self.mass() == 0:
            return None
        com = self.com_offset_mm if "com_offset_mm" in self.model_fields_set or self.object is None else self.object.center_of_mass_mm()
        return {"mass_kg": self.mass(), "gravity": list(self.gravity), "com_offset_mm": list(com)}

    def inputs(self) -> dict[PathLike, str]:
        """The files the run reads, with their roles (for ``paths.check_output``)."""
        files: dict[PathLike, str] = {self._file: "the config", self._hand_file: "the hand file"}
        if self._model_file:
            files[self._model_file] = f"the {self._model_kind} file"
        for f in self._mesh_files:
            files[f] = "a mesh file"
        return files


class PoseSpec(Strict):
    id: str
    center: Path3
    rpy_deg: Optional[Path3] = Field(None, description="the object's orientation at this pose; default: the object's rpy_deg")
    object: Optional[ObjectSpec] = None

    def object_of(self, default: Optional[ObjectSpec]) -> ObjectSpec:
        """The pose's object: its own, else ``default`` (the config's; a config without one gives
        every pose its object, GraspConfig._one_kind)."""
        obj = self.object or default
        assert obj is not None
        return obj

    def rpy(self, default: Optional[ObjectSpec]) -> Path3:
        """The orientation of the pose: its own, else its object's."""
        return self.rpy_deg if self.rpy_deg is not None else self.object_of(default).rpy_deg


def _contact_kind(v: Any) -> str:
    """A contact's form: (finger, link, alpha) or (URDF link or MJCF body name, x, y, z). The tags start
    with "tagged-union" so that a located error names the key without them (yamlfile)."""
    return "tagged-union-link" if isinstance(v, (list, tuple)) and v and isinstance(v[0], str) else "tagged-union-label"


ContactSpec = Annotated[
    Union[Annotated[tuple[Label, Label, Alpha], Tag("tagged-union-label")], Annotated[tuple[str, float, float, float], Tag("tagged-union-link")]],
    Discriminator(_contact_kind),
]


class ContactGraspSpec(Strict):
    id: str

    def core(self) -> core.ContactGraspDict:
        """The contact-grasp dict of ``_core.contact_grasps``."""
        labels = [c if not isinstance(c[0], str) else (1, 1, 0.0) for c in self.contacts]
        d: core.ContactGraspDict = {"contacts": np.array(labels, dtype=np.float64).reshape(-1, 3)}
        points = [(i, c[0], list(c[1:])) for i, c in enumerate(self.contacts) if isinstance(c[0], str)]
        if points:
            d["link_points"] = points
        if self.center is not None:
            d["center"] = np.array(self.center, dtype=np.float64)
        if self.normals is not None:
            d["normals"] = np.array(self.normals, dtype=np.float64)
        return d

    def given_links(self) -> dict[int, str]:
        """The contacts given by a link name: {contact index: link}."""
        return {i: c[0] for i, c in enumerate(self.contacts) if isinstance(c[0], str)}

    contacts: list[ContactSpec] = Field(
        min_length=1, description="(finger, link, alpha), link 0 = palm; or (URDF link or MJCF body, x, y, z): a point in its frame, mm"
    )
    center: Optional[Path3] = Field(None, description="object centre; default the mean of the contacts")
    normals: Optional[list[Path3]] = Field(None, description="default: from each contact towards the centre")

    @model_validator(mode="after")
    def _normals(self) -> ContactGraspSpec:
        if self.normals is not None and len(self.normals) != len(self.contacts):
            raise ValueError(f"{len(self.normals)} normals for {len(self.contacts)} contacts")
        return self


def _whole_steps(span: float, step: float) -> int | float:
    """floor(span / step), as the core counts steps (1e-9 slack); +inf when it overflows."""
    ratio = span / step
    return math.floor(ratio + 1e-9) if math.isfinite(ratio) else math.inf


def _shown(n: int | float) -> str:
    return f"{n:,}" if n < 10**15 else "more than 10^15"


def _check_limit(cfg: _Common, loc: tuple, count: int | float, limit: int, what: str, option: str) -> None:
    if count > limit:
        raise cfg.error(loc, f"{what.format(_shown(count))}, over {option} {limit:,}; raise the option to run it")


class RangeSpec(Strict):
    start: float
    stop: float
    step: float = Field(gt=0)

    @model_validator(mode="after")
    def _order(self) -> RangeSpec:
        if self.stop < self.start:
            raise ValueError("stop must be >= start")
        return self

    def count(self) -> int | float:
        """Number of values (stop included), computed, not listed: +inf when it overflows."""
        return _whole_steps(self.stop - self.start, self.step) + 1

    def values(self) -> np.ndarray:
        return self.start + self.step * np.arange(self.count())


class GridSpec(Strict):
    x: RangeSpec
    y: RangeSpec
    z: float


class VariationSpec(Strict):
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


class NoiseSpec(Strict):
    """Monte Carlo pose noise of every cell: Gaussian σ per axis, samples, seed, ψ."""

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


class _Scored(_Common):
    """What scores the executed poses: the heuristic, objective and frame, and the noise."""

    heuristic: Union[Heuristic, str] = Field("bf", description="bf, h1..h4, or a heuristic file of pgr learn (relative to this file)")
    objective: Objective = "syngrasp"
    compat: Optional[Literal["syngrasp"]] = None
    noise: Optional[NoiseSpec] = None
    _learned: Any = PrivateAttr(None)  # the LearnedHeuristic of a heuristic file

    def heuristic_core(self) -> dict[str, Any]:
        """The heuristic argument of the core's calls: a set's name, or a learned one's spec."""
        if self._learned is None or self.heuristic in HEURISTICS:  # (-H on the command line wins)
            return {"heuristic": self.heuristic}
        return {"heuristic": self._learned.core()}

    def inputs(self) -> dict[PathLike, str]:
        files = super().inputs()
        if self._learned is not None and self.heuristic not in HEURISTICS:
            files[self._learned.path] = "the heuristic file"
        return files

    def default_psi(self) -> float:
        return VariationSpec().value("psi")

    def scoring_core(self) -> dict[str, Any]:
        """The keyword arguments of ``_core.posegrid`` / ``_core.pose_noise`` that score the poses."""
        return {
            **self.heuristic_core(),
            "weight": self.weight_core(),
            "objective": self.objective,
            "compat": self.compat is not None,
            "mu": self.mu,
            "fmin": self.fmin,
            "fmax": self.fmax,
        }

    def noise_core(self) -> core.NoiseDict | None:
        """The noise dict of the core's calls (rad), None without a ``noise`` section."""
        n = self.noise
        if n is None:
            return None
        return {
            "pos_sigma_mm": list(n.pos_sigma_mm),
            "rot_sigma": [math.radians(v) for v in n.rot_sigma_deg],
            "samples": n.samples,
            "seed": n.seed,
            "psi": n.psi if n.psi is not None else self.default_psi(),
        }


class PosegridConfig(_Scored):
    object: ObjectSpec
    grid: GridSpec
    grasp_type: Literal["power", "precision"] = "power"
    variation: VariationSpec = VariationSpec()
    plot_cell: Optional[tuple[float, float]] = Field(None, description="(x, y) of the 3D picture; default: best PGRPoseVar")

    def default_psi(self) -> float:
        return self.variation.value("psi")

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
        for key in (
            "method",
            "pos_step_mm",
            "rot_step_deg",
            "kmax",
            "psi",
            "window_pos_half_mm",
            "window_pos_step_mm",
            "window_rot_half_deg",
            "window_rot_step_deg",
        ):
            value = getattr(v, key)
            if value is not None:
                out[key.removesuffix("_mm").removesuffix("_deg")] = math.radians(value) if key.endswith("_deg") else value
        out["palm_lift"] = v.palm_lift if v.palm_lift is not None else self.grasp_type == "power"
        out["precision"] = self.grasp_type == "precision"
        return out


class GraspConfig(_Scored):
    """``pgr grasp``: either ``poses`` of the object (the hand closes on it, SPEC §8) or
    ``contact_grasps`` given by their contacts (SPEC §11) with the hand at ``motors``. With
    ``noise``, each pose is also scored under Monte Carlo pose noise (``heuristic``,
    ``objective``, ``compat`` score them; ψ defaults to the variation's default)."""

    poses: Optional[list[PoseSpec]] = Field(None, min_length=1)
    contact_grasps: Optional[list[ContactGraspSpec]] = Field(None, min_length=1)
    motors: Optional[list[float]] = Field(None, description="hand pose of contact_grasps; default the closing start, else zeros")
    joints: Optional[dict[str, float]] = Field(None, description="instead of motors (a URDF hand whose motors are its leader joints): leader joint values")

    @model_validator(mode="after")
    def _one_kind(self) -> GraspConfig:
        if (self.poses is None) == (self.contact_grasps is None):
            raise ValueError("give either 'poses' (hand closing on the object) or 'contact_grasps' (explicit contacts)")
        if self.poses is not None and self.object is None and any(p.object is None for p in self.poses):
            raise ValueError("'poses' need an 'object' (at the top or in every pose)")
        if self.noise is not None and self.poses is None:
            raise ValueError("'noise' perturbs object poses: it needs 'poses', not 'contact_grasps'")
        if self.joints is not None and self.motors is not None:
            raise ValueError("give either 'motors' or 'joints', not both")
        return self

    def check_limits(self, max_poses: int = DEFAULT_MAX_POSES) -> None:
        """Refuse more than ``max_poses`` poses (or contact grasps)."""
        key, items = ("poses", self.poses) if self.poses is not None else ("contact_grasps", self.contact_grasps)
        _check_limit(self, (key,), len(items or ()), max_poses, f"{{}} {key.replace('_', ' ')}", "--max-poses")


_C = TypeVar("_C", bound=_Common)
_S = TypeVar("_S", bound=_Scored)


def _with_hand(model: type[_C], path: str | os.PathLike[str]) -> tuple[_C, HandSpec]:
    cfg, lines = validate_file(model, path)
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
    hand = load_hand(hand_path)
    if hand.is_tree:
        cfg._model_file, cfg._model_kind = hand.model_path(), hand.model_kind
    base = Path(path).parent
    objects = [("object",), cfg.object] + [x for i, p in enumerate(getattr(cfg, "poses", None) or ()) for x in (("poses", i, "object"), p.object)]
    for loc, obj in zip(objects[::2], objects[1::2]):
        if obj is None:
            continue
        try:
            obj.load(base)
        except InputError as e:
            raise cfg.error(loc + ("file",), f"mesh file {obj.mesh_path(base)}: {e.message}") from None
        if obj.type == "mesh":
            cfg._mesh_files.append(obj.mesh_path(base))
        if obj.density_kg_m3 is not None:
            if loc != ("object",):
                raise cfg.error(loc + ("density_kg_m3",), "a density goes on the config's object (its weight loads every pose)")
            if cfg.mass_kg > 0:
                raise cfg.error(("mass_kg",), "give either 'mass_kg' or the object's 'density_kg_m3', not both")
            if obj.volume_mm3() == 0:
                raise cfg.error(loc + ("density_kg_m3",), "the mesh is not watertight: it has no volume, so no mass from a density; give 'mass_kg'")
    return cfg, hand


def load_grasp_config(path: str | os.PathLike[str]) -> tuple[GraspConfig, HandSpec]:
    return _with_learned(*_with_hand(GraspConfig, path), path)


def load_posegrid_config(path: str | os.PathLike[str]) -> tuple[PosegridConfig, HandSpec]:
    return _with_learned(*_with_hand(PosegridConfig, path), path)


def _with_learned(cfg: _S, hand: HandSpec, path: str | os.PathLike[str]) -> tuple[_S, HandSpec]:
    """The config's heuristic read (:func:`pgr_cli.heuristicfile.resolve_heuristic`, a file
    relative to the config's folder)."""
    from .heuristicfile import LearnedHeuristic, UnknownHeuristic, resolve_heuristic

    try:
        h = resolve_heuristic(cfg.heuristic, base=Path(path).parent)
    except UnknownHeuristic as e:
        raise cfg.error(("heuristic",), str(e)) from None
    if isinstance(h, LearnedHeuristic):
        cfg._learned = h
    return cfg, hand
