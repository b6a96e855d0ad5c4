"""Hand files (SPEC §7): fingers as DH chains, motors, the joint coupling (piecewise, linear or
synergies) and the closing procedure of SPEC §8; converted to the dicts of ``_core.pyi``."""

from __future__ import annotations

import math
import os
from typing import Any, Optional

import numpy as np
from pydantic import Field, PrivateAttr, field_validator, model_validator

from .errors import InputError
from .yamlfile import Count, Path3, Strict, config_error, validate_file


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
    start: Optional[list[float]] = None
    step: float = Field(0.783, gt=0)
    stop_step: float = Field(0.00875, gt=0)
    max_motor: float = 3.14
    restart_step: float = Field(0.0175, gt=0)
    max_rounds: Count = Field(1000, le=1_000_000)
    slow_down: list[SlowDownSpec] = []
    palm: bool = True


class HandSpec(Strict):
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
        return config_error(self._file, self._lines, loc, message)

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
        raise config_error(file, lines, loc, msg)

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
    spec, lines = validate_file(HandSpec, path)
    _check_hand(spec, path, lines)
    spec._file, spec._lines = os.fspath(path), lines
    return spec
