"""``pgr compare``: accuracy and speed of each heuristic against a baseline (SPEC §6)."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from .errors import InputError

log = logging.getLogger("pgr")

EQUAL_RTOL = 1e-9
# column -> accepted Arrow types
REQUIRED_RESULTS_COLUMNS = {
    "grasp_id": pa.types.is_string,
    "heuristic": pa.types.is_string,
    "pgr": lambda t: pa.types.is_floating(t) or pa.types.is_integer(t),
    "seconds": lambda t: pa.types.is_floating(t) or pa.types.is_integer(t),
    "n_contacts": pa.types.is_integer,
}

COMPARE_SCHEMA = pa.schema(
    [
        pa.field("heuristic", pa.string()),
        pa.field("n_contacts", pa.int64(), metadata={"doc": "null: all grasps; else the grasps with that nc"}),
        pa.field("n_grasps", pa.int64()),
        pa.field("mean_error_pct", pa.float64(), metadata={"doc": "mean of |B - H| / B * 100 (0 when B = 0)"}),
        pa.field("equal_pct", pa.float64(), metadata={"doc": "% of grasps with the baseline's PGR (1e-9 rel.)"}),
        pa.field("seconds", pa.float64()),
        pa.field("baseline_seconds", pa.float64()),
        pa.field("time_ratio", pa.float64(), metadata={"doc": "seconds / baseline_seconds"}),
    ]
)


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


def align(results: pa.Table, baseline: str = "bf", label: str = "<table>") -> Aligned:
    """Check a results table and align every heuristic's PGR and seconds on the baseline."""
    for name, accepts in REQUIRED_RESULTS_COLUMNS.items():
        if name not in results.column_names:
            raise InputError(label, "required column is missing", field=name)
        if not accepts(results.schema.field(name).type):
            raise InputError(label, f"column has the wrong type {results.schema.field(name).type}", field=name)
        if results[name].null_count:
            raise InputError(label, "column has null values", field=name)
    if "error" in results.column_names and results["error"].null_count < results.num_rows:
        failed = results.num_rows - results["error"].null_count
        log.warning("%s: %d result(s) with an error (no PGR) left out", label, failed)
        results = results.filter(pc.is_null(results["error"]))
    if "objective" in results.column_names:
        objectives = pc.unique(results["objective"]).to_pylist()
        if len(objectives) > 1:
            raise InputError(label, f"results mix objectives {objectives}; compare one at a time", field="objective")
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
            log.warning("%s: %d result(s) of %s have no %s result; left out", label,
                        rows.num_rows - joined.num_rows, h, baseline)
        pos = joined["pos"].to_numpy()
        aligned.present[h] = np.zeros(n, dtype=bool)
        aligned.present[h][pos] = True
        for target, column in ((aligned.pgr, "pgr"), (aligned.seconds, "seconds")):
            values = np.full(n, np.nan)
            values[pos] = joined[column].to_numpy()
            target[h] = values
    return aligned


def _stats(h: np.ndarray, b: np.ndarray, hs: np.ndarray, bs: np.ndarray) -> dict[str, float | int]:
    """NaN PGR (nothing admissible): equal to a NaN baseline; against a number, error 100 %."""
    h_nan, b_nan = np.isnan(h), np.isnan(b)
    h0, b0 = np.where(h_nan, 0.0, h), np.where(b_nan, 0.0, b)
    diff = np.abs(b0 - h0)
    error = np.divide(diff, np.abs(b0), out=np.zeros_like(b0), where=b0 != 0) * 100.0
    error[h_nan & ~b_nan] = 100.0
    equal = (diff <= EQUAL_RTOL * np.maximum(np.abs(b0), np.abs(h0))) & (h_nan == b_nan)
    n = len(h)
    seconds, base_seconds = float(np.sum(hs)), float(np.sum(bs))
    return {
        "n_grasps": n,
        "mean_error_pct": float(np.mean(error)) if n else float("nan"),
        "equal_pct": float(np.mean(equal) * 100.0) if n else float("nan"),
        "seconds": seconds,
        "baseline_seconds": base_seconds,
        "time_ratio": seconds / base_seconds if base_seconds > 0 else float("nan"),
    }


def compare(results: pa.Table, baseline: str = "bf", label: str = "<table>") -> pa.Table:
    """The comparison table (COMPARE_SCHEMA): per heuristic, one row over all grasps
    (``n_contacts`` null), then one row per number of contacts.

    Only grasps that both the heuristic and the baseline have are counted.
    """
    a = align(results, baseline, label)
    b, bs = a.pgr[baseline], a.seconds[baseline]
    rows = []
    groups = [None] + [int(nc) for nc in np.unique(a.n_contacts)]
    for nc in groups:
        for h in a.heuristics:
            mask = a.present[h].copy()
            if nc is not None:
                mask &= a.n_contacts == nc
            if mask.any() or nc is None:
                stats = _stats(a.pgr[h][mask], b[mask], a.seconds[h][mask], bs[mask])
                rows.append({"heuristic": h, "n_contacts": nc, **stats})
    return pa.Table.from_pylist(rows, schema=COMPARE_SCHEMA)


def print_comparison(table: pa.Table, baseline: str, console) -> None:
    """Rich tables: the overall statistics, then error and time ratio per number of contacts."""
    from rich.table import Table

    rows = table.to_pylist()
    overall = [r for r in rows if r["n_contacts"] is None]
    summary = Table(title=f"Heuristics vs {baseline}")
    for name in ("heuristic", "grasps", "mean % error", "% equal", "seconds", "time ratio"):
        summary.add_column(name, justify="left" if name == "heuristic" else "right")
    for r in overall:
        summary.add_row(r["heuristic"], str(r["n_grasps"]), f"{r['mean_error_pct']:.2f}", f"{r['equal_pct']:.2f}",
                        f"{r['seconds']:.3f}", _pct(r["time_ratio"]))
    console.print(summary)

    others = [r["heuristic"] for r in overall if r["heuristic"] != baseline]
    per_nc = Table(title=f"Per number of contacts: mean % error and time in % of {baseline}")
    for name in ["nc", "grasps", f"{baseline} s"] + [f"{h} {what}" for h in others for what in ("err", "time")]:
        per_nc.add_column(name, justify="right")
    by_key = {(r["heuristic"], r["n_contacts"]): r for r in rows}
    for nc in sorted({r["n_contacts"] for r in rows if r["n_contacts"] is not None}):
        base = by_key[(baseline, nc)]
        cells = [str(nc), str(base["n_grasps"]), f"{base['seconds']:.3f}"]
        for h in others:
            r = by_key.get((h, nc))
            cells += [f"{r['mean_error_pct']:.2f}", _pct(r["time_ratio"], sign="")] if r else ["-", "-"]
        per_nc.add_row(*cells)
    console.print(per_nc)


def _pct(ratio: float, sign: str = " %") -> str:
    return "-" if np.isnan(ratio) else f"{100.0 * ratio:.2f}{sign}"
