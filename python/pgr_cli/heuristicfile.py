"""Heuristic files of ``pgr learn``: patterns, their counts, the documented YAML,
its pydantic model and its loading (``evaluate -H FILE``, posegrid configs).

A *pattern* is a number of contacts per state: (n1, n2, rest) puts n1 contacts in state 1, n2
in state 2 and the rest detached; (n1, rest, n3) the rest sliding, (rest, n2, n3) sticking, and
(n1, n2, n3) fits nc = n1 + n2 + n3 only. At nc contacts its set is every combination with the
fitted counts, C(nc, n1) · C(nc − n1, n2) of them. The core takes a pattern as a triple whose
None is the rest (:data:`Pattern`) and enumerates a file's patterns in the file's order
(``_core.evaluate(..., [{"kind": "learned", "label": ..., "patterns": [...]}])``).
"""

from __future__ import annotations

import functools
import hashlib
import logging
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal, Optional

import yaml
from pydantic import Field, model_validator

from . import core
from .errors import InputError
from .limits import MAX_PATTERNS
from .yamlfile import MAX_INT, Strict, config_error, read_text, validate_file

log = logging.getLogger("pgr")

FORMAT: Final = 1

_HEADER = """\
# A pgr heuristic learned by `pgr learn` (docs/guides/learn.md). Use it with
#   pgr evaluate GRASPS.parquet -H {path}
# patterns: enumerated in this order (most frequent in training first); each is every
#   combination with `state1` contacts in state 1 (inside the friction cone), `state2` in
#   state 2 (along the normal) and `state3` detached (state 3). One state may be `rest`, the
#   contacts the other two leave, for any number of contacts nc >= their sum: `rest: detached`
#   with state1 and state2, `rest: sliding` with state1 and state3, `rest: sticking` with
#   state2 and state3; all three counts without `rest` fit nc = state1 + state2 + state3
#   only. `frequency`: the fraction of the training optima the pattern fits.
# coverage: the target and the fraction of the training optima the patterns cover (budget: the
#   fraction of BF's combinations the learner was allowed, when given).
# cross_validation: k folds by grasp (seeded; per held-out fold and weighted mean), or by
#   contacts (trained on the grasps with at most `trained_max` contacts, per held-out contact
#   count above it): % of optima covered, % of grasps whose PGR equals BF's (1e-9 relative),
#   mean % error against BF and the combinations as % of BF's (equal and error need bf rows
#   with pattern_pgr, else null).
# training: where the patterns come from (results file and its sha256, frame, objective,
#   friction and force bounds, kg, grasps learned from and grasps left out: with PGR 0, and
#   with a PGR below the feasibility floor, skipped_infeasible, when there are any).
"""


STATES = ("sticking", "sliding", "detached")  # states 1, 2, 3 as a heuristic file's `rest` names them
Rest = Literal["sticking", "sliding", "detached"]


class PatternSpec(Strict):
    state1: Optional[int] = Field(None, ge=0, le=MAX_INT, strict=True)
    state2: Optional[int] = Field(None, ge=0, le=MAX_INT, strict=True)
    rest: Optional[Rest] = None
    state3: Optional[int] = Field(None, ge=0, le=MAX_INT, strict=True)
    frequency: Optional[float] = Field(None, ge=0, le=1)

    @model_validator(mode="after")
    def _one_rest(self) -> PatternSpec:
        counts = (self.state1, self.state2, self.state3)
        if self.rest is None:
            if None in counts:
                raise ValueError(
                    "give state1, state2 and state3, or two of them and the rest's state: 'rest: detached' with state1 and state2, "
                    "'rest: sliding' with state1 and state3, 'rest: sticking' with state2 and state3"
                )
            return self
        k = STATES.index(self.rest)
        given = [f"state{j + 1}" for j, n in enumerate(counts) if n is not None]
        others = [f"state{j + 1}" for j in range(3) if j != k]
        if given != others:
            has = ", ".join(given) or "no count"
            raise ValueError(f"'rest: {self.rest}' takes {' and '.join(others)} (state{k + 1} is the rest), got {has}")
        return self

    def core(self) -> Pattern:
        return (self.state1, self.state2, self.state3)

    def fits(self, nc: int) -> bool:
        return fit(self.core(), nc) is not None

    def shown(self) -> str:
        """The pattern in words: ``state1 2, state2 2, rest detached``."""
        return ", ".join(f"state{j + 1} {n}" for j, n in enumerate(self.core()) if n is not None) + (f", rest {self.rest}" if self.rest else "")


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


class HeldOutSpec(FoldSpec):
    trained_max: Optional[int] = Field(None, ge=1)  # by contacts: trained on the grasps with at most this many
    contacts: Optional[int] = Field(None, ge=1)  # by contacts: the held-out grasps' contact count


class CrossValidationSpec(Strict):
    """By grasp: ``folds`` seeded folds and their ``mean``; by contacts: per held-out entry the
    training's largest contact count and the held-out grasps' one."""

    folds: Optional[int] = Field(None, ge=2)
    seed: Optional[int] = None
    by: Literal["grasp", "contacts"] = "grasp"
    held_out: list[HeldOutSpec]
    mean: Optional[FoldSpec] = None

    @model_validator(mode="after")
    def _of_its_kind(self) -> CrossValidationSpec:
        by_contacts = self.by == "contacts"
        if by_contacts and (self.folds, self.seed, self.mean) != (None, None, None):
            raise ValueError("'by: contacts' has no folds, seed or mean")
        if not by_contacts and None in (self.folds, self.seed, self.mean):
            raise ValueError("'by: grasp' takes folds, seed and mean")
        for k, f in enumerate(self.held_out, 1):
            if by_contacts != (f.trained_max is not None and f.contacts is not None) or (not by_contacts and (f.trained_max, f.contacts) != (None, None)):
                need = "takes trained_max and contacts" if by_contacts else "has no trained_max or contacts"
                raise ValueError(f"held_out {k}: an entry of 'by: {self.by}' {need}")
            if by_contacts and f.contacts <= f.trained_max:  # type: ignore[operator]
                raise ValueError(f"held_out {k}: contacts {f.contacts} is not above trained_max {f.trained_max}")
        return self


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
    patterns: tuple[Pattern, ...]
    spec: HeuristicFile

    def core(self) -> core.HeuristicSpec:
        """The heuristic as the core's calls take it (its rows and errors carry the label)."""
        return {"kind": "learned", "label": self.label, "patterns": list(self.patterns)}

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


class UnknownHeuristic(ValueError):
    """A ``-H`` value or a config's ``heuristic`` that is neither a set's name nor a heuristic file;
    the caller names the option or the key."""


def resolve_heuristic(value: str | os.PathLike[str] | LearnedHeuristic, base: str | os.PathLike[str] | None = None) -> str | LearnedHeuristic:
    """The one reading of a heuristic as ``-H`` and the configs give it: a set's name (bf, h1..h4)
    as it is, else the heuristic file at that path (relative to ``base``, a config's folder, when
    given), read by :func:`load_heuristic`. UnknownHeuristic when it is neither."""
    from .vocabulary import HEURISTICS

    if isinstance(value, LearnedHeuristic) or (isinstance(value, str) and value in HEURISTICS):
        return value
    path = Path(base, value) if base is not None else Path(value)
    if not path.is_file():
        where = f" ({path}: no such file)" if base is not None else ""
        raise UnknownHeuristic(f"unknown value {os.fspath(value)!r}: neither one of {', '.join(HEURISTICS)} nor an existing heuristic file (pgr learn){where}")
    return load_heuristic(path)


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
        key = p.core()
        if key in first:
            raise config_error(path, lines, ("patterns", k), f"the pattern ({p.shown()}) is given twice (first as pattern {first[key] + 1}): give each once")
        first[key] = k
    label = f"learned:{Path(path).stem}@{file_sha256(path)[:6]}"
    return LearnedHeuristic(os.fspath(path), label, tuple(p.core() for p in spec.patterns), spec)


Key = tuple[int, int]  # (n1, n2) of a pattern fitted to a grasp's nc (n3 = nc - n1 - n2)
# A pattern as the core takes it: (n1, n2, n3), at most one None, the rest. The learner also
# takes (n1, n2) for (n1, n2, None), the rest detached.
Pattern = tuple[Optional[int], Optional[int], Optional[int]]


def as_pattern(p: Key | Pattern) -> Pattern:
    """A pattern as a triple: (n1, n2) is (n1, n2, None)."""
    return (p[0], p[1], None) if len(p) == 2 else p


def fit(p: Key | Pattern, nc: int) -> Key | None:
    """(n1, n2) of pattern ``p`` at ``nc`` contacts, None when it does not fit (the core's rule)."""
    f = _fitted(as_pattern(p), nc)
    return None if f is None else (f[0], f[1])


@functools.cache
def _fitted(p: Pattern, nc: int) -> tuple[int, int, int] | None:
    return core.pattern_fit(p, nc)


def pattern_label(p: Key | Pattern) -> str:
    """``(2,3)`` for (2, 3, rest detached); ``(2,*,3)``, ``(*,2,3)``, ``(2,2,3)`` for the rest
    (``*``) sliding, sticking, or none."""
    n = as_pattern(p)
    if n[2] is None:
        return f"({n[0]},{n[1]})"
    return "(" + ",".join("*" if x is None else str(x) for x in n) + ")"


def profile_keys(nc: int) -> list[Key]:
    """The patterns of a ``pattern_pgr`` list, in its order (the core's profile order)."""
    return [(n1, n2) for n1 in range(nc + 1) for n2 in range(nc - n1 + 1)]


def pattern_count(p: Key | Pattern, nc: int) -> int:
    """C(nc, n1) · C(nc − n1, n2) of the pattern fitted to ``nc`` (0 when it does not fit)."""
    f = _fitted(as_pattern(p), nc)
    return 0 if f is None else f[2]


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
