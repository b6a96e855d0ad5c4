"""``pgr learn``: a heuristic learned from brute-force results, and its YAML file (issue 11).

A *pattern* is a number of contacts per state: (n1, n2, rest) puts n1 contacts in state 1, n2
in state 2 and the rest detached; its set is every combination with those counts. The learner
reads the BF rows of a results file, counts the pattern of each optimum (``best_states``),
leaves out the grasps with no admissible combination (empty ``best_states``: they carry no
information; their number is reported) and takes the patterns most frequent first (ties: the
lower enumeration cost over the training grasps, then the lower n1, n2) until the fraction of
the training optima they cover reaches ``coverage``. The core then enumerates the chosen
patterns' sets in that order (``_core.evaluate(..., ["learned"], patterns=...)``).
"""

from __future__ import annotations

import datetime
import hashlib
import logging
import math
import os
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Optional

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import yaml
from pydantic import Field, model_validator

from . import _core
from .yamlfile import MAX_INT, Strict, validate_file
from .errors import InputError, OptionError
from .io import read_table

log = logging.getLogger("pgr")

FORMAT = 1
Counts = Annotated[int, Field(ge=0, le=MAX_INT, strict=True)]

_HEADER = """\
# A pgr heuristic learned by `pgr learn` (README, "pgr learn"). Use it with
#   pgr evaluate GRASPS.parquet -H {path}
# patterns: enumerated in this order (most frequent in training first); each is every
#   combination with `state1` contacts in state 1 (inside the friction cone), `state2` in
#   state 2 (along the normal) and the rest detached (state 3), for any number of contacts
#   nc >= state1 + state2 (`state3: N` instead of `rest: detached` fits nc = state1 + state2 + N
#   only). `frequency`: the fraction of the training optima with that pattern.
# coverage: the target and the fraction of the training optima the patterns cover.
# training: where the patterns come from (results file and its sha256, frame, objective,
#   friction and force bounds, kg, grasps learned from and grasps left out with PGR 0).
"""


class PatternSpec(Strict):
    state1: Counts
    state2: Counts
    rest: Optional[Literal["detached"]] = None
    state3: Optional[Counts] = None
    frequency: Optional[float] = Field(None, ge=0, le=1)

    @model_validator(mode="after")
    def _one_rest(self) -> "PatternSpec":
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


class HeuristicFile(Strict):
    pgr_heuristic: Literal[1] = FORMAT
    patterns: list[PatternSpec] = Field(min_length=1)
    coverage: Optional[CoverageSpec] = None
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


def _sha256(path: str | os.PathLike[str]) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def load_heuristic(path: str | os.PathLike[str]) -> LearnedHeuristic:
    """A heuristic file (InputError, located at its line and key, when it is not one)."""
    spec, _ = validate_file(HeuristicFile, path)
    label = f"learned:{Path(path).stem}@{_sha256(path)[:6]}"
    return LearnedHeuristic(os.fspath(path), label, tuple(p.core() for p in spec.patterns), spec)


# --- learning ----------------------------------------------------------------------------------


@dataclass
class Learned:
    """The learner's result: the YAML document and what the CLI reports."""

    document: dict[str, Any]
    chosen: list[tuple[int, int, float]]  # (n1, n2, training frequency)
    reached: float
    n_grasps: int
    n_skipped: int


def _distinct(column: pa.ChunkedArray) -> list[Any]:
    return sorted(pc.unique(column).to_pylist())


def _bf_rows(results: pa.Table, label: str) -> pa.Table:
    missing = [c for c in ("heuristic", "best_states", "n_contacts") if c not in results.column_names]
    if missing:
        raise InputError(label, f"not a results file of pgr evaluate (no column {missing[0]!r})")
    bf = results.filter(pc.equal(results["heuristic"], "bf"))
    if "error" in bf.column_names:
        bf = bf.filter(pc.is_null(bf["error"]))
    if bf.num_rows == 0:
        raise InputError(label, "no bf rows (without error) to learn from: run pgr evaluate -H bf first", field="heuristic")
    for key in ("compat", "objective"):
        if key in bf.column_names and len(_distinct(bf[key])) > 1:
            raise InputError(label, f"the bf rows mix {key} values {_distinct(bf[key])}: learn from one frame and objective at a time", field=key)
    return bf


def _cost(n1: int, n2: int, contacts: np.ndarray) -> int:
    """Combinations of pattern (n1, n2, rest) over the training grasps."""
    return sum(math.comb(int(nc), n1) * math.comb(int(nc) - n1, n2) for nc in contacts)


def learn(results_path: str | os.PathLike[str], coverage: float = 0.95) -> Learned:
    """Learn the patterns of the BF optima of a results file (see the module docstring)."""
    if not (isinstance(coverage, (int, float)) and 0 < coverage <= 1):
        raise OptionError("--coverage", f"must be in (0, 1], got {coverage}")
    label = os.fspath(results_path)
    bf = _bf_rows(read_table(results_path), label)
    states = bf["best_states"].combine_chunks()
    informative = pc.fill_null(pc.greater(pc.utf8_length(states), 0), False).to_numpy(zero_copy_only=False)
    n_skipped = int((~informative).sum())
    if not informative.any():
        raise InputError(label, f"all {bf.num_rows} bf rows have PGR 0 (no admissible combination): nothing to learn from")
    kept = states.filter(pa.array(informative))
    n1 = pc.count_substring(kept, "1").to_numpy(zero_copy_only=False)
    n2 = pc.count_substring(kept, "2").to_numpy(zero_copy_only=False)
    contacts = bf["n_contacts"].to_numpy()[informative]
    freq = Counter(zip(n1.tolist(), n2.tolist()))
    n = int(informative.sum())
    ranked = sorted(freq, key=lambda p: (-freq[p], _cost(p[0], p[1], contacts), p))
    chosen: list[tuple[int, int, float]] = []
    covered = 0
    for p in ranked:
        if chosen and covered / n >= coverage - 1e-12:
            break
        covered += freq[p]
        chosen.append((p[0], p[1], freq[p] / n))
    reached = covered / n
    document = {
        "pgr_heuristic": FORMAT,
        "patterns": [{"state1": a, "state2": b, "rest": "detached", "frequency": round(f, 6)} for a, b, f in chosen],
        "coverage": {"target": float(coverage), "reached": round(reached, 6)},
        "training": _provenance(results_path, bf, contacts, n, n_skipped),
        "pgr_version": _core.version(),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    return Learned(document, chosen, reached, n, n_skipped)


def _provenance(path: str | os.PathLike[str], bf: pa.Table, contacts: np.ndarray, n: int, n_skipped: int) -> dict[str, Any]:
    out: dict[str, Any] = {"file": Path(path).name, "sha256": _sha256(path)}
    if "compat" in bf.column_names:
        out["compat"] = "syngrasp" if _distinct(bf["compat"])[0] else "none"
    if "objective" in bf.column_names:
        out["objective"] = _distinct(bf["objective"])[0]
    for key in ("mu", "fmin", "fmax", "kg"):
        if key in bf.column_names:
            out[key] = _distinct(bf[key])
    out["contacts"] = sorted({int(c) for c in contacts})
    out["grasps"] = n
    out["skipped_pgr0"] = n_skipped
    return out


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
