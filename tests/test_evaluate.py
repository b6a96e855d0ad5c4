"""`pgr evaluate` and `pgr_cli.evaluate` on valid input: results schema, precedence of
mu/fmin/fmax, warnings, duplicates, progress, atomic output."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import HELD, grasp_row, held_grasp_row, no_leftovers, write_grasps

import pgr_cli
from pgr_cli.io import atomic_parquet_writer, read_grasps
from pgr_cli.schema import GRASP_SCHEMA, RESULTS_SCHEMA, row_to_grasp

RESULTS_HEAD = ["grasp_id", "heuristic", "objective", "pgr", "pcr", "best_states", "n_contacts", "n_combinations", "n_admissible", "seconds"]


def test_results_schema_order() -> None:
    assert RESULTS_SCHEMA.names[: len(RESULTS_HEAD)] == RESULTS_HEAD
    assert RESULTS_SCHEMA.names[len(RESULTS_HEAD) :] == [
        "n_failed",
        "n_undetermined",
        "compat",
        "solver",
        "mu",
        "fmin",
        "fmax",
        "kg",
        "exhaustive",
        "pattern_pgr",
        "max_mass_kg",
        "error",
    ]


def test_cli_evaluate_default_output(pgr, tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "tri.parquet", [grasp_row("a"), grasp_row("b")])
    code, out, err = pgr("evaluate", grasps, "-H", "bf", "-H", "h4", "--compat", "syngrasp")
    assert code == 0, err
    results = pq.read_table(tmp_path / "tri_results.parquet")
    assert results.schema.names == RESULTS_SCHEMA.names
    assert results.schema.types == RESULTS_SCHEMA.types
    assert results["grasp_id"].to_pylist() == ["a", "a", "b", "b"]
    assert results["heuristic"].to_pylist() == ["bf", "h4"] * 2
    assert results["n_combinations"].to_pylist() == [27, 27] * 2  # h4 is bf below 4 contacts
    assert set(results["compat"].to_pylist()) == {True}
    assert set(results["objective"].to_pylist()) == {"syngrasp"}
    assert "bf" in out and "h4" in out  # the summary table
    assert no_leftovers(tmp_path)


def test_bounds_precedence(tmp_path: Path) -> None:
    """--mu/--fmin/--fmax override the file's values, a file's value the defaults 0.8/1/30, and
    the bounds used reach the computation: each row's PGR is that of the grasp with those bounds
    written into the file, and it changes with them (a grasp that holds, 4.17 at 0.8/1/30)."""

    def pgr_at(mu: float, fmin: float, fmax: float) -> float:
        table = pa.Table.from_pylist([held_grasp_row(mu=mu, fmin=fmin, fmax=fmax)], schema=GRASP_SCHEMA)
        return pgr_cli.evaluate(table, heuristic="h2")["pgr"][0].as_py()

    rows = [held_grasp_row("file", mu=1.0, fmin=0.5, fmax=25.0), held_grasp_row("default", mu=None, fmin=None, fmax=None)]
    grasps = write_grasps(tmp_path / "g.parquet", rows)
    res = pgr_cli.evaluate(grasps, heuristic="h2")
    assert res["mu"].to_pylist() == [1.0, 0.8]
    assert res["fmin"].to_pylist() == [0.5, 1.0]
    assert res["fmax"].to_pylist() == [25.0, 30.0]
    assert res["pgr"].to_pylist() == [pgr_at(1.0, 0.5, 25.0), pgr_at(0.8, 1.0, 30.0)]
    over = pgr_cli.evaluate(grasps, heuristic="h2", mu=0.9, fmax=20.0)
    assert over["mu"].to_pylist() == [0.9, 0.9]
    assert over["fmin"].to_pylist() == [0.5, 1.0]
    assert over["fmax"].to_pylist() == [20.0, 20.0]
    assert over["pgr"].to_pylist() == [pgr_at(0.9, 0.5, 20.0), pgr_at(0.9, 1.0, 20.0)]
    fmax_only = pgr_cli.evaluate(grasps, heuristic="h2", fmax=20.0)["pgr"].to_pylist()
    assert fmax_only == [pgr_at(1.0, 0.5, 20.0), pgr_at(0.8, 1.0, 20.0)]
    values = res["pgr"].to_pylist() + over["pgr"].to_pylist() + fmax_only
    assert len(set(values)) == 6 and min(values) > 1, values  # every setting its own PGR


def test_row_to_grasp_arrays() -> None:
    g = row_to_grasp(grasp_row(kc=[1.0, 2.0, 3.0]), mu=None, fmin=None, fmax=None)
    assert set(g) == {"points", "normals", "center", "jacobian", "synergy", "mu", "fmin", "fmax", "kc"}
    for key in ("points", "normals", "center", "jacobian", "synergy", "kc"):
        assert g[key].dtype == np.float64 and g[key].flags.c_contiguous
    assert g["points"].shape == (3, 3) and g["jacobian"].shape == (9, 9) and g["synergy"].shape == (9, 3)
    assert (g["mu"], g["fmin"], g["fmax"]) == (0.8, 1.0, 30.0)


def test_in_memory_table_matches_file(tmp_path: Path) -> None:
    rows = [held_grasp_row("a", HELD[0]), held_grasp_row("b", HELD[1], mu=1.0)]
    grasps = write_grasps(tmp_path / "g.parquet", rows)
    from_file = pgr_cli.evaluate(grasps, heuristic=["bf", "h3"])
    from_table = pgr_cli.evaluate(pa.Table.from_pylist(rows, schema=GRASP_SCHEMA), heuristic=["bf", "h3"])
    keep = [n for n in RESULTS_SCHEMA.names if n != "seconds"]
    assert from_file.select(keep).equals(from_table.select(keep))
    assert min(from_file["pgr"].to_pylist()) > 1  # grasps that hold: the numbers compared are not ~0


def test_progress_reaches_total(tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row(str(i)) for i in range(5)])
    calls: list[tuple[int, int]] = []
    res = pgr_cli.evaluate(grasps, heuristic=["bf", "h2"], progress=lambda d, t: calls.append((d, t)))
    assert calls, "no progress reported"
    done = [d for d, _ in calls]
    assert done == sorted(done)
    assert calls[-1][0] == calls[-1][1] == sum(res["n_combinations"].to_pylist())


def test_small_batches(tmp_path: Path) -> None:
    """Several batches: row indices and grasp ids stay right across batch boundaries."""
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row(f"g{i}") for i in range(7)])
    batches = list(read_grasps(grasps, batch_size=3))
    assert [len(b) for b in batches] == [3, 3, 1]
    assert [(i, gid) for b in batches for i, gid, _ in b] == [(i, f"g{i}") for i in range(7)]
    settings = pgr_cli.Settings(heuristics="h2")
    results = pa.Table.from_batches(list(pgr_cli.iter_evaluate(grasps, settings, batch_size=3)))
    assert results["grasp_id"].to_pylist() == [f"g{i}" for i in range(7)]


def test_duplicate_ids_warned_and_kept(pgr, tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("same"), grasp_row("same")])
    code, _, err = pgr("evaluate", grasps, "-o", tmp_path / "r.parquet", "-H", "h2")
    assert code == 0, err
    warnings = [line for line in err.splitlines() if line.startswith("pgr: warning:")]
    assert len(warnings) == 1 and "row 1" in warnings[0] and "duplicate" in warnings[0]
    assert pq.read_table(tmp_path / "r.parquet")["grasp_id"].to_pylist() == ["same", "same"]


def test_renormalised_normal_warns_once(pgr, tmp_path: Path) -> None:
    row = grasp_row("long")
    row["normals"] = [[1.01 * x for x in n] for n in row["normals"]]
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("ok"), row])
    code, _, err = pgr("evaluate", grasps, "-o", tmp_path / "r.parquet", "-H", "bf")
    assert code == 0, err
    warnings = [line for line in err.splitlines() if line.startswith("pgr: warning:")]
    assert warnings and all("row 1" in w and "'long'" in w for w in warnings)
    assert len(warnings) == len(set(warnings))  # once per row, not once per pass


def test_atomic_writer_interrupted(tmp_path: Path) -> None:
    out = tmp_path / "out.parquet"
    out.write_bytes(b"old")
    schema = pa.schema([pa.field("x", pa.int64())])
    with pytest.raises(KeyboardInterrupt):
        with atomic_parquet_writer(out, schema) as writer:
            writer.write_table(pa.table({"x": [1, 2]}))
            raise KeyboardInterrupt
    assert out.read_bytes() == b"old"
    assert no_leftovers(tmp_path)
    with atomic_parquet_writer(out, schema) as writer:
        writer.write_table(pa.table({"x": [1, 2]}))
    assert pq.read_table(out)["x"].to_pylist() == [1, 2]
    assert no_leftovers(tmp_path)


def test_api_errors(tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row()])
    with pytest.raises(pgr_cli.OptionError, match="--mu"):
        pgr_cli.evaluate(grasps, mu=0.0)
    with pytest.raises(pgr_cli.OptionError, match="h7"):
        pgr_cli.evaluate(grasps, heuristic="h7")
    with pytest.raises(pgr_cli.InputError) as info:
        pgr_cli.evaluate(pa.Table.from_pylist([grasp_row(mu=-1.0)], schema=GRASP_SCHEMA))
    assert (info.value.file, info.value.row, info.value.field) == ("<table>", 0, "mu")


@pytest.mark.parametrize("check", [True, False])
def test_read_grasps_applies_the_bounds(check: bool) -> None:
    """The GraspDicts that ``read_grasps`` yields carry the bounds: options over the row's
    values over the defaults 0.8/1/30, with and without the core's check (both paths of
    ``pgr evaluate``: the validating pass and the evaluating one)."""
    table = pa.Table.from_pylist([grasp_row("a"), grasp_row("b", mu=0.5, fmin=2.0, fmax=20.0)], schema=GRASP_SCHEMA)

    def bounds(**options):
        return [(g["mu"], g["fmin"], g["fmax"]) for batch in read_grasps(table, check=check, **options) for _, _, g in batch]

    assert bounds() == [(0.8, 1.0, 30.0), (0.5, 2.0, 20.0)]
    assert bounds(mu=0.3, fmin=3.0, fmax=12.0) == [(0.3, 3.0, 12.0)] * 2
    assert bounds(fmax=12.0) == [(0.8, 1.0, 12.0), (0.5, 2.0, 12.0)]
    assert bounds(mu=0.3) == [(0.3, 1.0, 30.0), (0.3, 2.0, 20.0)]
    assert bounds(fmin=3.0) == [(0.8, 3.0, 30.0), (0.5, 3.0, 20.0)]


def test_a_null_and_a_nan_are_told_apart() -> None:
    """A null inside a matrix row or a vector is "a null value"; a NaN is a number (the core
    refuses it as not finite, with its own message)."""
    from pgr_cli.errors import InputError

    points = grasp_row()["points"]
    for field, value in (("points", [[0.0, None, 0.0]] + points[1:]), ("center", [0.0, None, 0.0])):
        with pytest.raises(InputError, match="contains a null value") as e:
            row_to_grasp(grasp_row(**{field: value}))
        assert e.value.field == field
    g = row_to_grasp(grasp_row(points=[[0.0, float("nan"), 0.0]] + points[1:], center=[float("nan"), 0.0, 0.0]))
    assert np.isnan(g["points"][0, 1]) and np.isnan(g["center"][0])


def test_grasp_schema_accepts_list_variants_and_refuses_a_wrong_depth() -> None:
    """List, large-list and fixed-size-list columns are all lists; integers are accepted for
    floats (not the reverse); a matrix where a vector is expected (or the reverse) is refused."""
    from pgr_cli.errors import InputError
    from pgr_cli.schema import check_grasp_schema

    def with_type(name: str, t: pa.DataType) -> pa.Schema:
        return GRASP_SCHEMA.set(GRASP_SCHEMA.get_field_index(name), pa.field(name, t))

    check_grasp_schema(GRASP_SCHEMA, "g.parquet")
    for name, t in (
        ("center", pa.large_list(pa.float64())),
        ("center", pa.list_(pa.float64(), 3)),
        ("points", pa.large_list(pa.list_(pa.float32()))),
        ("center", pa.list_(pa.int64())),
    ):
        check_grasp_schema(with_type(name, t), "g.parquet")
    for name, t in (("center", pa.list_(pa.list_(pa.float64()))), ("points", pa.list_(pa.float64())), ("finger", pa.list_(pa.float64())), ("mu", pa.string())):
        with pytest.raises(InputError, match="expected") as e:
            check_grasp_schema(with_type(name, t), "g.parquet")
        assert e.value.field == name
