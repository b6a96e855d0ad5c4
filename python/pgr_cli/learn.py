"""``pgr learn``: a heuristic learned from brute-force results, cross-validated and written as
a document of :mod:`pgr_cli.heuristicfile`; the training data and the greedy choice are
:mod:`pgr_cli.learn_choice`.

The learner reads the BF rows of a results file: the optima of each grasp (the pattern of
``best_states``, or, with ``pattern_pgr``, every pattern at the optimum), leaving out the grasps
with no admissible combination and, with the syngrasp index, those whose PGR is below the
index's feasibility floor (no combination holds the object: the arg-max among forces that all
miss the constraints says nothing about which patterns hold grasps); both counts are reported. It adds
patterns greedily (the one at the optimum of most uncovered grasps first) until ``coverage`` is
reached, or within a ``budget``; then cross-validates by grasp (k folds) or by contacts (trained
on the fewer contacts, held out on the more) and draws the coverage-vs-cost curve.

The candidate patterns are the optima's generalizations with the rest in the allowed states
(``rest``): an optimum (n1, n2, n3) at nc contacts gives (n1, n2, rest) with the rest detached,
(n1, rest, n3) sliding, (rest, n2, n3) sticking. A candidate covers a grasp when it fits the
grasp's nc to one of its optima.
"""

from __future__ import annotations

import datetime
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np
import pyarrow as pa

from . import core
from .compare import equal_pgr, percent_error
from .errors import OptionError
from .heuristicfile import FORMAT, Pattern, as_pattern, file_sha256, fit, pattern_count
from .io import read_table
from .learn_choice import REST_STATES, Candidate, Training, choose, coverage_curve, fitted_keys, round_up, training_data
from .learn_rows import bf_rows, distinct


@dataclass
class HeldOut:
    """A family's figures on some grasps (held out or not)."""

    grasps: int
    covered_pct: float  # optima whose pattern is in the family (with the profile: % equal)
    equal_pct: float | None  # % of grasps whose PGR equals BF's (None without the profile)
    mean_error_pct: float | None
    combination_ratio: float  # the family's combinations / BF's over these grasps


def held_out(t: Training, rows: np.ndarray, family: list[Candidate]) -> HeldOut:
    """The family (enumerated by the core: grasps no pattern fits by BF) on grasps ``rows``;
    its PGR from the profile: the maximum of its patterns' bests (each combination is scored the
    same way on every path, so this is the evaluation's value bit for bit)."""
    spent = bf = 0.0
    h = np.empty(len(rows))
    hits = np.ones(len(rows), dtype=bool)
    for k, i in enumerate(rows):
        nc = int(t.contacts[i])
        fitted = fitted_keys(family, nc)
        bf += 3**nc
        if not fitted:
            spent += 3**nc
            h[k] = t.pgr[i]
            continue
        hits[k] = bool(t.optima[i] & set(fitted))
        spent += sum(pattern_count(p, nc) for p in fitted)
        if t.profile is not None:
            values = [t.profile[i][p] for p in fitted if p in t.profile[i]]
            h[k] = max(values) if values else (math.nan if t.objective == "margin" else 0.0)
    covered = 100 * float(np.mean(hits))
    if t.profile is None:
        return HeldOut(len(rows), covered, None, None, spent / bf)
    b = t.pgr[rows]
    return HeldOut(len(rows), covered, 100 * float(equal_pgr(h, b).mean()), float(percent_error(h, b).mean()), spent / bf)


def folds_of(n: int, k: int, seed: int) -> list[np.ndarray]:
    """k folds of n grasps by a seeded permutation (numpy's default generator)."""
    perm = np.random.default_rng(seed).permutation(n)
    return [np.sort(perm[f::k]) for f in range(k)]


@dataclass
class Learned:
    """The learner's result: the YAML document and what the CLI reports."""

    document: dict[str, Any]
    chosen: list[tuple[Pattern, float]]  # (pattern, the fraction of the training arg-maxes it fits)
    reached: float
    n_grasps: int
    n_skipped: int
    n_infeasible: int  # syngrasp PGR below the feasibility floor
    training: Training
    curve: list[tuple[float, float]]  # coverage_curve on every training grasp
    folds: list[HeldOut]
    in_sample: HeldOut
    by_contacts: list[ContactFold] = field(default_factory=list)


@dataclass
class ContactFold:
    """A family learned on the grasps with at most ``trained_max`` contacts, on those with ``contacts``."""

    trained_max: int
    contacts: int
    figures: HeldOut


CV_BY = ("grasp", "contacts")


def by_contacts(t: Training, coverage: float, budget: float | None, report: Callable[[int, int], None] | None = None) -> list[ContactFold]:
    """Cross-validation by contacts: for each k from the smallest contact count to the second
    largest, the family learned on the grasps with nc <= k, on the grasps of each nc > k."""
    counts = sorted({int(c) for c in t.contacts})
    out = []
    for step, k in enumerate(counts[:-1]):
        family = choose(t, np.flatnonzero(t.contacts <= k), coverage, budget).patterns
        out += [ContactFold(k, nc, held_out(t, np.flatnonzero(t.contacts == nc), family)) for nc in counts if nc > k]
        if report is not None:
            report(step + 2, len(counts))
    return out


def _entry(p: Candidate, frequency: float) -> dict[str, Any]:
    """A pattern of the file: the two counts and the rest's state, or the three counts."""
    n1, n2, n3 = as_pattern(p)
    counts = {k: v for k, v in (("state1", n1), ("state2", n2), ("state3", n3)) if v is not None}
    state = "detached" if n3 is None else "sliding" if n2 is None else "sticking" if n1 is None else None
    return {**counts, **({"rest": state} if state else {}), "frequency": round(frequency, 6)}


def learn(
    results_path: str | os.PathLike[str],
    coverage: float = 0.95,
    budget: float | None = None,
    folds: int = 5,
    seed: int = 0,
    progress: Optional[Callable[[int, int], None]] = None,
    rest: str = "detached",
    cv_by: str = "grasp",
) -> Learned:
    """Learn the patterns of the BF optima of a results file (see the module docstring), with a
    ``folds``-fold cross-validation by grasp (``folds`` 0: none), or with ``cv_by="contacts"``
    one by contacts (:func:`by_contacts`). ``rest``: the states the rest of a candidate may take,
    a key of REST_STATES. ``progress(done, total)`` counts the selections made: the whole
    training set's, then one per fold (per trained contact count)."""
    if not (isinstance(coverage, (int, float)) and 0 < coverage <= 1):
        raise OptionError("--coverage", f"must be in (0, 1], got {coverage}")
    if budget is not None and not 0 < budget <= 1:
        raise OptionError("--budget", f"a fraction of BF's combinations in (0, 1], got {budget}")
    if not (isinstance(folds, int) and (folds == 0 or folds >= 2)):
        raise OptionError("--folds", f"0 (none) or at least 2, got {folds}")
    if not (isinstance(seed, int) and 0 <= seed < 2**63):
        raise OptionError("--seed", f"an integer from 0 to 2^63 - 1, got {seed}")
    if rest not in REST_STATES:
        raise OptionError("--rest", f"one of {', '.join(REST_STATES)}, got {rest!r}")
    if cv_by not in CV_BY:
        raise OptionError("--cv-by", f"one of {', '.join(CV_BY)}, got {cv_by!r}")
    label = os.fspath(results_path)
    bf = bf_rows(read_table(results_path), label)
    t, n_skipped, n_infeasible = training_data(bf, label)
    t.rest = REST_STATES[rest]
    n = len(t.best)
    n_counts = len({int(c) for c in t.contacts})
    contacts_cv = cv_by == "contacts" and folds != 0
    if contacts_cv and n_counts < 2:
        raise OptionError("--cv-by", f"contacts needs grasps of at least two contact counts, the training grasps all have {int(t.contacts[0])}")
    if not contacts_cv and folds > n:
        raise OptionError("--folds", f"{folds} folds of {n} grasps: at most one fold per grasp")
    every = np.arange(n)
    report = progress or (lambda done, total: None)
    steps = n_counts if contacts_cv else 1 + folds
    report(0, steps)
    choice = choose(t, every, coverage, budget)
    if budget is not None and not choice.patterns and math.isfinite(choice.cheapest):
        need = round_up(choice.cheapest)
        raise OptionError(
            "--budget",
            f"{budget:g} of BF's combinations is below the cost of the cheapest pattern "
            f"({choice.cheapest:.4g} of BF's on these grasps): no pattern fits; give --budget {need:g} or more",
        )
    report(1, steps)
    chosen = [(as_pattern(p), sum(fit(p, int(c)) == b for c, b in zip(t.contacts, t.best)) / n) for p in choice.patterns]
    cv = []
    for k, test in enumerate(folds_of(n, folds, seed) if folds and not contacts_cv else []):
        cv.append(held_out(t, test, choose(t, np.setdiff1d(every, test), coverage, budget).patterns))
        report(2 + k, steps)
    by_nc = by_contacts(t, coverage, budget, report) if contacts_cv else []
    in_sample = held_out(t, every, choice.patterns)
    curve = coverage_curve(t, every, choice.patterns)
    document = {
        "pgr_heuristic": FORMAT,
        "patterns": [_entry(p, f) for p, f in chosen],
        "coverage": {"target": float(coverage), "reached": round(choice.reached, 6), **({"budget": float(budget)} if budget is not None else {})},
        "cross_validation": _cv_document(cv, folds, seed) if cv else _contacts_document(by_nc) if by_nc else None,
        "training": _provenance(results_path, bf, t.contacts, n, n_skipped, n_infeasible),
        "pgr_version": core.version(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    if document["cross_validation"] is None:
        del document["cross_validation"]
    return Learned(document, chosen, choice.reached, n, n_skipped, n_infeasible, t, curve, cv, in_sample, by_nc)


def _figures(h: HeldOut) -> dict[str, Any]:
    r = lambda x: None if x is None else round(x, 4)  # noqa: E731
    return {
        "grasps": h.grasps,
        "covered_pct": r(h.covered_pct),
        "equal_pct": r(h.equal_pct),
        "mean_error_pct": r(h.mean_error_pct),
        "combination_pct": r(100 * h.combination_ratio),
    }


def mean_figures(folds: list[HeldOut]) -> dict[str, Any]:
    """Fold figures averaged with each fold weighted by its grasps."""
    w = np.array([f.grasps for f in folds], dtype=np.float64)
    avg = lambda xs: None if any(x is None for x in xs) else float(np.dot(w, xs) / w.sum())  # noqa: E731
    return {
        "grasps": int(w.sum()),
        "covered_pct": avg([f.covered_pct for f in folds]),
        "equal_pct": avg([f.equal_pct for f in folds]),
        "mean_error_pct": avg([f.mean_error_pct for f in folds]),
        "combination_pct": avg([100 * f.combination_ratio for f in folds]),
    }


def _cv_document(cv: list[HeldOut], folds: int, seed: int) -> dict[str, Any]:
    mean = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in mean_figures(cv).items()}
    return {"folds": folds, "seed": seed, "by": "grasp", "held_out": [_figures(f) for f in cv], "mean": mean}


def _contacts_document(folds: list[ContactFold]) -> dict[str, Any]:
    return {"by": "contacts", "held_out": [{"trained_max": f.trained_max, "contacts": f.contacts, **_figures(f.figures)} for f in folds]}


def _provenance(path: str | os.PathLike[str], bf: pa.Table, contacts: np.ndarray, n: int, n_skipped: int, n_infeasible: int) -> dict[str, Any]:
    out: dict[str, Any] = {"file": Path(path).name, "sha256": file_sha256(path)}
    if "compat" in bf.column_names:
        out["compat"] = "syngrasp" if distinct(bf["compat"])[0] else "none"
    if "objective" in bf.column_names:
        out["objective"] = distinct(bf["objective"])[0]
    for key in ("mu", "fmin", "fmax", "kg"):
        if key in bf.column_names:
            out[key] = distinct(bf[key])
    out["contacts"] = sorted({int(c) for c in contacts})
    out["grasps"] = n
    out["skipped_pgr0"] = n_skipped
    if n_infeasible:
        out["skipped_infeasible"] = n_infeasible
    return out
