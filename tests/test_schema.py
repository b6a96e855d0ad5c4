"""Grasp rows in, GraspDicts out (``schema.row_to_grasp``, ``schema.check_grasp_schema``,
``io.record_batches``, ``io.read_grasps``), called in-process as ``pgr_cli.evaluate`` calls
them: every refusal's exact message and field, the columns and batch sizes read, the wrench and
bounds passed through, the warnings logged. (Most were found by mutmut, docs/mutation-testing.md:
the CLI tests see these messages through a child ``pgr``, which mutmut cannot attribute.)"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import grasp_row

from pgr_cli.errors import InputError
from pgr_cli.io import TABLE_LABEL, read_grasps, record_batches
from pgr_cli.schema import GRASP_SCHEMA, REQUIRED_GRASP_COLUMNS, check_grasp_schema, row_to_grasp

OK_POINTS = grasp_row()["points"]

# (field, value, the exact message; a trailing "…" means "starts with")
BAD_VALUES = [
    ("points", "abc", "expected a list of lists, got str"),
    ("points", [OK_POINTS[0], "xyz", OK_POINTS[2]], "row 1 of the matrix is not a list"),
    ("points", [OK_POINTS[0], OK_POINTS[1], None], "row 2 of the matrix is null"),
    ("points", [OK_POINTS[0], OK_POINTS[1][:2], OK_POINTS[2]], "ragged matrix: rows have lengths [2, 3]"),
    ("normals", 7, "expected a list of lists, got int"),
    ("jacobian", [[1.0, "a"]] * 9, "not numeric (…"),
    ("synergy", [[[0.5]] * 3] * 9, "expected shape (9, 3), got (9, 3, 1)"),
    ("center", 5.0, "expected a list, got float"),
    ("center", [[0.0, 0.0, 0.0]], "expected shape (1,), got (1, 3)"),
    ("center", [0.0, None, 0.0], "contains a null value"),
    ("kq", "stiff", "expected a list of lists, got str"),
    ("kc", {"a": 1}, "expected a list, got dict"),
    ("wrench", [0.0, "x", 0.0, 0.0, 0.0, 0.0], "not numeric (…"),
    ("mu", "abc", "not a number: 'abc'"),
    ("fmax", [30.0], "not a number: [30.0]"),
    ("fmin", "x", "not a number: 'x'"),
    ("points", [], "no contacts (at least one is required)"),
    *((name, None, "required value is null") for name in REQUIRED_GRASP_COLUMNS if name != "grasp_id"),
]


@pytest.mark.parametrize("field, value, message", BAD_VALUES, ids=[f"{f}-{k}" for k, (f, _, _) in enumerate(BAD_VALUES)])
def test_a_bad_value_is_refused_naming_its_field(field: str, value: object, message: str) -> None:
    with pytest.raises(InputError) as e:
        row_to_grasp(grasp_row(**{field: value}))
    assert (e.value.file, e.value.row, e.value.field) == (None, None, field)
    if message.endswith("…"):
        assert e.value.message.startswith(message[:-1]) and len(e.value.message) > len(message), e.value.message
    else:
        assert e.value.message == message
    assert str(e.value) == f"field {field!r}: {e.value.message}"


def test_a_missing_or_mistyped_column_is_refused() -> None:
    with pytest.raises(InputError) as e:
        check_grasp_schema(GRASP_SCHEMA.remove(GRASP_SCHEMA.get_field_index("normals")), "g.parquet")
    assert (e.value.file, e.value.field, e.value.message) == ("g.parquet", "normals", "required column is missing")
    # a grasp_id of bytes is not a string column (string and large string are)
    binary = GRASP_SCHEMA.set(0, pa.field("grasp_id", pa.binary()))
    with pytest.raises(InputError) as e:
        check_grasp_schema(binary, "g.parquet")
    assert (e.value.field, e.value.message) == ("grasp_id", "column has type binary, expected string")
    check_grasp_schema(GRASP_SCHEMA.set(0, pa.field("grasp_id", pa.large_string())), "g.parquet")


def _table(rows: list[dict]) -> pa.Table:
    return pa.Table.from_pylist(rows, schema=GRASP_SCHEMA)


def test_record_batches_read_the_grasp_columns_in_batches(tmp_path: Path) -> None:
    rows = [grasp_row(f"g{k}") for k in range(5)]
    table = _table(rows).append_column("notes", pa.array(["long unused text"] * 5))
    path = tmp_path / "g.parquet"
    pq.write_table(table, path)
    for source in (table, path):
        batches = list(record_batches(source, 2))
        assert [b.num_rows for b in batches] == [2, 2, 1]
        assert all(b.schema.names == table.schema.names[:-1] for b in batches)  # the extra column is not read
    bad = table.drop_columns(["points"])
    with pytest.raises(InputError) as e:
        list(record_batches(bad, 2))
    assert (e.value.file, e.value.field) == (TABLE_LABEL, "points")


def test_read_grasps_batches_of_256_by_default() -> None:
    table = _table([grasp_row(f"g{k}") for k in range(300)])
    assert [len(b) for b in read_grasps(table, warn=False, check=False)] == [256, 44]


@pytest.mark.parametrize("check", [True, False])
def test_read_grasps_passes_the_wrench_through(check: bool) -> None:
    table = _table([grasp_row("a", wrench=[0.0, 0.0, -2.0, 0.0, 0.0, 0.0])])
    load = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]
    ((_, _, grasp),) = next(read_grasps(table, check=check))
    np.testing.assert_array_equal(grasp["wrench"], [0.0, 0.0, -2.0, 0.0, 0.0, 0.0])  # the row's
    ((_, _, grasp),) = next(read_grasps(table, check=check, wrench=load))
    np.testing.assert_array_equal(grasp["wrench"], load)  # the option's wins
    ((_, _, grasp),) = next(read_grasps(table, check=check, wrench=[0, 0, -9, 0, 0, 0]))
    assert grasp["wrench"].dtype == np.float64  # whole numbers too


def test_a_null_grasp_id_is_located() -> None:
    table = _table([grasp_row("a"), grasp_row(None)])
    with pytest.raises(InputError) as e:
        list(read_grasps(table))
    assert (e.value.file, e.value.row, e.value.grasp_id, e.value.field, e.value.message) == (TABLE_LABEL, 1, None, "grasp_id", "required value is null")


def test_warnings_name_the_file_row_and_grasp(caplog: pytest.LogCaptureFixture, tmp_path: Path) -> None:
    normals = [[2 * x for x in n] for n in grasp_row()["normals"]]
    path = tmp_path / "g.parquet"
    pq.write_table(_table([grasp_row("a"), grasp_row("b", normals=normals), grasp_row("a")]), path)
    with caplog.at_level(logging.WARNING, logger="pgr"):
        list(read_grasps(path))
    assert [r.getMessage() for r in caplog.records] == [f"{path}: row 1 (grasp 'b'): normal {i} has length 2 and was renormalised" for i in range(3)] + [
        f"{path}: row 2 (grasp 'a'): duplicate grasp_id, first at row 0; both are kept"
    ]
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="pgr"):
        list(read_grasps(path, check=False))  # a second pass: the core's checker is not run again
    assert [r.getMessage() for r in caplog.records] == [f"{path}: row 2 (grasp 'a'): duplicate grasp_id, first at row 0; both are kept"]


def test_unreadable_and_ambiguous_files_are_refused(tmp_path: Path) -> None:
    from pgr_cli.io import open_parquet, read_table

    path = tmp_path / "dup.parquet"
    pq.write_table(pa.table([pa.array([1]), pa.array([2])], names=["pgr", "pgr"]), path)
    with pytest.raises(InputError) as e:
        open_parquet(path)
    assert (e.value.file, e.value.field, e.value.message) == (str(path), "pgr", "the file has two columns of this name")
    good = tmp_path / "ok.parquet"
    pq.write_table(pa.table({"a": list(range(1000))}), good, compression="none")
    data = bytearray(good.read_bytes())
    data[4:64] = b"\xff" * 60  # the first page header, not the footer
    bad = tmp_path / "bad.parquet"
    bad.write_bytes(bytes(data))
    with pytest.raises(InputError) as e:
        read_table(bad)
    assert e.value.file == str(bad) and e.value.message.startswith("cannot read (") and e.value.field is None


def test_the_temporary_output_sits_beside_its_target(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Named after the target, in its folder, private (0600) while written; a name already taken
    is skipped."""
    import os
    import stat

    from pgr_cli import io as pio
    from pgr_cli.paths import TEMP_MARK, temp_name

    target = tmp_path / "out" / "results.parquet"
    taken = tmp_path / "out" / f"results.parquet{TEMP_MARK}taken"
    names = iter([taken.name, temp_name("results.parquet")])
    with pio.atomic_output(target) as tmp:
        assert Path(tmp).parent == target.parent and Path(tmp).name.startswith(f"results.parquet{TEMP_MARK}")
        assert stat.S_IMODE(os.stat(tmp).st_mode) == 0o600
    taken.write_text("someone else's")
    monkeypatch.setattr(pio, "temp_name", lambda name: next(names))
    with pio.atomic_output(target) as tmp:
        assert Path(tmp).name != taken.name and Path(tmp).parent == target.parent
    assert taken.read_text() == "someone else's"
