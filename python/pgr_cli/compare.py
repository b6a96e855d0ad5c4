"""``pgr compare``: accuracy and speed of each heuristic against a baseline (SPEC §6)."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from .errors import InputError
from .limits import MAX_MAGNITUDE
from .schema import Column
from .vocabulary import OBJECTIVES

log = logging.getLogger("pgr")

EQUAL_RTOL = 1e-9
# No PGR (an index bounded by the force limits) or time comes near MAX_MAGNITUDE; beyond it sums and
# plots overflow.
# column -> accepted Arrow types
REQUIRED_RESULTS_COLUMNS = {
    "grasp_id": pa.types.is_string,
    "heuristic": pa.types.is_string,
    "pgr": lambda t: pa.types.is_floating(t) or pa.types.is_integer(t),
    "seconds": lambda t: pa.types.is_floating(t) or pa.types.is_integer(t),
    "n_contacts": pa.types.is_integer,
}

_F64 = pa.float64()
COMPARE_COLUMNS: tuple[Column, ...] = (
    Column("heuristic", pa.string(), True, "", "", "the heuristic (the baseline is listed too: error 0, ratio 1)"),
    Column("n_contacts", pa.int64(), False, "", "", "null: all grasps; else the grasps with that number of contacts"),
    Column("n_grasps", pa.int64(), True, "", "", "grasps compared (both sides have a result); with 0, the % columns are NaN"),
    Column("mean_error_pct", _F64, True, "", "%", "mean over grasps of the % error 100 · abs(B − H) / abs(B) (0 where B = 0; 100 for NaN against a number)"),
    Column("std_error_pct", _F64, True, "", "%", "sample standard deviation (n − 1) of the % error; NaN for fewer than 2 grasps"),
    Column("median_error_pct", _F64, True, "", "%", "median of the % error"),
    Column("max_error_pct", _F64, True, "", "%", "largest % error"),
    Column("max_error_grasp", pa.string(), False, "", "", "grasp_id of the largest error (the first in the baseline's order); null when no grasp has an error"),
    Column("equal_pct", _F64, True, "", "%", "grasps whose PGR equals the baseline's to 1e-9 relative"),
    Column("seconds", _F64, True, "", "s", "the heuristic's seconds, summed over the compared grasps"),
    Column("baseline_seconds", _F64, True, "", "s", "the baseline's seconds over the same grasps"),
    Column("time_ratio", _F64, True, "", "", "seconds / baseline_seconds (a fraction; NaN when baseline_seconds = 0)"),
)
COMPARE_SCHEMA = pa.schema([c.field() for c in COMPARE_COLUMNS])


@dataclass
class Aligned:
    """Per-grasp results of every heuristic, aligned on the baseline's grasps.

    Grasps are in the baseline's row order; a grasp id repeated in the results is matched by
    occurrence (the k-th 'X' of a heuristic with the k-th 'X' of the baseline). ``present``
    marks the grasps a heuristic has a result for (elsewhere its values are NaN). A NaN PGR
    (margin objective, no admissible combination) is a result.
    """

    baseline: str
    heuristics: list[str]  # baseline first, then the others in order of appearance
    grasp_id: np.ndarray
    n_contacts: np.ndarray
    pgr: dict[str, np.ndarray]
    seconds: dict[str, np.ndarray]
    present: dict[str, np.ndarray]


def _occurrence(ids: pa.Array) -> np.ndarray:
    """0 for the first row of each id, 1 for its second row, ... (vectorised)."""
    codes = pc.dictionary_encode(ids).indices.to_numpy(zero_copy_only=False)
    order = np.argsort(codes, kind="stable")
    sorted_codes = codes[order]
    starts = np.r_[True, sorted_codes[1:] != sorted_codes[:-1]] if len(codes) else np.zeros(0, bool)
    first = np.maximum.accumulate(np.where(starts, np.arange(len(codes)), 0))
    occ = np.empty(len(codes), dtype=np.int64)
    occ[order] = np.arange(len(codes)) - first
    return occ


def _rows_of(results: pa.Table, heuristic: str) -> pa.Table:
    sub = results.filter(pc.equal(results["heuristic"], heuristic))
    occ = _occurrence(sub["grasp_id"].combine_chunks())
    return sub.select(["grasp_id", "pgr", "seconds", "n_contacts"]).append_column("occ", pa.array(occ))


def _checked_rows(results: pa.Table) -> np.ndarray:
    """The rows that carry a result: those without an ``error`` (whose PGR is NaN by design)."""
    if "error" not in results.column_names:
        return np.ones(results.num_rows, dtype=bool)
    return pc.is_null(results["error"]).to_numpy(zero_copy_only=False)


def _check_values(results: pa.Table, label: str) -> None:
    """Raise InputError at the first row (0-based, as in the file) whose values no results file
    can hold: an unknown objective, an infinite PGR, a NaN or negative PGR under the syngrasp
    objective (1 / min V; only a margin PGR is NaN, when no combination is admissible), a |PGR|
    or a time beyond MAX_MAGNITUDE, a time that is not a number >= 0, fewer than one contact, an
    empty (or blank) heuristic name. Rows with an ``error`` are not checked."""
    n = results.num_rows
    pgr = results["pgr"].to_numpy().astype(np.float64)
    seconds = results["seconds"].to_numpy().astype(np.float64)
    nc = results["n_contacts"].to_numpy()
    has_objective = "objective" in results.column_names
    objective = np.asarray(results["objective"].to_pylist() if has_objective else [None] * n, dtype=object)
    syngrasp = objective == "syngrasp"
    heuristic = results["heuristic"].to_pylist()
    blank = np.fromiter((not h.strip() for h in heuristic), dtype=bool, count=n)  # nulls are refused before
    rules = (
        ("heuristic", blank, lambda r: f"the heuristic name is {'empty' if not heuristic[r] else 'blank'} (a results row names its heuristic: bf, h4, ...)"),
        ("objective", ~np.isin(objective, OBJECTIVES) & has_objective, lambda r: f"unknown objective {objective[r]!r} (syngrasp or margin)"),
        ("pgr", np.isinf(pgr), lambda r: f"PGR is {pgr[r]:+} (a PGR is finite, or NaN under the margin objective)"),
        ("pgr", np.abs(pgr) > MAX_MAGNITUDE, lambda r: f"PGR {pgr[r]:g} is beyond ±{MAX_MAGNITUDE:g} (a corrupt value?)"),
        ("pgr", syngrasp & np.isnan(pgr), lambda r: "PGR is NaN under the syngrasp objective (only a margin PGR is NaN: nothing admissible)"),
        ("pgr", syngrasp & (pgr < 0), lambda r: f"PGR {pgr[r]:g} is negative under the syngrasp objective"),
        ("seconds", ~((seconds >= 0) & (seconds <= MAX_MAGNITUDE)), lambda r: f"{seconds[r]:g} is not a time (a number from 0 to {MAX_MAGNITUDE:g})"),
        ("n_contacts", nc < 1, lambda r: f"{nc[r]} contacts (at least 1)"),
    )
    bad = np.zeros(n, dtype=bool)
    for _, mask, _ in rules:
        bad |= mask
    bad &= _checked_rows(results)
    if bad.any():
        r = int(np.argmax(bad))
        field, _, message = next(rule for rule in rules if rule[1][r])
        raise InputError(label, message(r), row=r, field=field, grasp_id=results["grasp_id"][r].as_py())


def _check_baseline_ran(results: pa.Table, baseline: str, label: str) -> None:
    """Raise InputError when the baseline has rows but every one of them has an ``error``: there
    is no baseline PGR to compare with (rather than a warning and a baseline "not in the results")."""
    is_base = pc.fill_null(pc.equal(results["heuristic"], baseline), False).to_numpy(zero_copy_only=False)
    if not is_base.any() or _checked_rows(results)[is_base].any():
        return
    r = int(np.argmax(is_base))
    error = " ".join(str(results["error"][r].as_py()).split())
    shown = error if len(error) <= 80 else error[:77] + "..."
    raise InputError(
        label,
        f"every row of the baseline {baseline!r} failed ({int(is_base.sum())} rows with an error, the first {shown!r}): "
        "no baseline PGR to compare with; rerun pgr evaluate or choose another --baseline",
        row=r,
        field="error",
        grasp_id=results["grasp_id"][r].as_py(),
    )


def _some(ids) -> str:
    """Up to three grasp ids for a warning: "'A', 'B', 'C', ..."."""
    ids = list(ids)
    return ", ".join(repr(i) for i in ids[:3]) + (", ..." if len(ids) > 3 else "")


# the per-row settings that make two results values of one problem: frame (--compat), quality
# index and the force model; rows that differ in one of them are not comparable
SETTINGS = {"compat": "frame (--compat)", "objective": "objective", "mu": "friction (--mu)", "fmin": "--fmin", "fmax": "--fmax"}


def check_one_setting(results: pa.Table, label: str, verb: str, rows: np.ndarray | None = None) -> None:
    """Refuse rows that differ in one of :data:`SETTINGS` (a results file of two runs with other
    options): the first row that differs from the first is named (``rows``: the file's row of
    each row of ``results``), with both values."""
    for key, what in SETTINGS.items():
        if key not in results.column_names or results.num_rows == 0:
            continue
        values = results[key].to_pylist()
        if key == "compat":
            values = ["syngrasp" if v else "none" for v in values]
        k = next((i for i, v in enumerate(values) if v != values[0]), None)
        if k is not None:
            gid = results["grasp_id"][k].as_py() if "grasp_id" in results.column_names else None
            h = results["heuristic"][k].as_py() if "heuristic" in results.column_names else None
            h0 = results["heuristic"][0].as_py() if "heuristic" in results.column_names else None
            raise InputError(
                label,
                f"rows of other runs: {what} is {values[k]!r} here ({h}) but {values[0]!r} in the first row ({h0}); "
                f"{verb} the results of one {what} at a time (rerun pgr evaluate with the same options)",
                row=int(rows[k]) if rows is not None else k,
                field=key,
                grasp_id=gid,
            )


def align(results: pa.Table, baseline: str = "bf", label: str = "<table>") -> Aligned:
    """Check a results table and align every heuristic's PGR and seconds on the baseline.

    Results without a match on the other side (a heuristic's grasp the baseline lacks, or a
    baseline grasp the heuristic lacks) are left out, with a warning on the ``pgr`` logger."""
    for name, accepts in REQUIRED_RESULTS_COLUMNS.items():
        if name not in results.column_names:
            raise InputError(label, "required column is missing", field=name)
        if not accepts(results.schema.field(name).type):
            raise InputError(label, f"column has the wrong type {results.schema.field(name).type}", field=name)
        if results[name].null_count:
            raise InputError(label, "column has null values", field=name)
    _check_values(results, label)
    _check_baseline_ran(results, baseline, label)
    kept = np.arange(results.num_rows)
    if "error" in results.column_names and results["error"].null_count < results.num_rows:
        kept = np.flatnonzero(results["error"].is_null().to_numpy(zero_copy_only=False))
        failed = results.num_rows - results["error"].null_count
        log.warning("%s: %d result(s) with an error (no PGR) left out", label, failed)
        results = results.filter(pc.is_null(results["error"]))
    if "objective" in results.column_names:
        objectives = pc.unique(results["objective"]).to_pylist()
        if len(objectives) > 1:
            raise InputError(label, f"results mix objectives {objectives}; compare one at a time", field="objective")
    check_one_setting(results, label, "compare", kept)
    names = [h for h in pc.unique(results["heuristic"]).to_pylist() if h is not None]
    if baseline not in names:
        found = ", ".join(names) or "none"
        raise InputError(label, f"baseline {baseline!r} is not in the results (heuristics: {found})", field="heuristic")

    base_rows = _rows_of(results, baseline)
    n = base_rows.num_rows
    base = base_rows.select(["grasp_id", "occ"]).append_column("pos", pa.array(np.arange(n, dtype=np.int64)))
    aligned = Aligned(
        baseline=baseline,
        heuristics=[baseline] + [h for h in names if h != baseline],
        grasp_id=np.asarray(base_rows["grasp_id"].to_pylist(), dtype=object),
        n_contacts=base_rows["n_contacts"].to_numpy(),
        pgr={},
        seconds={},
        present={},
    )
    for h in aligned.heuristics:
        rows = _rows_of(results, h)
        joined = rows.join(base, keys=["grasp_id", "occ"], join_type="inner")
        if joined.num_rows < rows.num_rows:
            extra = rows.join(base, keys=["grasp_id", "occ"], join_type="left anti")["grasp_id"].to_pylist()
            log.warning("%s: %d result(s) of %s have no %s result (%s); left out", label, len(extra), h, baseline, _some(extra))
        pos = joined["pos"].to_numpy()
        aligned.present[h] = np.zeros(n, dtype=bool)
        aligned.present[h][pos] = True
        missing = aligned.grasp_id[~aligned.present[h]]
        if len(missing):
            log.warning("%s: %d grasp(s) of %s have no %s result (%s); left out of %s's statistics", label, len(missing), baseline, h, _some(missing), h)
        for target, column in ((aligned.pgr, "pgr"), (aligned.seconds, "seconds")):
            values = np.full(n, np.nan)
            values[pos] = joined[column].to_numpy()
            target[h] = values
    return aligned


def percent_error(h: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per grasp, the % error of the PGR ``h`` against the baseline's ``b`` (SPEC §6):
    100 · |B − H| / |B|, 0 where B = 0. |B|, not B: a margin PGR (newtons) is negative when no
    strictly feasible force distribution exists, and B would make such errors negative. A NaN
    PGR (margin, nothing admissible) against a number, on either side, is a 100 % error; NaN
    against NaN is 0 %."""
    h_nan, b_nan = np.isnan(h), np.isnan(b)
    h0, b0 = np.where(h_nan, 0.0, h), np.where(b_nan, 0.0, b)
    error = np.zeros(len(b0))
    with np.errstate(over="ignore"):  # against a baseline near 0 (say 1e-310) the error is +inf
        np.divide(np.abs(b0 - h0), np.abs(b0), out=error, where=b0 != 0)
        error *= 100.0
    error[h_nan != b_nan] = 100.0
    return error


def equal_pgr(h: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per grasp, whether ``h`` equals ``b`` to EQUAL_RTOL relative; NaN equals NaN only."""
    close = np.abs(b - h) <= EQUAL_RTOL * np.maximum(np.abs(b), np.abs(h))
    return close | (np.isnan(h) & np.isnan(b))


def _stats(error: np.ndarray, equal: np.ndarray, ids: np.ndarray, hs: np.ndarray, bs: np.ndarray) -> dict:
    """One row of COMPARE_SCHEMA (without heuristic and n_contacts) from per-grasp values."""
    n = len(error)
    nan = float("nan")
    seconds, base_seconds = float(np.sum(hs)), float(np.sum(bs))
    row = {
        "n_grasps": n,
        "mean_error_pct": nan,
        "std_error_pct": nan,
        "median_error_pct": nan,
        "max_error_pct": nan,
        "max_error_grasp": None,
        "equal_pct": nan,
        "seconds": seconds,
        "baseline_seconds": base_seconds,
        "time_ratio": seconds / base_seconds if base_seconds > 0 else nan,
    }
    if n == 0:
        return row
    worst = int(np.argmax(error))
    with np.errstate(invalid="ignore"):  # an infinite error (see percent_error) makes sd NaN
        row.update(
            mean_error_pct=float(np.mean(error)),
            std_error_pct=float(np.std(error, ddof=1)) if n > 1 else nan,
            median_error_pct=float(np.median(error)),
            max_error_pct=float(error[worst]),
            max_error_grasp=ids[worst] if error[worst] > 0 else None,
            equal_pct=float(np.mean(equal) * 100.0),
        )
    return row


def summarize(a: Aligned) -> pa.Table:
    """The comparison table (COMPARE_SCHEMA) of aligned results: per heuristic, one row over all
    grasps (``n_contacts`` null), then one row per number of contacts. Only grasps that both the
    heuristic and the baseline have are counted."""
    b, bs = a.pgr[a.baseline], a.seconds[a.baseline]
    error = {h: percent_error(a.pgr[h], b) for h in a.heuristics}
    equal = {h: equal_pgr(a.pgr[h], b) for h in a.heuristics}
    rows = []
    groups = [None] + [int(nc) for nc in np.unique(a.n_contacts)]
    for nc in groups:
        for h in a.heuristics:
            mask = a.present[h].copy()
            if nc is not None:
                mask &= a.n_contacts == nc
            if mask.any() or nc is None:
                stats = _stats(error[h][mask], equal[h][mask], a.grasp_id[mask], a.seconds[h][mask], bs[mask])
                rows.append({"heuristic": h, "n_contacts": nc, **stats})
    return pa.Table.from_pylist(rows, schema=COMPARE_SCHEMA)


def compare(results: pa.Table, baseline: str = "bf", label: str = "<table>") -> pa.Table:
    """:func:`align` then :func:`summarize`: the ``pgr compare`` table of a results table."""
    return summarize(align(results, baseline, label))


TERMINAL_WIDTH = 80  # the terminal tables never get wider (the Parquet table has every column)


def print_comparison(table: pa.Table, baseline: str, console) -> None:
    """Two Rich tables: the % error of each heuristic over all grasps, then error and time per
    number of contacts (and over all grasps). On a terminal at most TERMINAL_WIDTH wide (long
    names cut); off a terminal (a file, a pipe) printed whole."""
    from rich.table import Table

    rows = table.to_pylist()
    width = min(console.width, TERMINAL_WIDTH) if console.is_terminal else console.width
    overall = Table(title=f"% error vs {baseline} over all grasps (sd: sample, n − 1)", caption="n: grasps compared; worst: the grasp with the max error")
    _add_columns(overall, ["heuristic", "n", "mean", "sd", "median", "max", "worst", "% equal"], text=(0, 6))
    for r in rows:
        if r["n_contacts"] is None:
            numbers = ("mean_error_pct", "std_error_pct", "median_error_pct", "max_error_pct")
            overall.add_row(r["heuristic"], str(r["n_grasps"]), *(_num(r[key]) for key in numbers), r["max_error_grasp"] or "-", _num(r["equal_pct"]))
    console.print(overall, width=width)

    per_nc = Table(title=f"Per number of contacts: % error, and time in % of {baseline}")
    _add_columns(per_nc, ["nc", "heuristic", "grasps", "mean", "sd", "max", "seconds", "time %"], text=(1,))
    groups = sorted({r["n_contacts"] for r in rows if r["n_contacts"] is not None}) + [None]
    for nc in groups:
        group = [r for r in rows if r["n_contacts"] == nc]
        for k, r in enumerate(group):
            label = ("all" if nc is None else str(nc)) if k == 0 else ""
            per_nc.add_row(
                label,
                r["heuristic"],
                str(r["n_grasps"]),
                *(_num(r[key]) for key in ("mean_error_pct", "std_error_pct", "max_error_pct")),
                f"{r['seconds']:.3f}",
                _num(100.0 * r["time_ratio"]),
                end_section=k == len(group) - 1,
            )
    console.print(per_nc, width=width)


def _add_columns(table, names: list[str], text: tuple[int, ...]) -> None:
    """Numbers right-aligned and never cut; the ``text`` columns (names, grasp ids) left-aligned,
    cut with an ellipsis first when the table would be wider than the console."""
    for k, name in enumerate(names):
        if k in text:
            table.add_column(name, justify="left", overflow="ellipsis")
        else:
            table.add_column(name, justify="right", no_wrap=True)


def _num(x: float) -> str:
    """2 decimals (at most 8 characters); '-' for NaN (e.g. the sd of a single grasp)."""
    if np.isnan(x):
        return "-"
    return f"{x:.2f}" if abs(x) < 1e5 else f"{x:.2g}"
