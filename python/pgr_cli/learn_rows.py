"""The bf rows ``pgr learn`` learns from: read from a results file of ``pgr
evaluate``, every column it reads type-checked and every value checked against what evaluate
can write, each refusal naming the row in the file and the field."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from .compare import check_one_setting, equal_pgr
from .errors import InputError
from .heuristicfile import Key, profile_keys
from .limits import MAX_COUNT, MAX_MAGNITUDE
from .vocabulary import OBJECTIVES

# The most contacts of a bf row: BF enumerates 3^nc combinations and the core counts them in
# 64 bits (saturating at u64::MAX, settings._SATURATED), so no exhaustive bf result has more than 40
# (the core's set functions take up to 2^16 contacts, far beyond what 3^nc or a profile of
# (nc+1)(nc+2)/2 patterns can hold). Rows beyond it are refused before anything of their size is built.
MAX_BF_CONTACTS = max(n for n in range(64) if 3**n <= MAX_COUNT)


def key_of(states: str) -> Key:
    return (states.count("1"), states.count("2"))


def distinct(column: pa.ChunkedArray) -> list[Any]:
    return sorted(pc.unique(column).to_pylist())


def has_profile(bf: pa.Table) -> bool:
    """Whether the bf rows carry the pattern profile (``pattern_pgr`` not null on every row)."""
    return "pattern_pgr" in bf.column_names and bf["pattern_pgr"].null_count < bf.num_rows


def _is_number(t: pa.DataType) -> bool:
    return pa.types.is_floating(t) or pa.types.is_integer(t)


def _is_string(t: pa.DataType) -> bool:
    return pa.types.is_string(t) or pa.types.is_large_string(t)


def _is_numbers(t: pa.DataType) -> bool:
    return (pa.types.is_list(t) or pa.types.is_large_list(t)) and (_is_number(t.value_type) or pa.types.is_null(t.value_type))


# the columns learn reads: accepted Arrow types (integers where doubles are expected) and the
# type named when refused; every one but pattern_pgr and error is required to have a value
_READ_COLUMNS: dict[str, tuple[Any, str]] = {
    "grasp_id": (_is_string, "string"),
    "heuristic": (_is_string, "string"),
    "objective": (_is_string, "string"),
    "pgr": (_is_number, "double"),
    "best_states": (_is_string, "string"),
    "n_contacts": (pa.types.is_integer, "int64"),
    "compat": (pa.types.is_boolean, "bool"),
    "mu": (_is_number, "double"),
    "fmin": (_is_number, "double"),
    "fmax": (_is_number, "double"),
    "kg": (pa.types.is_integer, "int64"),
    "exhaustive": (pa.types.is_boolean, "bool"),
    "pattern_pgr": (_is_numbers, "list<double>"),
    "error": (_is_string, "string"),
}
_NULLABLE = ("pattern_pgr", "error")


def _check_types(results: pa.Table, label: str) -> None:
    for name, (accepts, expected) in _READ_COLUMNS.items():
        if name in results.column_names:
            t = results.schema.field(name).type
            if not (accepts(t) or pa.types.is_null(t)):  # a column of nulls only: refused by value
                raise InputError(label, f"column has type {t}, expected {expected}", field=name)


def _shown(states: str) -> str:
    return repr(states) if len(states) <= 40 else f"{states[:40]!r}... ({len(states)} characters)"


def _row_error(row: dict[str, Any], with_profile: bool) -> tuple[str, str] | None:
    """(field, message) of the first value of a bf row (its read columns) that pgr evaluate
    cannot have written, or None. In the order the later values depend on the earlier ones:
    n_contacts bounds what is built for the row, pgr decides whether it has an optimum,
    best_states and pattern_pgr must match both."""
    for name, value in row.items():
        if value is None and name not in _NULLABLE:
            return name, "required value is null"
    objective = row.get("objective", "syngrasp")
    nc, pgr, states = row["n_contacts"], float(row["pgr"]), row["best_states"]
    if objective not in OBJECTIVES:
        return "objective", f"unknown objective {objective!r} (syngrasp or margin)"
    if not 1 <= nc <= MAX_BF_CONTACTS:
        return "n_contacts", f"{nc} contacts: a bf row has 1 to {MAX_BF_CONTACTS} (3^nc combinations, which the core counts in 64 bits)"
    if math.isinf(pgr):
        return "pgr", f"PGR is {pgr:+} (a PGR is finite, or NaN under the margin objective)"
    if abs(pgr) > MAX_MAGNITUDE:
        return "pgr", f"PGR {pgr:g} is beyond ±{MAX_MAGNITUDE:g} (a corrupt value?)"
    if objective == "syngrasp" and math.isnan(pgr):
        return "pgr", "PGR is NaN under the syngrasp objective (only a margin PGR is NaN: nothing admissible)"
    if objective == "syngrasp" and pgr < 0:
        return "pgr", f"PGR {pgr:g} is negative under the syngrasp objective"
    informative = not math.isnan(pgr) if objective == "margin" else pgr > 0  # as _informative
    if states == "":
        if informative:
            return "best_states", f"empty (no admissible combination) but the PGR is {pgr:g}: an optimum has one state 1, 2 or 3 per contact ({nc})"
    elif len(states) != nc or not set(states) <= {"1", "2", "3"}:
        return "best_states", f"{_shown(states)} is not the states of {nc} contacts (n_contacts): one digit 1, 2 or 3 per contact"
    elif not informative and objective == "margin":
        return "best_states", f"{_shown(states)} but the PGR is NaN (no admissible combination: best_states is empty)"
    for name in ("mu", "fmin", "fmax"):
        if name in row and not math.isfinite(row[name]):
            return name, f"{name} {row[name]} is not finite"
    if "mu" in row and not row["mu"] > 0:
        return "mu", f"mu {row['mu']:g} is not > 0"
    if "fmin" in row and not row["fmin"] >= 0:
        return "fmin", f"fmin {row['fmin']:g} is negative"
    if "fmin" in row and "fmax" in row and not row["fmax"] > row["fmin"]:
        return "fmax", f"fmax {row['fmax']:g} is not above fmin {row['fmin']:g}"
    if "kg" in row and not 1 <= row["kg"] <= 2**32:
        return "kg", f"kg {row['kg']} is not between 1 and {2**32}"
    return _profile_error(row.get("pattern_pgr"), objective, pgr, nc, states, informative, with_profile)


def _profile_error(values: list | None, objective: str, pgr: float, nc: int, states: str, informative: bool, with_profile: bool) -> tuple[str, str] | None:
    """(field, message) when a row's ``pattern_pgr`` does not fit its contacts and PGR."""
    n_keys = (nc + 1) * (nc + 2) // 2
    if values is None:
        if with_profile and informative:
            return "pattern_pgr", f"null, its {nc} contacts have {n_keys} patterns: rerun pgr evaluate -H bf --pattern-profile"
        return None
    if len(values) != n_keys:
        return "pattern_pgr", f"has {len(values)} values, its {nc} contacts have {n_keys} patterns: rerun pgr evaluate -H bf --pattern-profile"
    keys = profile_keys(nc)
    v = np.array([math.nan if x is None else x for x in values], dtype=np.float64)
    bad = np.isinf(v) | (np.abs(v) > MAX_MAGNITUDE) | ((v < 0) & (objective == "syngrasp"))
    if bad.any():
        j = int(np.argmax(bad))
        rule = "finite, >= 0 under the syngrasp objective" if objective == "syngrasp" else "finite"
        return "pattern_pgr", f"the best of pattern {keys[j]} is {v[j]:g} (a pattern's best is {rule}, or NaN when none of its combinations is admissible)"
    if not informative:
        return None
    seen = ~np.isnan(v)
    above = seen & (v > pgr) & ~equal_pgr(v, np.full(len(v), pgr))
    if above.any():
        j = int(np.argmax(above))
        return "pattern_pgr", f"the best of pattern {keys[j]} is {v[j]:g}, above the PGR {pgr:g} (the PGR is the best of every pattern)"
    j = keys.index(key_of(states))
    if not (seen[j] and equal_pgr(v[j : j + 1], np.array([pgr]))[0]):
        return "pattern_pgr", f"the best of pattern {keys[j]} is {v[j]:g}, not the PGR {pgr:g} of its arg-max {_shown(states)} (best_states)"
    return None


def _check_bf_values(bf: pa.Table, rows: np.ndarray, label: str) -> None:
    """Raise InputError at the first bf row (named by its 0-based row in the file, ``rows``) with
    a value that no results file of pgr evaluate has: a null, an unknown objective, a contact
    count outside 1..MAX_BF_CONTACTS, a PGR that is infinite or beyond MAX_MAGNITUDE (or NaN
    or negative under the syngrasp objective), a ``best_states`` that is not one digit 1/2/3
    per contact (empty exactly when the PGR says nothing is admissible: 0, margin NaN; a
    syngrasp PGR 0 may keep an arg-max of quality 0), force bounds outside the options' rules,
    a ``pattern_pgr`` whose length does not match the contacts, with a non-finite best, or whose
    bests disagree with the PGR (none above it, the arg-max's pattern at it)."""
    names = [name for name in _READ_COLUMNS if name in bf.column_names and name not in ("heuristic", "error")]
    columns = {name: bf[name].to_pylist() for name in names}
    with_profile = has_profile(bf)
    for k in range(bf.num_rows):
        row = {name: columns[name][k] for name in names}
        found = _row_error(row, with_profile)
        if found is not None:
            raise InputError(label, found[1], row=int(rows[k]), field=found[0], grasp_id=row.get("grasp_id"))


def bf_rows(results: pa.Table, label: str) -> pa.Table:
    """The bf rows without an error, their values checked (:func:`_check_bf_values`)."""
    missing = [c for c in ("heuristic", "best_states", "n_contacts", "pgr") if c not in results.column_names]
    if missing:
        raise InputError(label, f"not a results file of pgr evaluate (no column {missing[0]!r})")
    _check_types(results, label)
    keep = pc.fill_null(pc.equal(results["heuristic"], "bf"), False)
    if "error" in results.column_names:
        keep = pc.and_(keep, pc.is_null(results["error"]))
    rows = np.flatnonzero(keep.to_numpy(zero_copy_only=False))
    bf = results.filter(keep)
    if bf.num_rows == 0:
        raise InputError(label, "no bf rows (without error) to learn from: run pgr evaluate -H bf first", field="heuristic")
    _check_bf_values(bf, rows, label)
    for key in ("compat", "objective"):
        if key in bf.column_names and len(distinct(bf[key])) > 1:
            raise InputError(label, f"the bf rows mix {key} values {distinct(bf[key])}: learn from one frame and objective at a time", field=key)
    check_one_setting(bf, label, "learn from", rows)
    if "exhaustive" in bf.column_names and not all(bf["exhaustive"].to_pylist()):
        k = bf["exhaustive"].to_pylist().index(False)
        raise InputError(
            label,
            "bf rows evaluated with --budget are not optima: rerun pgr evaluate -H bf without it",
            row=int(rows[k]),
            field="exhaustive",
            grasp_id=bf["grasp_id"][k].as_py() if "grasp_id" in bf.column_names else None,
        )
    return bf
