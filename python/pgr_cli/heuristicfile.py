"""Heuristic files of ``pgr learn``: patterns, their counts, the documented YAML,
its pydantic model and its loading (``evaluate -H FILE``, posegrid configs).

A *pattern* is a number of contacts per state: (n1, n2, rest) puts n1 contacts in state 1, n2
in state 2 and the rest detached; its set is every combination with those counts,
C(nc, n1) · C(nc − n1, n2) of them. The core enumerates a file's patterns in the file's order
(``_core.evaluate(..., ["learned"], patterns=[...])``).
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Final, Literal, Optional

import yaml
from pydantic import Field, model_validator

from .errors import InputError
from .limits import MAX_PATTERNS
from .yamlfile import MAX_INT, Strict, config_error, read_text, validate_file

log = logging.getLogger("pgr")

FORMAT: Final = 1
Counts = Annotated[int, Field(ge=0, le=MAX_INT, strict=True)]

_HEADER = """\
# A pgr heuristic learned by `pgr learn` (docs/guides/learn.md). Use it with
#   pgr evaluate GRASPS.parquet -H {path}
# patterns: enumerated in this order (most frequent in training first); each is every
#   combination with `state1` contacts in state 1 (inside the friction cone), `state2` in
#   state 2 (along the normal) and the rest detached (state 3), for any number of contacts
#   nc >= state1 + state2 (`state3: N` instead of `rest: detached` fits nc = state1 + state2 + N
#   only). `frequency`: the fraction of the training optima with that pattern.
# coverage: the target and the fraction of the training optima the patterns cover (budget: the
#   fraction of BF's combinations the learner was allowed, when given).
# cross_validation: k folds by grasp (seeded); per held-out fold and weighted mean: % of optima
#   covered, % of grasps whose PGR equals BF's (1e-9 relative), mean % error against BF and the
#   combinations as % of BF's (equal and error need bf rows with pattern_pgr, else null).
# training: where the patterns come from (results file and its sha256, frame, objective,
#   friction and force bounds, kg, grasps learned from and grasps left out: with PGR 0, and
#   with a PGR below the feasibility floor, skipped_infeasible, when there are any).
"""


class PatternSpec(Strict):
    state1: Counts
    state2: Counts
    rest: Optional[Literal["detached"]] = None
    state3: Optional[Counts] = None
    frequency: Optional[float] = Field(None, ge=0, le=1)

    @model_validator(mode="after")
    def _one_rest(self) -> PatternSpec:
        if (self.rest is None) == (self.state3 is None):
            raise ValueError("give either 'rest: detached' or 'state3: N'")
        return self

    def core(self) -> tuple[int, int, int | None]:
        return (self.state1, self.state2, self.state3)

    def fits(self, nc: int) -> bool:
        used = self.state1 + self.state2
        return used <= nc if self.state3 is None else used + self.state3 == nc


class CoverageSpec(Strict):
    target: float = Field(gt=0, le=1)
    reached: float = Field(ge=0, le=1)
    budget: Optional[float] = Field(None, gt=0, le=1)


class FoldSpec(Strict):
    grasps: int = Field(ge=0)
    covered_pct: float = Field(ge=0, le=100)
    equal_pct: Optional[float] = Field(None, ge=0, le=100)
    mean_error_pct: Optional[float] = Field(None, ge=0)
    combination_pct: float = Field(ge=0)


class CrossValidationSpec(Strict):
    folds: int = Field(ge=2)
    seed: int
    by: Literal["grasp"] = "grasp"
    held_out: list[FoldSpec]
    mean: FoldSpec


class TrainingSpec(Strict):
    file: Optional[str] = None
    sha256: Optional[str] = None
    compat: Optional[Literal["none", "syngrasp"]] = None
    objective: Optional[str] = None
    mu: Optional[list[float]] = None
    fmin: Optional[list[float]] = None
    fmax: Optional[list[float]] = None
    kg: Optional[list[int]] = None
    contacts: Optional[list[int]] = None
    grasps: Optional[int] = None
    skipped_pgr0: Optional[int] = None
    skipped_infeasible: Optional[int] = None


class HeuristicFile(Strict):
    pgr_heuristic: Literal[1] = FORMAT
    patterns: list[PatternSpec] = Field(min_length=1)
    coverage: Optional[CoverageSpec] = None
    cross_validation: Optional[CrossValidationSpec] = None
    training: Optional[TrainingSpec] = None
    pgr_version: Optional[str] = None
    date: Optional[str] = None


@dataclass(frozen=True)
class LearnedHeuristic:
    """A heuristic file as the evaluation uses it."""

    path: str
    label: str  # ``learned:NAME@HASH``: the results' heuristic column
    patterns: tuple[tuple[int, int, int | None], ...]
    spec: HeuristicFile

    def check_fit(self, first: dict[int, tuple[int, str]], source: str) -> None:
        """``first``: contact count -> (row, grasp id) of the input's first grasp with it.
        InputError when no pattern fits any of them; a warning for the counts that no pattern
        fits (the core enumerates those grasps by BF)."""
        fitting = {nc for nc in first if any(p.fits(nc) for p in self.spec.patterns)}
        if first and not fitting:
            nc = min(first)
            row, gid = first[nc]
            raise InputError(
                self.path,
                f"no pattern fits any grasp of {source} (contact counts {sorted(first)}; row {row}, grasp {gid!r}, has {nc}): "
                "learn on grasps with these contact counts or use bf/h1..h4",
                field="patterns",
            )
        if set(first) - fitting:
            log.warning(f"{self.path}: no pattern fits the grasps with {sorted(set(first) - fitting)} contacts; they are enumerated by bf")


def file_sha256(path: str | os.PathLike[str]) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# a key state1 (plain or quoted, block or flow style): at most one per pattern
_STATE1 = re.compile(r"""(?:^|[\s{,])["']?state1["']?\s*:""", re.MULTILINE)


def _too_many(path: str | os.PathLike[str], n: int) -> InputError:
    return InputError(path, f"{n:,} patterns; a heuristic file has at most {MAX_PATTERNS:,} (a learned one: (nc+1)(nc+2)/2 for nc contacts)", field="patterns")


def load_heuristic(path: str | os.PathLike[str]) -> LearnedHeuristic:
    """A heuristic file (InputError, located at its line and key, when it is not one): at most
    MAX_PATTERNS patterns (counted in the text before it is parsed, then in the parsed file),
    none given twice."""
    n = len(_STATE1.findall(read_text(path)))
    if n > MAX_PATTERNS:
        raise _too_many(path, n)
    spec, lines = validate_file(HeuristicFile, path)
    if len(spec.patterns) > MAX_PATTERNS:  # aliases repeating a pattern
        raise _too_many(path, len(spec.patterns))
    first: dict[tuple, int] = {}
    for k, p in enumerate(spec.patterns):
        key = (p.state1, p.state2, p.state3)
        if key in first:
            what = f"state1 {p.state1}, state2 {p.state2}, " + ("rest detached" if p.state3 is None else f"state3 {p.state3}")
            raise config_error(path, lines, ("patterns", k), f"the pattern ({what}) is given twice (first as pattern {first[key] + 1}): give each once")
        first[key] = k
    label = f"learned:{Path(path).stem}@{file_sha256(path)[:6]}"
    return LearnedHeuristic(os.fspath(path), label, tuple(p.core() for p in spec.patterns), spec)


Key = tuple[int, int]  # (n1, n2), the rest detached


def profile_keys(nc: int) -> list[Key]:
    """The patterns of a ``pattern_pgr`` list, in its order (the core's profile order)."""
    return [(n1, n2) for n1 in range(nc + 1) for n2 in range(nc - n1 + 1)]


def pattern_count(key: Key, nc: int) -> int:
    n1, n2 = key
    return math.comb(nc, n1) * math.comb(nc - n1, n2) if n1 + n2 <= nc else 0


def heuristic_text(document: dict[str, Any], path: str | os.PathLike[str]) -> str:
    """The documented YAML of a learned heuristic."""
    body = yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=100)
    return _HEADER.format(path=os.fspath(path)) + body


def warn_mismatch(h: LearnedHeuristic, compat: bool, objective: str) -> str | None:
    """A warning when the heuristic was learned in another frame or with another objective."""
    t = h.spec.training
    if t is None:
        return None
    frame = "syngrasp" if compat else "none"
    if t.compat is not None and t.compat != frame:
        return f"{h.path}: learned with --compat {t.compat}, used with --compat {frame}"
    if t.objective is not None and t.objective != objective:
        return f"{h.path}: learned with --objective {t.objective}, used with --objective {objective}"
    return None
