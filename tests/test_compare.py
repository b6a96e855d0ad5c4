"""`pgr compare` statistics on small hand-made results tables with known answers."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import assert_one_error_line

from pgr_cli.compare import compare
from pgr_cli.errors import InputError
from pgr_cli.plots import PLOT_FILES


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


def test_equality_tolerance() -> None:
    rows = BF + [("A", "h2", 10.0 * (1 + 1e-12), 1, 4), ("B", "h2", 0.0, 1, 4), ("C", "h2", 5.0 * (1 - 1e-6), 1, 5)]
    h2 = _by(compare(results(rows)))[("h2", None)]
    assert h2["equal_pct"] == pytest.approx(200 / 3)
    assert h2["mean_error_pct"] == pytest.approx(1e-4 / 3, rel=1e-3)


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
    """Margin PGR is NaN when no combination is admissible: NaN = NaN, NaN vs a number = 100 %."""
    nan = float("nan")
    bf = [("A", "bf", nan, 1.0, 4), ("B", "bf", 2.0, 1.0, 4), ("C", "bf", -1.0, 1.0, 4)]
    h4 = [("A", "h4", nan, 1.0, 4), ("B", "h4", nan, 1.0, 4), ("C", "h4", -1.5, 1.0, 4)]
    stats = _by(compare(results(bf + h4)))
    assert stats[("h4", None)]["n_grasps"] == 3
    assert stats[("h4", None)]["equal_pct"] == pytest.approx(100 / 3)
    assert stats[("h4", None)]["mean_error_pct"] == pytest.approx((0 + 100 + 50) / 3)
    assert stats[("bf", None)]["equal_pct"] == 100.0


def test_missing_grasps_left_out() -> None:
    stats = _by(compare(results(BF + H4[:2])))
    assert stats[("h4", None)]["n_grasps"] == 2
    assert ("h4", 5) not in stats
    assert stats[("h4", None)]["baseline_seconds"] == pytest.approx(3.0)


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
    code, out, err = pgr("compare", tmp_path / "results.parquet", "-o", tmp_path / "cmp.parquet",
                         "--plots", tmp_path / "figs")
    assert code == 0, err
    assert "h4" in out and "16.67" in out
    table = pq.read_table(tmp_path / "cmp.parquet")
    assert table.num_rows == 2 + 2 * 2  # (bf, h4) overall, then per nc 4 and 5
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
        "null_grasp_id": (table_bytes(table.set_column(0, "grasp_id", pa.array([None] + ["A"] * 5, pa.string()))),
                          "field 'grasp_id'"),
        "no_rows": (table_bytes(table.slice(0, 0)), "baseline 'bf'"),
    }
    for column in ("grasp_id", "heuristic", "pgr", "seconds", "n_contacts"):
        cases[f"missing_{column}"] = (table_bytes(table.drop_columns([column])), f"field '{column}'")
    return cases


@pytest.mark.parametrize("case", ["empty", "text", "truncated", "pgr_as_text", "null_grasp_id", "no_rows",
                                  *(f"missing_{c}" for c in ("grasp_id", "heuristic", "pgr", "seconds", "n_contacts"))])
def test_cli_bad_results_file(pgr, tmp_path: Path, case: str) -> None:
    content, needle = _bad_results(tmp_path)[case]
    (tmp_path / "results.parquet").write_bytes(content)
    out = tmp_path / "cmp.parquet"
    code, _, err = pgr("compare", tmp_path / "results.parquet", "-o", out, "--plots", tmp_path / "figs")
    assert_one_error_line(code, err, "results.parquet", needle)
    assert not out.exists() and not (tmp_path / "figs").exists()
