"""`pgr compare` statistics on small hand-made results tables with known answers."""

from __future__ import annotations

import io
import math
import warnings
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import assert_one_error_line

from pgr_cli.compare import COMPARE_COLUMNS, COMPARE_SCHEMA, compare, print_comparison
from pgr_cli.errors import InputError
from pgr_cli.plots import COMPARE_PLOT_FILES as PLOT_FILES
from pgr_cli.schema import columns_markdown

REPO = Path(__file__).resolve().parents[1]


def results(rows: list[tuple[str, str, float, float, int]]) -> pa.Table:
    """Rows (grasp_id, heuristic, pgr, seconds, n_contacts)."""
    names = ["grasp_id", "heuristic", "pgr", "seconds", "n_contacts"]
    return pa.Table.from_pylist([dict(zip(names, r)) for r in rows])


BF = [("A", "bf", 10.0, 1.0, 4), ("B", "bf", 0.0, 2.0, 4), ("C", "bf", 5.0, 3.0, 5)]
H4 = [("A", "h4", 5.0, 0.5, 4), ("B", "h4", 0.0, 0.25, 4), ("C", "h4", 5.0, 0.25, 5)]


def _by(table: pa.Table) -> dict:
    return {(r["heuristic"], r["n_contacts"]): r for r in table.to_pylist()}


def test_known_answers() -> None:
    stats = _by(compare(results(BF + H4)))
    h4 = stats[("h4", None)]
    assert h4["n_grasps"] == 3
    assert h4["mean_error_pct"] == pytest.approx(100 * (0.5 + 0 + 0) / 3)
    assert h4["equal_pct"] == pytest.approx(200 / 3)
    assert h4["seconds"] == pytest.approx(1.0) and h4["baseline_seconds"] == pytest.approx(6.0)
    assert h4["time_ratio"] == pytest.approx(1 / 6)
    base = stats[("bf", None)]
    assert (base["mean_error_pct"], base["equal_pct"], base["time_ratio"]) == (0.0, 100.0, 1.0)
    four, five = stats[("h4", 4)], stats[("h4", 5)]
    assert (four["n_grasps"], four["mean_error_pct"], four["equal_pct"]) == (2, 25.0, 50.0)
    assert four["time_ratio"] == pytest.approx(0.75 / 3)
    assert (five["n_grasps"], five["mean_error_pct"], five["equal_pct"]) == (1, 0.0, 100.0)
    assert five["time_ratio"] == pytest.approx(0.25 / 3)


def test_dispersion_known_answers() -> None:
    """H4's errors are 50, 0, 0 % (A, B, C): sample sd 50 / sqrt(3), median 0, max 50 at A."""
    stats = _by(compare(results(BF + H4)))
    h4 = stats[("h4", None)]
    assert h4["std_error_pct"] == pytest.approx(50 / math.sqrt(3), rel=1e-12)  # n - 1; with n it is 23.57
    assert (h4["median_error_pct"], h4["max_error_pct"], h4["max_error_grasp"]) == (0.0, 50.0, "A")
    four = stats[("h4", 4)]  # errors 50, 0
    assert four["std_error_pct"] == pytest.approx(50 / math.sqrt(2), rel=1e-12)
    assert (four["median_error_pct"], four["max_error_pct"], four["max_error_grasp"]) == (25.0, 50.0, "A")
    five = stats[("h4", 5)]  # one grasp: no sample sd; no grasp with an error
    assert math.isnan(five["std_error_pct"])
    assert (five["median_error_pct"], five["max_error_pct"], five["max_error_grasp"]) == (0.0, 0.0, None)
    base = stats[("bf", None)]
    assert (base["std_error_pct"], base["median_error_pct"], base["max_error_pct"]) == (0.0, 0.0, 0.0)
    assert base["max_error_grasp"] is None


def test_dispersion_of_many_grasps_and_the_first_worst() -> None:
    """Against numpy on random PGRs; of two grasps with the same largest error, the first in the
    baseline's order is named."""
    rng = np.random.default_rng(3)
    b = rng.uniform(1, 50, 40)
    h = b * rng.uniform(0.2, 1.0, 40)
    h[[7, 30]] = b[[7, 30]] * 0.05  # the largest error, 95 %, twice
    ids = [f"g{k}" for k in range(40)]
    rows = [(i, "bf", float(x), 1.0, 4) for i, x in zip(ids, b)] + [(i, "h3", float(x), 1.0, 4) for i, x in zip(ids, h)]
    got = _by(compare(results(rows[40:] + rows[:40])))[("h3", None)]  # heuristic rows first
    error = np.abs(b - h) / b * 100
    assert got["mean_error_pct"] == pytest.approx(np.mean(error), rel=1e-12)
    assert got["std_error_pct"] == pytest.approx(np.std(error, ddof=1), rel=1e-12)
    assert got["median_error_pct"] == pytest.approx(np.median(error), rel=1e-12)
    assert got["max_error_pct"] == pytest.approx(95.0, rel=1e-12)
    assert got["max_error_grasp"] == "g7"


def test_error_is_relative_to_the_magnitude_of_the_baseline() -> None:
    """|B|, not B: margin PGRs (newtons) are negative when no strictly feasible force
    distribution exists; dividing by B would make their errors negative and cancel others."""
    bf = [("A", "bf", 2.0, 1.0, 4), ("B", "bf", -2.0, 1.0, 4), ("C", "bf", -4.0, 1.0, 4)]
    h4 = [("A", "h4", 1.0, 1.0, 4), ("B", "h4", -3.0, 1.0, 4), ("C", "h4", -2.0, 1.0, 4)]
    h4 = _by(compare(results(bf + h4)))[("h4", None)]
    assert h4["mean_error_pct"] == pytest.approx(50.0, rel=1e-12)  # 50, 50, 50 (with B: 50, -50, -50)
    assert h4["std_error_pct"] == pytest.approx(0.0, abs=1e-12)
    assert h4["max_error_pct"] == pytest.approx(50.0, rel=1e-12)


def test_equality_tolerance() -> None:
    rows = BF + [("A", "h2", 10.0 * (1 + 1e-12), 1, 4), ("B", "h2", 0.0, 1, 4), ("C", "h2", 5.0 * (1 - 1e-6), 1, 5)]
    h2 = _by(compare(results(rows)))[("h2", None)]
    assert h2["equal_pct"] == pytest.approx(200 / 3)
    assert h2["mean_error_pct"] == pytest.approx(1e-4 / 3, rel=1e-3)


@pytest.mark.parametrize("deviation, equal", [(5e-10, True), (9e-10, True), (2e-9, False), (5e-9, False), (5e-8, False)])
def test_equality_is_at_1e_9_relative(deviation: float, equal: bool) -> None:
    """% equal uses |B − H| ≤ 1e-9 · max(|B|, |H|): 9e-10 is equal, 2e-9 is not (a 1e-8 or
    1e-10 rule would fail one of them)."""
    rows = BF + [("A", "h2", 10.0 * (1 + deviation), 1, 4), ("B", "h2", 0.0, 1, 4), ("C", "h2", 5.0, 1, 5)]
    h2 = _by(compare(results(rows)))[("h2", None)]
    assert h2["equal_pct"] == pytest.approx(100.0 if equal else 200 / 3)


def test_rows_in_any_order_and_duplicates() -> None:
    """Grasps are matched by id (and by occurrence for a repeated id), not by row position."""
    bf = BF + [("A", "bf", 8.0, 1.0, 4)]
    # shuffled; the first h4 'A' (5.0) goes with the first bf 'A' (10.0), the second with the second
    h4 = [H4[2], H4[0], H4[1], ("A", "h4", 8.0, 0.5, 4)]
    stats = _by(compare(results(bf + h4)))[("h4", None)]
    assert stats["n_grasps"] == 4
    assert stats["equal_pct"] == pytest.approx(75.0)
    assert stats["mean_error_pct"] == pytest.approx(100 * 0.5 / 4)


def test_nan_pgr() -> None:
    """Margin PGR is NaN when no combination is admissible: NaN = NaN (0 %), and NaN against a
    number is a 100 % error whichever side the NaN is on (0 included)."""
    nan = float("nan")
    bf = [("A", "bf", nan, 1.0, 4), ("B", "bf", 2.0, 1.0, 4), ("C", "bf", -1.0, 1.0, 4), ("D", "bf", nan, 1.0, 4), ("E", "bf", 0.0, 1.0, 4)]
    h4 = [("A", "h4", nan, 1.0, 4), ("B", "h4", nan, 1.0, 4), ("C", "h4", -1.5, 1.0, 4), ("D", "h4", 3.0, 1.0, 4), ("E", "h4", nan, 1.0, 4)]
    stats = _by(compare(results(bf + h4)))
    got = stats[("h4", None)]
    assert got["n_grasps"] == 5
    assert got["equal_pct"] == pytest.approx(100 / 5)
    assert got["mean_error_pct"] == pytest.approx((0 + 100 + 50 + 100 + 100) / 5)
    assert (got["median_error_pct"], got["max_error_pct"], got["max_error_grasp"]) == (100.0, 100.0, "B")
    assert stats[("bf", None)]["equal_pct"] == 100.0
    assert stats[("bf", None)]["mean_error_pct"] == 0.0
    # the rule is symmetric: swapping the roles gives the same errors
    swapped = [(g, {"bf": "h4", "h4": "bf"}[m], p, s, n) for g, m, p, s, n in bf + h4]
    assert _by(compare(results(swapped)))[("h4", None)]["mean_error_pct"] == pytest.approx((0 + 100 + 100 / 3 + 100 + 100) / 5)  # C: |-1.5 - -1| / 1.5


def test_missing_grasps_left_out(caplog) -> None:
    with caplog.at_level("WARNING", logger="pgr"):
        stats = _by(compare(results(BF + H4[:2]), label="res.parquet"))
    assert stats[("h4", None)]["n_grasps"] == 2
    assert ("h4", 5) not in stats
    assert stats[("h4", None)]["baseline_seconds"] == pytest.approx(3.0)
    assert [r.getMessage() for r in caplog.records] == ["res.parquet: 1 grasp(s) of bf have no h4 result ('C'); left out of h4's statistics"]


def test_grasps_missing_from_either_side_are_warned(caplog) -> None:
    """A heuristic's grasp the baseline lacks, and baseline grasps a heuristic lacks: one warning each."""
    extra = [("Z", "h4", 1.0, 1.0, 4)]
    rows = BF + H4[1:] + extra + [("A", "h2", 1.0, 1.0, 4)]
    with caplog.at_level("WARNING", logger="pgr"):
        stats = _by(compare(results(rows), label="res.parquet"))
    assert sorted(r.getMessage() for r in caplog.records) == [
        "res.parquet: 1 grasp(s) of bf have no h4 result ('A'); left out of h4's statistics",
        "res.parquet: 1 result(s) of h4 have no bf result ('Z'); left out",
        "res.parquet: 2 grasp(s) of bf have no h2 result ('B', 'C'); left out of h2's statistics",
    ]
    assert (stats[("h4", None)]["n_grasps"], stats[("h2", None)]["n_grasps"]) == (2, 1)


def test_cli_warns_once_per_missing_side(pgr, tmp_path: Path) -> None:
    pq.write_table(results(BF + H4[:2]), tmp_path / "results.parquet")
    code, _, err = pgr("compare", tmp_path / "results.parquet", "--plots", tmp_path / "figs")
    assert code == 0, err
    assert err.strip().splitlines() == [f"pgr: warning: {tmp_path / 'results.parquet'}: 1 grasp(s) of bf have no h4 result ('C'); left out of h4's statistics"]


def test_bad_tables() -> None:
    with pytest.raises(InputError, match="baseline 'bf'"):
        compare(results(H4))
    with pytest.raises(InputError, match="seconds"):
        compare(results(BF + H4).drop_columns(["seconds"]))
    mixed = results(BF + H4).append_column("objective", pa.array(["syngrasp"] * 3 + ["margin"] * 3))
    with pytest.raises(InputError, match="objective"):
        compare(mixed)


def test_cli_table_and_plots(pgr, tmp_path: Path) -> None:
    pq.write_table(results(BF + H4), tmp_path / "results.parquet")
    code, out, err = pgr("compare", tmp_path / "results.parquet", "-o", tmp_path / "cmp.parquet", "--plots", tmp_path / "figs")
    assert code == 0, err
    assert "h4" in out and "16.67" in out
    table = pq.read_table(tmp_path / "cmp.parquet")
    assert table.num_rows == 2 + 2 * 2  # (bf, h4) overall, then per nc 4 and 5
    assert table.schema.equals(COMPARE_SCHEMA)
    h4 = _by(table)[("h4", None)]
    assert h4["std_error_pct"] == pytest.approx(50 / math.sqrt(3), rel=1e-12)
    assert (h4["median_error_pct"], h4["max_error_pct"], h4["max_error_grasp"]) == (0.0, 50.0, "A")
    assert "error_distribution.png" in PLOT_FILES
    for name in PLOT_FILES:
        data = (tmp_path / "figs" / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000


def test_cli_errors(pgr, tmp_path: Path) -> None:
    pq.write_table(results(H4), tmp_path / "results.parquet")
    code, _, err = pgr("compare", tmp_path / "results.parquet", "-o", tmp_path / "cmp.parquet")
    assert_one_error_line(code, err, "results.parquet", "baseline 'bf'")
    assert not (tmp_path / "cmp.parquet").exists()
    code, _, err = pgr("compare", tmp_path / "nope.parquet")
    assert_one_error_line(code, err, "nope.parquet")
    code, _, err = pgr("compare", tmp_path / "results.parquet", "--baseline", "h4")
    assert code == 0, err


def _bad_results(tmp_path: Path) -> dict[str, tuple[bytes, str]]:
    """name -> (file content, text the error must contain)."""
    good_path = tmp_path / "good.parquet"
    pq.write_table(results(BF + H4), good_path)
    good = good_path.read_bytes()

    def table_bytes(table: pa.Table) -> bytes:
        pq.write_table(table, tmp_path / "t.parquet")
        return (tmp_path / "t.parquet").read_bytes()

    table = results(BF + H4)
    cases = {
        "empty": (b"", "not a Parquet file"),
        "text": (b"grasp_id,heuristic\nA,bf\n", "not a Parquet file"),
        "truncated": (good[: len(good) // 2], "not a Parquet file"),
        "pgr_as_text": (table_bytes(table.set_column(2, "pgr", pa.array(["x"] * 6))), "field 'pgr'"),
        "null_grasp_id": (table_bytes(table.set_column(0, "grasp_id", pa.array([None] + ["A"] * 5, pa.string()))), "field 'grasp_id'"),
        "no_rows": (table_bytes(table.slice(0, 0)), "baseline 'bf'"),
    }
    for column in ("grasp_id", "heuristic", "pgr", "seconds", "n_contacts"):
        cases[f"missing_{column}"] = (table_bytes(table.drop_columns([column])), f"field '{column}'")
    return cases


@pytest.mark.parametrize(
    "case",
    [
        "empty",
        "text",
        "truncated",
        "pgr_as_text",
        "null_grasp_id",
        "no_rows",
        *(f"missing_{c}" for c in ("grasp_id", "heuristic", "pgr", "seconds", "n_contacts")),
    ],
)
def test_cli_bad_results_file(pgr, tmp_path: Path, case: str) -> None:
    content, needle = _bad_results(tmp_path)[case]
    (tmp_path / "results.parquet").write_bytes(content)
    out = tmp_path / "cmp.parquet"
    code, _, err = pgr("compare", tmp_path / "results.parquet", "-o", out, "--plots", tmp_path / "figs")
    assert_one_error_line(code, err, "results.parquet", needle)
    assert not out.exists() and not (tmp_path / "figs").exists()


def _with_objective(rows: list[tuple], objective: str | None) -> pa.Table:
    table = results(rows)
    if objective is None:
        return table
    return table.append_column("objective", pa.array([objective] * table.num_rows))


INF, NAN = float("inf"), float("nan")
# name -> (rows of bf then h4, objective or None, row of the error, grasp, field, text in the message)
BAD_VALUES = {
    "pgr_plus_inf": ([*BF, ("A", "h4", INF, 0.5, 4), *H4[1:]], "syngrasp", 3, "A", "pgr", "+inf"),
    "pgr_minus_inf_margin": ([*BF, *H4[:2], ("C", "h4", -INF, 0.25, 5)], "margin", 5, "C", "pgr", "-inf"),
    "pgr_inf_no_objective": ([BF[0], ("B", "bf", INF, 2.0, 4), BF[2], *H4], None, 1, "B", "pgr", "+inf"),
    "pgr_nan_syngrasp": ([*BF, *H4[:1], ("B", "h4", NAN, 0.25, 4), H4[2]], "syngrasp", 4, "B", "pgr", "NaN"),
    "pgr_negative_syngrasp": ([BF[0], BF[1], ("C", "bf", -5.0, 3.0, 5), *H4], "syngrasp", 2, "C", "pgr", "negative"),
    "seconds_nan": ([*BF, *H4[:2], ("C", "h4", 5.0, NAN, 5)], None, 5, "C", "seconds", "nan"),
    "seconds_inf": ([("A", "bf", 10.0, INF, 4), *BF[1:], *H4], "margin", 0, "A", "seconds", "inf"),
    "pgr_huge": ([*BF, *H4[:2], ("C", "h4", -1e101, 0.25, 5)], "margin", 5, "C", "pgr", "-1e+101 is beyond"),
    "seconds_huge": ([*BF, *H4[:1], ("B", "h4", 0.0, 2e100, 4), H4[2]], None, 4, "B", "seconds", "2e+100"),
    "seconds_negative": ([*BF, ("A", "h4", 5.0, -0.5, 4), *H4[1:]], None, 3, "A", "seconds", "-0.5"),
    "no_contacts": ([*BF, *H4[:1], ("B", "h4", 0.0, 0.25, 0), H4[2]], None, 4, "B", "n_contacts", "0 contacts"),
}


@pytest.mark.parametrize("case", sorted(BAD_VALUES))
def test_cli_bad_values_in_results_file(pgr, tmp_path: Path, case: str) -> None:
    """A value no results file can hold: one line naming file, row, grasp and field; exit 2;
    nothing written; no numpy warning."""
    rows, objective, row, gid, field, text = BAD_VALUES[case]
    path, out, figs = tmp_path / "results.parquet", tmp_path / "cmp.parquet", tmp_path / "figs"
    pq.write_table(_with_objective(rows, objective), path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code, stdout, err = pgr("compare", path, "-o", out, "--plots", figs)
    line = assert_one_error_line(code, err, f"{path}: row {row} (grasp '{gid}'): field '{field}': ", text)
    assert line.startswith(f"pgr: error: {path}: row {row} "), line
    assert stdout == "" and not out.exists() and not figs.exists()


def test_unknown_objective_is_refused(pgr, tmp_path: Path) -> None:
    table = results(BF + H4).append_column("objective", pa.array(["syngrasp"] * 4 + ["magrin"] * 2))
    pq.write_table(table, tmp_path / "results.parquet")
    code, _, err = pgr("compare", tmp_path / "results.parquet")
    assert_one_error_line(code, err, "row 4 (grasp 'B'): field 'objective': unknown objective 'magrin'")


def test_values_that_a_results_file_can_hold() -> None:
    """NaN under the margin objective (or without an objective column), PGR 0 under syngrasp, a
    0 s time; and rows with an ``error`` are not checked (their PGR is NaN by design)."""
    margin = [*BF, *H4[:2], ("C", "h4", NAN, 0.0, 5)]
    assert _by(compare(_with_objective(margin, "margin")))[("h4", None)]["max_error_grasp"] == "C"
    assert _by(compare(_with_objective(margin, None)))[("h4", None)]["mean_error_pct"] == pytest.approx(50.0)
    failed = _with_objective([*BF, *H4[:2], ("C", "h4", NAN, NAN, 5)], "syngrasp")
    failed = failed.append_column("error", pa.array([None] * 5 + ["internal error: boom"], pa.string()))
    assert _by(compare(failed))[("h4", None)]["n_grasps"] == 2


def test_degenerate_tables_raise_no_numpy_warning(pgr, tmp_path: Path) -> None:
    """A single grasp (no sample sd), a heuristic with no grasp in common with the baseline, zero
    baseline times, PGRs near the float limit, NaN everywhere: statistics, table and plots
    without a single RuntimeWarning."""
    tables = {
        "single": results([("A", "bf", 3.0, 0.0, 4), ("A", "h4", 1.0, 0.0, 4)]),
        "disjoint": results([("A", "bf", 3.0, 1.0, 4), ("B", "h4", 1.0, 1.0, 4)]),
        "huge": results([("A", "bf", 1e100, 1e100, 4), ("A", "h4", -1e100, 1e100, 4), ("B", "bf", 5e-324, 1e-300, 5), ("B", "h4", 1e100, 1e100, 5)]),
        "all_nan": results([("A", "bf", NAN, 1.0, 4), ("A", "h4", NAN, 1.0, 4)]),
        "baseline_only": results(BF),
    }
    for name, table in tables.items():
        pq.write_table(table, tmp_path / f"{name}.parquet")
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            code, out, err = pgr("compare", tmp_path / f"{name}.parquet", "-o", tmp_path / f"{name}.cmp.parquet", "--plots", tmp_path / name)
        assert code == 0, (name, err)
        assert "Warning" not in err, (name, err)
    single = _by(pq.read_table(tmp_path / "single.cmp.parquet"))[("h4", None)]
    assert math.isnan(single["std_error_pct"]) and math.isnan(single["time_ratio"])
    assert single["max_error_grasp"] == "A"
    disjoint = _by(pq.read_table(tmp_path / "disjoint.cmp.parquet"))[("h4", None)]
    assert disjoint["n_grasps"] == 0 and math.isnan(disjoint["mean_error_pct"])
    assert disjoint["max_error_grasp"] is None
    huge = _by(pq.read_table(tmp_path / "huge.cmp.parquet"))[("h4", None)]
    assert huge["max_error_pct"] == INF and huge["max_error_grasp"] == "B"  # 1e100 against 5e-324


def _rendered(table: pa.Table, width: int) -> list[str]:
    from rich.console import Console

    console = Console(width=width, file=io.StringIO(), color_system=None, force_terminal=True)
    print_comparison(table, "bf", console)
    return console.file.getvalue().splitlines()


def test_terminal_tables_fit_80_columns() -> None:
    """However wide the console, the tables stay within 80 columns: realistic names print whole,
    long names are cut (with an ellipsis), numbers never are."""
    rng = np.random.default_rng(1)
    rows = []
    for k in range(60):
        gid, nc, b = f"CubePos2_{k}", 3 + k % 12, float(rng.uniform(1, 50))
        rows += [(gid, h, b * f, 1.5, nc) for h, f in (("bf", 1), ("h1", 0.1), ("h2", 0.5), ("h3", 0.9), ("h4", 1))]
    for width in (80, 200, 1000):
        lines = _rendered(compare(results(rows)), width)
        assert max(map(len, lines)) <= 80, width
        assert "…" not in "\n".join(lines)
        assert any("CubePos2_" in line for line in lines)
    long_name, long_id = "a-heuristic-with-a-long-name", "a-grasp-id-much-longer-than-any-column"
    hostile = results([(long_id, "bf", 1e9, 1e4, 12), (long_id, long_name, 1.0, 1e4, 12), ("b", "bf", 3.0, 1.0, 11), ("b", long_name, 1.0, 1.0, 11)])
    lines = _rendered(compare(hostile), 1000)
    assert max(map(len, lines)) <= 80
    text = "\n".join(lines)
    assert "…" in text and "100.00" in text and "10001.000" in text  # time ratio 100 %, seconds whole


def test_the_docs_document_the_compare_table() -> None:
    assert columns_markdown(COMPARE_COLUMNS) in (REPO / "docs" / "reference" / "files.md").read_text(), "regenerate with python docs/gen_reference.py"


def _cells(lines: list[str]) -> list[list[str]]:
    """The cells of the table rows (box-drawn with │) of a rendering."""
    return [[c.strip() for c in line.strip().strip("│┃").split("│" if "│" in line.strip()[1:-1] else "┃")] for line in lines if line.strip()[:1] in "│┃"]


def test_the_terminal_report_of_known_answers() -> None:
    """The two tables of `pgr compare` for the known answers above: titles, caption, headers and
    every cell (H4's errors 50, 0, 0 %: mean 16.67, sample sd 28.87, median 0, max 50 at A)."""
    lines = _rendered(compare(results(BF + H4)), 200)
    text = "\n".join(lines)
    assert "% error vs bf over all grasps (sd: sample, n − 1)" in text
    assert "n: grasps compared; worst: the grasp with the max error" in text
    assert "Per number of contacts: % error, and time in % of bf" in text
    cells = _cells(lines)
    assert cells[:3] == [
        ["heuristic", "n", "mean", "sd", "median", "max", "worst", "% equal"],
        ["bf", "3", "0.00", "0.00", "0.00", "0.00", "-", "100.00"],  # no error: no worst grasp
        ["h4", "3", "16.67", "28.87", "0.00", "50.00", "A", "66.67"],
    ]
    assert cells[3:] == [
        ["nc", "heuristic", "grasps", "mean", "sd", "max", "seconds", "time %"],
        ["4", "bf", "2", "0.00", "0.00", "0.00", "3.000", "100.00"],
        ["", "h4", "2", "25.00", "35.36", "50.00", "0.750", "25.00"],
        ["5", "bf", "1", "0.00", "-", "0.00", "3.000", "100.00"],
        ["", "h4", "1", "0.00", "-", "0.00", "0.250", "8.33"],
        ["all", "bf", "3", "0.00", "0.00", "0.00", "6.000", "100.00"],
        ["", "h4", "3", "16.67", "28.87", "50.00", "1.000", "16.67"],
    ]
    no_worst = _cells(_rendered(compare(results(BF + [("A", "h4", 10.0, 0.5, 4)])), 200))
    assert no_worst[2] == ["h4", "1", "0.00", "-", "0.00", "0.00", "-", "100.00"]  # one grasp: no sd
    disjoint = _cells(_rendered(compare(results(BF[:1] + [("Z", "h4", 1.0, 1.0, 4)])), 200))
    assert disjoint[2] == ["h4", "0", "-", "-", "-", "-", "-", "-"]  # no grasp in common


def test_off_a_terminal_the_report_is_printed_whole() -> None:
    """A file or a pipe gets the whole table at the console's width (long names not cut)."""
    from rich.console import Console

    long_name = "a-heuristic-with-a-rather-long-name"
    table = compare(
        results([("a-grasp-id-much-longer-than-any-column", "bf", 2.0, 1.0, 4), ("a-grasp-id-much-longer-than-any-column", long_name, 1.0, 1.0, 4)])
    )
    console = Console(width=200, file=io.StringIO(), color_system=None, force_terminal=False)
    print_comparison(table, "bf", console)
    text = console.file.getvalue()
    assert long_name in text and "a-grasp-id-much-longer-than-any-column" in text and "…" not in text
    assert max(map(len, text.splitlines())) > 80


def test_warnings_show_three_grasp_ids_at_most() -> None:
    from pgr_cli.compare import _some

    assert _some(["A", "B", "C"]) == "'A', 'B', 'C'"
    assert _some(["A", "B", "C", "D"]) == "'A', 'B', 'C', ..."
    assert _some([]) == ""


def test_numbers_print_with_two_decimals_below_1e5() -> None:
    from pgr_cli.compare import _num

    assert (_num(math.nan), _num(0.0), _num(99999.994), _num(1e5), _num(100000.5), _num(-2.5e7)) == ("-", "0.00", "99999.99", "1e+05", "1e+05", "-2.5e+07")


def test_numbers_align_right_and_names_left() -> None:
    lines = _rendered(compare(results(BF + H4)), 200)
    header = next(line for line in lines if "heuristic" in line and "median" in line)
    row = next(line for line in lines if line.strip().startswith("│ bf") and "100.00" in line)
    raw = lambda line: line.strip()[1:-1].split("│")  # noqa: E731
    names, n, mean = raw(row)[0], raw(row)[1], raw(row)[2]
    assert names.startswith(" bf ") and names.rstrip() == " bf"  # left
    assert mean.endswith("0.00 ") and mean.startswith("  ")  # right ("mean" is narrower than 16.67)
    assert n == " 3 " and header.strip()[1:-1].split("┃")[2] == "  mean "  # headers aligned as their columns


def test_small_times_and_small_errors_are_reported() -> None:
    """A baseline faster than a second still gives a time ratio; an error below 1 % still names
    its grasp."""
    h = _by(compare(results([("A", "bf", 200.0, 0.5, 4), ("A", "h4", 199.0, 0.25, 4)])))[("h4", None)]
    assert h["time_ratio"] == pytest.approx(0.5) and h["baseline_seconds"] == pytest.approx(0.5)
    assert h["max_error_pct"] == pytest.approx(0.5) and h["max_error_grasp"] == "A"


def test_duplicated_ids_pair_in_file_order() -> None:
    """The k-th row of a grasp id in a heuristic pairs with the k-th row of that id in the
    baseline, however many there are and however the rows lie (40 rows of each of two ids:
    interleaved in the baseline, one id after the other in the heuristic)."""
    value = {gid: [float(k + 1) * (1 if gid == "A" else 3) for k in range(40)] for gid in ("A", "B")}
    rows = [(gid, "bf", value[gid][k], 1.0, 4) for k in range(40) for gid in ("A", "B")]
    rows += [(gid, "h4", value[gid][k], 1.0, 4) for gid in ("B", "A") for k in range(40)]
    h = _by(compare(results(rows)))[("h4", None)]
    assert h["n_grasps"] == 80 and h["equal_pct"] == 100.0 and h["max_error_pct"] == 0.0


@pytest.mark.parametrize(
    "table, field, message",
    [
        (results(BF).drop_columns(["seconds"]), "seconds", "required column is missing"),
        (results(BF).set_column(2, "pgr", pa.array([1.0, None, 2.0])), "pgr", "column has null values"),
        (
            results(BF + H4).append_column("objective", pa.array(["syngrasp"] * 5 + ["margin"])),
            "objective",
            "results mix objectives ['syngrasp', 'margin']; compare one at a time",
        ),
        (results(H4), "heuristic", "baseline 'bf' is not in the results (heuristics: h4)"),
        (results(BF)[:0], "heuristic", "baseline 'bf' is not in the results (heuristics: none)"),
    ],
)
def test_refusals_name_the_table_and_field(table: pa.Table, field: str, message: str) -> None:
    with pytest.raises(InputError) as e:
        compare(table, label="res.parquet")
    assert (e.value.file, e.value.field, e.value.message) == ("res.parquet", field, message)


def test_rows_with_an_error_are_counted_once_and_left_out(caplog) -> None:
    rows = results(BF + H4).append_column("error", pa.array([None] * 4 + ["boom", None]))
    with caplog.at_level("WARNING", logger="pgr"):
        stats = _by(compare(rows, label="res.parquet"))
    assert [r.getMessage() for r in caplog.records] == [
        "res.parquet: 1 result(s) with an error (no PGR) left out",
        "res.parquet: 1 grasp(s) of bf have no h4 result ('B'); left out of h4's statistics",
    ]
    assert stats[("h4", None)]["n_grasps"] == 2
    caplog.clear()
    with caplog.at_level("WARNING", logger="pgr"):
        compare(results(BF + H4).append_column("error", pa.array([None] * 6, pa.string())), label="res.parquet")
    assert caplog.records == []  # an error column with no error: nothing to say


def test_one_contact_results_are_accepted_and_nan_syngrasp_refused() -> None:
    one = _by(compare(results([("A", "bf", 2.0, 1.0, 1), ("A", "h4", 1.0, 1.0, 1)])))
    assert one[("h4", 1)]["mean_error_pct"] == 50.0
    nan = results(BF + H4).append_column("objective", pa.array(["syngrasp"] * 6))
    nan = nan.set_column(2, "pgr", pa.array([10.0, 0.0, 5.0, math.nan, 0.0, 5.0]))
    with pytest.raises(InputError) as e:
        compare(nan, label="res.parquet")
    assert (e.value.row, e.value.field, e.value.message) == (3, "pgr", "PGR is NaN under the syngrasp objective (only a margin PGR is NaN: nothing admissible)")


KNOWN_REPORT = """\
         % error vs bf over all grasps (sd: sample, n − 1)
┏━━━━━━━━━━━┳━━━┳━━━━━━━┳━━━━━━━┳━━━━━━━━┳━━━━━━━┳━━━━━━━┳━━━━━━━━━┓
┃ heuristic ┃ n ┃  mean ┃    sd ┃ median ┃   max ┃ worst ┃ % equal ┃
┡━━━━━━━━━━━╇━━━╇━━━━━━━╇━━━━━━━╇━━━━━━━━╇━━━━━━━╇━━━━━━━╇━━━━━━━━━┩
│ bf        │ 3 │  0.00 │  0.00 │   0.00 │  0.00 │ -     │  100.00 │
│ h4        │ 3 │ 16.67 │ 28.87 │   0.00 │ 50.00 │ A     │   66.67 │
└───────────┴───┴───────┴───────┴────────┴───────┴───────┴─────────┘
      n: grasps compared; worst: the grasp with the max error
         Per number of contacts: % error, and time in % of bf
┏━━━━━┳━━━━━━━━━━━┳━━━━━━━━┳━━━━━━━┳━━━━━━━┳━━━━━━━┳━━━━━━━━━┳━━━━━━━━┓
┃  nc ┃ heuristic ┃ grasps ┃  mean ┃    sd ┃   max ┃ seconds ┃ time % ┃
┡━━━━━╇━━━━━━━━━━━╇━━━━━━━━╇━━━━━━━╇━━━━━━━╇━━━━━━━╇━━━━━━━━━╇━━━━━━━━┩
│   4 │ bf        │      2 │  0.00 │  0.00 │  0.00 │   3.000 │ 100.00 │
│     │ h4        │      2 │ 25.00 │ 35.36 │ 50.00 │   0.750 │  25.00 │
├─────┼───────────┼────────┼───────┼───────┼───────┼─────────┼────────┤
│   5 │ bf        │      1 │  0.00 │     - │  0.00 │   3.000 │ 100.00 │
│     │ h4        │      1 │  0.00 │     - │  0.00 │   0.250 │   8.33 │
├─────┼───────────┼────────┼───────┼───────┼───────┼─────────┼────────┤
│ all │ bf        │      3 │  0.00 │  0.00 │  0.00 │   6.000 │ 100.00 │
│     │ h4        │      3 │ 16.67 │ 28.87 │ 50.00 │   1.000 │  16.67 │
└─────┴───────────┴────────┴───────┴───────┴───────┴─────────┴────────┘"""


def test_the_whole_report_of_known_answers() -> None:
    """The documented `pgr compare` layout, whole: names and grasp ids left, numbers right, one
    section per number of contacts (the values are the known answers above)."""
    assert [line.rstrip() for line in _rendered(compare(results(BF + H4)), 200)] == KNOWN_REPORT.splitlines()


def test_cli_a_baseline_whose_rows_all_failed_is_one_line(pgr, tmp_path: Path) -> None:
    """Every bf row with an ``error``: one line saying so (not a warning then "baseline 'bf' is
    not in the results"), exit 2, nothing written; with one good bf row the others are left out."""
    path, out, figs = tmp_path / "results.parquet", tmp_path / "cmp.parquet", tmp_path / "figs"
    errors = pa.array(["core panic: boom"] * 3 + [None] * 3, pa.string())
    pq.write_table(results(BF + H4).append_column("error", errors), path)
    before = path.read_bytes()
    code, stdout, err = pgr("compare", path, "-o", out, "--plots", figs)
    assert_one_error_line(code, err, f"{path}: row 0 (grasp 'A'): field 'error': ", "every row of the baseline 'bf' failed", "3 rows", "core panic: boom")
    assert stdout == "" and not out.exists() and not figs.exists() and path.read_bytes() == before
    errors = pa.array(["core panic: boom"] * 2 + [None] * 4, pa.string())
    pq.write_table(results(BF + H4).append_column("error", errors), path)
    code, _, err = pgr("compare", path)
    assert code == 0, err


@pytest.mark.parametrize("name, word", [("", "empty"), ("  ", "blank")])
def test_cli_an_empty_heuristic_name_is_refused(pgr, tmp_path: Path, name: str, word: str) -> None:
    path, out, figs = tmp_path / "results.parquet", tmp_path / "cmp.parquet", tmp_path / "figs"
    pq.write_table(results([*BF, *H4[:1], ("B", name, 0.0, 0.25, 4), H4[2]]), path)
    before = path.read_bytes()
    code, stdout, err = pgr("compare", path, "-o", out, "--plots", figs)
    assert_one_error_line(code, err, f"{path}: row 4 (grasp 'B'): field 'heuristic': ", f"heuristic name is {word}")
    assert stdout == "" and not out.exists() and not figs.exists() and path.read_bytes() == before
