"""``pgr learn``: a heuristic learned from brute-force results; its file is
:mod:`pgr_cli.heuristicfile`.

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
import pyarrow.compute as pc

from . import core
from .compare import equal_pgr, percent_error
from .errors import InputError, OptionError
from .heuristicfile import FORMAT, Key, Pattern, as_pattern, file_sha256, fit, pattern_count, profile_keys
from .io import read_table
from .learn_rows import bf_rows, distinct, has_profile, key_of
from .vocabulary import FEASIBLE_FLOOR


@dataclass
class Training:
    """The informative BF optima of a results file (grasps with an admissible combination).

    ``optima[i]``: the patterns at which grasp i reaches its BF PGR. From ``best_states`` alone
    that is the arg-max's pattern; with the ``pattern_pgr`` profile it is every pattern whose best
    equals the PGR to EQUAL_RTOL (ties at the optimum), and ``profile[i]`` holds each pattern's best.
    """

    ids: list[str]
    contacts: np.ndarray
    pgr: np.ndarray
    states: list[str]  # best_states: BF's arg-max (the first best in BF's order)
    best: list[Key]
    optima: list[frozenset[Key]]
    profile: list[dict[Key, float]] | None
    objective: str
    rest: tuple[str, ...] = ("detached",)  # the states the candidates' rest may take


# --rest: the states the rest of a candidate pattern may take
REST_STATES = {"detached": ("detached",), "sliding": ("sliding",), "sticking": ("sticking",), "any": ("detached", "sliding", "sticking")}

# a candidate pattern: (n1, n2) with the rest detached, or a triple whose None is the rest
Candidate = Key | Pattern


def generalizations(key: Key, nc: int, rest: tuple[str, ...]) -> list[Candidate]:
    """The patterns with the rest in the states ``rest`` that fit ``nc`` contacts to ``key``."""
    n1, n2 = key
    n3 = nc - n1 - n2
    shapes: dict[str, Candidate] = {"detached": (n1, n2), "sliding": (n1, None, n3), "sticking": (None, n2, n3)}
    return [shapes[r] for r in rest]


def order(p: Candidate) -> tuple[int, ...]:
    """The order of candidates (the greedy choice's last tie-break): the rest detached, then
    sliding, then sticking (at the grasps they were learned on, the generalizations of one
    optimum are one set; detached first is the rest-detached learner's choice), then by the
    counts."""
    n = as_pattern(p)
    return (next((r for r, j in enumerate((2, 1, 0)) if n[j] is None), 3), *(-1 if x is None else x for x in n))


def candidates(t: Training, rows: np.ndarray) -> list[Candidate]:
    """The candidate patterns of the optima of grasps ``rows``, in :func:`order`."""
    return sorted({g for i in rows for k in t.optima[i] for g in generalizations(k, int(t.contacts[i]), t.rest)}, key=order)


def fitted_keys(family: list[Candidate], nc: int) -> list[Key]:
    """The distinct (n1, n2) the family's patterns fit ``nc`` to, in its order (as the core
    enumerates them: a pattern that repeats an earlier one once fitted is skipped)."""
    out: list[Key] = []
    for p in family:
        c = fit(p, nc)
        if c is not None and c not in out:
            out.append(c)
    return out


def _admissible(pgr: np.ndarray, objective: np.ndarray) -> np.ndarray:
    """The rows with an admissible combination, from their PGR: the syngrasp PGR of a grasp
    with none is 0 (the quality of an inadmissible combination), the margin PGR NaN."""
    return np.where(objective == "margin", ~np.isnan(pgr), pgr > 0)


def _holding(pgr: np.ndarray, objective: np.ndarray) -> np.ndarray:
    """The rows whose syngrasp PGR is at least the index's feasibility floor (docs/method.md
    §4a: below it no combination keeps every constraint); margin rows all pass (their PGR is a
    signed distance to the constraints, informative on both sides)."""
    return np.where(objective == "margin", True, pgr >= FEASIBLE_FLOOR)


def _objectives(bf: pa.Table) -> np.ndarray:
    return np.asarray(bf["objective"].to_pylist() if "objective" in bf.column_names else ["syngrasp"] * bf.num_rows, dtype=object)


def training_data(bf: pa.Table, label: str) -> tuple[Training, int, int]:
    """The informative rows of the BF rows ``bf`` and the numbers left out: PGR 0 (none
    admissible) and PGR below the feasibility floor (none holds), decided from ``pgr``.
    ``bf``: rows whose values :func:`learn_rows.bf_rows` accepts (every results file of pgr
    evaluate)."""
    states = bf["best_states"].to_pylist()
    pgr_all = bf["pgr"].to_numpy(zero_copy_only=False).astype(np.float64)
    objectives = _objectives(bf)
    admissible = _admissible(pgr_all, objectives)
    informative = admissible & _holding(pgr_all, objectives)
    n_skipped = int((~admissible).sum())
    n_infeasible = int((admissible & ~informative).sum())
    if not informative.any():
        raise InputError(
            label,
            f"none of the {bf.num_rows} bf rows holds its object ({n_skipped} with PGR 0: no admissible "
            f"combination; {n_infeasible} below the feasibility floor): nothing to learn from",
            field="pgr",
        )
    rows = np.flatnonzero(informative)
    contacts = bf["n_contacts"].to_numpy(zero_copy_only=False)[rows].astype(np.int64)
    pgr = pgr_all[rows]
    ids = [bf["grasp_id"][int(i)].as_py() for i in rows] if "grasp_id" in bf.column_names else [str(i) for i in rows]
    arg_max = [states[i] for i in rows]
    best = [key_of(s) for s in arg_max]
    profile = None
    optima = [frozenset([b]) for b in best]
    if has_profile(bf):
        column = bf["pattern_pgr"].to_pylist()
        profile = []
        for k, i in enumerate(rows):
            keys = profile_keys(int(contacts[k]))
            prof = {key: float(v) for key, v in zip(keys, column[i]) if v is not None and not math.isnan(v)}
            vals = np.array(list(prof.values()))
            at_optimum = equal_pgr(vals, np.full(len(vals), pgr[k]))
            optima[k] = frozenset(key for key, hit in zip(prof, at_optimum) if hit) | {best[k]}
            profile.append(prof)
    objective = distinct(bf["objective"])[0] if "objective" in bf.column_names else "syngrasp"
    return Training(ids, contacts, pgr, arg_max, best, optima, profile, objective), n_skipped, n_infeasible


@dataclass
class Choice:
    """Patterns chosen greedily on some training grasps, and the coverage-vs-cost curve."""

    patterns: list[Candidate]
    reached: float  # fraction of the grasps covered
    curve: list[tuple[float, float]]  # (cost as a fraction of BF's, coverage) after each pattern
    cheapest: float = math.inf  # the family cost (fraction of BF's) of the cheapest useful pattern alone


def choose(t: Training, rows: np.ndarray, coverage: float = 1.0, budget: float | None = None) -> Choice:
    """Greedy choice of patterns on the grasps ``rows``. Each step adds the pattern at the
    optimum of most grasps not yet covered (ties: the lower family cost, then the lower
    pattern in :func:`order`), until the coverage reaches ``coverage``; with ``budget`` (a
    fraction of BF's combinations over these grasps) patterns that would take the family's cost
    above it are passed over (the most coverage within the budget). The candidates are
    :func:`candidates`. Costs and coverage are the family's as the core enumerates it: a grasp
    that no chosen pattern fits is enumerated by BF (covered, at 3^nc combinations), a pattern
    that fits a grasp to the counts of one chosen before adds nothing there."""
    keys = candidates(t, rows)
    nc = t.contacts[rows]
    fk = [[fit(k, int(c)) for k in keys] for c in nc]
    member = np.array([[f is not None and f in t.optima[i] for f in fk[r]] for r, i in enumerate(rows)], dtype=bool).reshape(len(rows), len(keys))
    count = np.array([[pattern_count(k, int(c)) for k in keys] for c in nc], dtype=np.float64).reshape(len(rows), len(keys))
    code = np.array([[-1 if f is None else f[0] * (int(c) + 1) + f[1] for f in row] for row, c in zip(fk, nc)], dtype=np.int64).reshape(len(rows), len(keys))
    fits = count > 0
    repeat = np.zeros(count.shape, dtype=bool)  # fits the grasp to the counts of a chosen pattern
    full = np.array([3.0 ** int(c) for c in nc])
    bf_cost = float(full.sum())
    hit = np.zeros(len(rows), dtype=bool)  # a chosen pattern is at the grasp's optimum
    fitted = np.zeros(len(rows), dtype=bool)  # a chosen pattern fits the grasp
    spent = np.zeros(len(rows))  # combinations of the chosen patterns that fit
    used = np.zeros(len(keys), dtype=bool)
    chosen: list[Candidate] = []
    curve: list[tuple[float, float]] = []
    limit = None if budget is None else budget * bf_cost * (1 + 1e-12)
    reached, cheapest = 0.0, math.inf
    while True:
        if budget is None and chosen and reached >= coverage - 1e-12:
            break
        gain = member[~hit].sum(axis=0)
        added = np.where(repeat, 0.0, count)
        new_fitted = fitted[:, None] | fits
        new_cost = np.where(new_fitted, spent[:, None] + added, full[:, None]).sum(axis=0)
        ok = ~used & (gain > 0)
        if not chosen and ok.any():
            cheapest = float(new_cost[ok].min()) / bf_cost
        if limit is not None:
            ok &= new_cost <= limit
        if not ok.any():
            break
        j = min(np.flatnonzero(ok), key=lambda j: (-gain[j], new_cost[j], order(keys[j])))
        used[j] = True
        chosen.append(keys[j])
        hit |= member[:, j]
        fitted |= fits[:, j]
        spent += added[:, j]
        repeat |= (code == code[:, j : j + 1]) & (code >= 0)
        reached = float((hit | ~fitted).mean())
        curve.append((float(new_cost[j]) / bf_cost, reached))
    return Choice(chosen, reached, curve, cheapest)


def _round_up(x: float) -> float:
    """``x`` rounded up to 3 significant digits (a budget that admits a cost of x)."""
    if not (math.isfinite(x) and x > 0):
        return 1.0
    scale = 10.0 ** (2 - math.floor(math.log10(x)))
    return min(1.0, math.ceil(x * scale * (1 - 1e-12)) / scale)


# budgets of the coverage-vs-cost curve: fractions of BF's combinations, 0.1 % to 100 %
CURVE_BUDGETS = tuple(float(b) for b in np.geomspace(1e-3, 1.0, 61))


# per-grasp budgets (evaluate --budget N) of the curve's anytime points: 1 to 10^4 combinations
CURVE_COMBINATIONS = tuple(sorted({int(round(b)) for b in np.geomspace(1, 1e4, 41)}))


def ranks_in(t: Training, rows: np.ndarray, family: list[Candidate]) -> list[int | None]:
    """The index of each grasp's BF arg-max in the family's set (None: not in it), from the core."""
    patterns = [as_pattern(p) for p in family]
    out: list[int | None] = [None] * len(rows)
    for nc in sorted({int(c) for c in t.contacts[rows]}):
        at = np.flatnonzero(t.contacts[rows] == nc)
        for k, r in zip(at, core.rank_combinations({"kind": "learned", "patterns": patterns}, nc, [t.states[rows[k]] for k in at])):
            out[k] = r
    return out


def budgeted(
    t: Training,
    rows: np.ndarray,
    family: list[Candidate],
    combinations: int | None = None,
    fraction: float | None = None,
    ranks: list[int | None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The family as ``pgr evaluate --budget`` runs it on grasps ``rows`` (the first N, or F of
    BF's 3^nc rounded down and at least 1, combinations of its set in the file's order; BF's
    set where no pattern fits): per grasp the combinations enumerated and whether the PGR is
    known to equal BF's. A grasp whose whole set is enumerated is covered as in
    :func:`held_out` (a pattern at an optimum, ties included, or BF); a cut one when BF's
    arg-max (``best_states``) lies in the enumerated prefix. A tied optimum earlier in the
    order is not known, so the coverage of a cut family is a lower bound of its % equal.
    ``ranks``: :func:`ranks_in` of the same grasps and family, when the caller has them."""
    if ranks is None:
        ranks = ranks_in(t, rows, family)
    spent = np.zeros(len(rows))
    covered = np.zeros(len(rows), dtype=bool)
    for nc in sorted({int(c) for c in t.contacts[rows]}):
        at = np.flatnonzero(t.contacts[rows] == nc)
        fitted = fitted_keys(family, nc)
        chosen = set(fitted)
        count = sum(pattern_count(p, nc) for p in fitted) if fitted else 3**nc
        cap = combinations if combinations is not None else max(1, math.floor(3**nc * fraction)) if fraction is not None else count
        n = min(count, max(1, cap))
        for k in at:
            r = ranks[k]
            spent[k] = n
            covered[k] = (bool(t.optima[rows[k]] & chosen) or not fitted) if n == count else r is not None and r < n
    return spent, covered


def coverage_curve(t: Training, rows: np.ndarray, family: list[Candidate] | None = None) -> list[tuple[float, float]]:
    """The learner's coverage-vs-cost curve on grasps ``rows``: (cost, coverage) of the family
    it learns within each budget of CURVE_BUDGETS and within the cost of each single pattern at
    an optimum (so the curve covers at least what any one pattern covers at its cost: the
    budgeted choice's first pattern is the one covering most among those that fit), of its
    greedy sequence to full coverage,
    and the anytime points of that sequence and of ``family`` (the file it writes) under
    ``evaluate --budget`` (:func:`budgeted`, each of CURVE_COMBINATIONS and CURVE_BUDGETS),
    reduced to the points that no cheaper point covers as much (ascending cost)."""
    greedy = choose(t, rows)
    points = set(greedy.curve)
    bf_cost = float(sum(3.0 ** int(c) for c in t.contacts[rows]))
    singles = {min(1.0, sum(pattern_count(k, int(c)) or 3.0 ** int(c) for c in t.contacts[rows]) / bf_cost) for k in candidates(t, rows)}
    for b in sorted(set(CURVE_BUDGETS) | singles):
        c = choose(t, rows, budget=b)
        if c.curve:
            points.add(c.curve[-1])
    for fam in {tuple(greedy.patterns), tuple(family or ())} - {()}:
        cuts = [{"combinations": n} for n in CURVE_COMBINATIONS] + [{"fraction": f} for f in CURVE_BUDGETS]
        ranks = ranks_in(t, rows, list(fam))
        for cut in cuts:
            spent, covered = budgeted(t, rows, list(fam), ranks=ranks, **cut)
            points.add((float(spent.sum()) / bf_cost, float(covered.mean())))
    frontier: list[tuple[float, float]] = []
    for cost, cov in sorted(points, key=lambda p: (p[0], -p[1])):
        if not frontier or cov > frontier[-1][1]:
            frontier.append((cost, cov))
    return frontier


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
        need = _round_up(choice.cheapest)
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


def fixed_points(results: pa.Table, t: Training) -> dict[str, tuple[float, float]]:
    """Each other heuristic of the results file on the training grasps: (combinations as a
    fraction of BF's, % of grasps whose PGR equals BF's), from its own rows (aligned with the
    bf rows by grasp id and occurrence, as pgr compare does)."""
    from .compare import align

    a = align(results.filter(pc.is_null(results["error"])) if "error" in results.column_names else results, "bf")
    keep = np.isin(a.grasp_id, np.array(t.ids, dtype=object))
    combos = {}
    for h in a.heuristics:
        rows = results.filter(pc.equal(results["heuristic"], h))
        by_id: dict[str, int] = {}
        for gid, n in zip(rows["grasp_id"].to_pylist(), rows["n_combinations"].to_pylist()):
            by_id.setdefault(gid, n)
        combos[h] = np.array([by_id.get(g, 0) for g in a.grasp_id[keep]], dtype=np.float64)
    out = {}
    for h in a.heuristics[1:]:
        present = a.present[h][keep]
        if not present.any() or h.startswith("learned:"):
            continue
        equal = equal_pgr(a.pgr[h][keep][present], a.pgr["bf"][keep][present])
        out[h] = (float(combos[h][present].sum() / combos["bf"][present].sum()), 100 * float(equal.mean()))
    return out


def coverage_at(curve: list[tuple[float, float]], cost: float) -> float:
    """The coverage a curve of :func:`coverage_curve` reaches within ``cost`` (a fraction of BF's)."""
    return max([c for x, c in curve if x <= cost * (1 + 1e-12)], default=0.0)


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
