"""The greedy choice of ``pgr learn``: the training grasps read from the bf rows of a results
file (their optima and pattern profiles), the candidate patterns (the optima's generalizations
with the rest in the allowed states), the patterns chosen until a coverage or within a budget,
and the coverage-vs-cost curve with the other heuristics' points on it. :mod:`pgr_cli.learn`
cross-validates the choice and writes the heuristic file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from . import core
from .compare import equal_pgr
from .errors import InputError
from .heuristicfile import Key, Pattern, as_pattern, fit, pattern_count, profile_keys
from .learn_rows import distinct, has_profile, key_of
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


def round_up(x: float) -> float:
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
