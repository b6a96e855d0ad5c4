"""`pgr import-syngrasp`: reference .mat files to the grasp schema; the Jacobian recomputed by
the SPEC §2 rule equals the stored hand.J; bad .mat files fail cleanly."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import scipy.io
from helpers import assert_one_error_line, no_leftovers, run_pgr

from pgr_cli.schema import GRASP_SCHEMA

FILES = ["grasps/4cp01.mat", "grasps/5cp01.mat", "grasps/CubePos2_1.mat", "drawn/PalmarPinch.mat",
         "drawn/LargeDiameter.mat"]


def _load(path: Path):
    return scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)


@pytest.fixture(scope="module")
def imported(data_file, tmp_path_factory) -> tuple[list[Path], dict, object]:
    """(the .mat paths, rows of the imported file by grasp_id, its schema)"""
    paths = [data_file(f) for f in FILES]
    out = tmp_path_factory.mktemp("import") / "vizzy.parquet"
    proc = run_pgr("import-syngrasp", *paths, "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    table = pq.read_table(out)
    return paths, {r["grasp_id"]: r for r in table.to_pylist()}, table.schema


def test_schema(imported) -> None:
    paths, rows, schema = imported
    assert schema.names == GRASP_SCHEMA.names
    assert list(rows) == [p.stem for p in paths]  # file order kept


def test_jacobian_equals_stored(imported) -> None:
    paths, rows, _ = imported
    for path in paths:
        hand = _load(path)["hand"]
        row = rows[path.stem]
        # measured over all 138 reference files: 2.9e-14 mm/rad
        np.testing.assert_allclose(np.array(row["jacobian"]), hand.J, rtol=0, atol=1e-12, err_msg=path.name)


def test_fields(imported) -> None:
    paths, rows, _ = imported
    for path in paths:
        m = _load(path)
        hand, obj = m["hand"], m["obj"]
        row = rows[path.stem]
        cp = np.asarray(hand.cp, float).reshape(7, -1)
        nc = cp.shape[1]
        assert row["source"] == path.name
        np.testing.assert_array_equal(np.array(row["points"]), cp[:3].T)
        np.testing.assert_array_equal(np.array(row["normals"]), np.asarray(obj.normals).reshape(3, -1).T)
        np.testing.assert_array_equal(np.array(row["center"]), obj.center)
        np.testing.assert_array_equal(np.array(row["synergy"]), hand.S)
        np.testing.assert_array_equal(np.array(row["kq"]), hand.Kq)
        np.testing.assert_array_equal(np.array(row["kz"]), np.eye(hand.S.shape[1]))
        assert row["kc"] == [1.0] * nc
        assert row["finger"] == cp[3].astype(int).tolist() and row["link"] == cp[4].astype(int).tolist()
        assert row["alpha"] == cp[5].tolist()
        assert row["mu"] is None and row["fmin"] is None and row["fmax"] is None and row["wrench"] is None


def test_folder_sorted_by_name(data_file, tmp_path: Path, pgr) -> None:
    folder = tmp_path / "mats"
    folder.mkdir()
    for name, source in (("b.mat", FILES[0]), ("a.mat", FILES[1]), ("c.mat", FILES[3])):
        shutil.copy(data_file(source), folder / name)
    (folder / "notes.txt").write_text("not a grasp")
    code, _, err = pgr("import-syngrasp", folder, "-o", tmp_path / "g.parquet")
    assert code == 0, err
    table = pq.read_table(tmp_path / "g.parquet")
    assert table["grasp_id"].to_pylist() == ["a", "b", "c"]
    code, _, err = pgr("evaluate", tmp_path / "g.parquet", "-o", tmp_path / "r.parquet", "-H", "h4")
    assert code == 0, err
    assert pq.read_table(tmp_path / "r.parquet").num_rows == 3


def _fake_v73(path: Path) -> Path:
    """A MAT v7.3 header (HDF5 container): scipy refuses it with NotImplementedError."""
    text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    path.write_bytes(text.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02IM" + b"\0" * 512)
    return path


REQUIRED_FIELDS = ("hand.F", "hand.cp", "hand.qin", "hand.qinf", "hand.S", "obj.center", "obj.normals")


def _records(data_file) -> dict:
    """hand and obj of a reference file as MATLAB records (fields can be dropped or replaced)."""
    m = scipy.io.loadmat(data_file(FILES[0]), squeeze_me=False, struct_as_record=True)
    return {"hand": m["hand"], "obj": m["obj"]}


def _without(folder: Path, data_file, field: str) -> Path:
    import numpy.lib.recfunctions as rfn

    structs = _records(data_file)
    name, key = field.split(".")
    structs[name] = rfn.drop_fields(structs[name], key, usemask=False)
    path = folder / f"no_{name}_{key}.mat"
    scipy.io.savemat(path, structs)
    return path


def _with_cp(folder: Path, data_file, name: str, cp) -> Path:
    structs = _records(data_file)
    hand = structs["hand"].copy()
    hand["cp"][0, 0] = cp
    path = folder / f"{name}.mat"
    scipy.io.savemat(path, {"hand": hand, "obj": structs["obj"]})
    return path


def _bad_mats(folder: Path, data_file) -> dict[str, tuple[Path, str]]:
    text = folder / "text.mat"
    text.write_text("this is not a MATLAB file\n" * 20)
    no_f = folder / "no_fingers.mat"
    scipy.io.savemat(no_f, {"hand": {"qin": np.arange(3.0), "cp": np.zeros((7, 2))}, "obj": {"center": np.zeros(3)}})
    no_obj = folder / "no_obj.mat"
    m = _load(data_file(FILES[0]))
    scipy.io.savemat(no_obj, {"hand": {"qin": m["hand"].qin}})
    real = data_file(FILES[0]).read_bytes()
    truncated = folder / "truncated.mat"
    truncated.write_bytes(real[: len(real) // 2])
    empty = folder / "empty.mat"
    empty.write_bytes(b"")
    no_vars = folder / "no_vars.mat"
    scipy.io.savemat(no_vars, {"x": np.zeros(3)})
    not_struct = folder / "not_struct.mat"
    scipy.io.savemat(not_struct, {"hand": np.zeros(3), "obj": _records(data_file)["obj"]})
    nan_labels = np.array(_load(data_file(FILES[0]))["hand"].cp, dtype=float)
    nan_labels[4, 0] = np.nan
    return {
        **{f"missing_{f}": (_without(folder, data_file, f), f"field '{f}'") for f in REQUIRED_FIELDS},
        "truncated": (truncated, "not a readable MATLAB .mat file"),
        "empty": (empty, "not a readable MATLAB .mat file"),
        "no_variables": (no_vars, "no variable 'hand'"),
        "not_a_struct": (not_struct, "is not a struct"),
        "nan_contact_label": (_with_cp(folder, data_file, "nan_cp", nan_labels), "whole number"),
        "text_contacts": (_with_cp(folder, data_file, "text_cp", np.array(["abc"])), "not a numeric array"),
        "text": (text, "not a readable MATLAB .mat file"),
        "v73": (_fake_v73(folder / "v73.mat"), "v7.3"),
        "missing_field": (no_f, "field 'hand.F'"),
        "missing_struct": (no_obj, "field 'obj'"),
        "missing_path": (folder / "absent.mat", "no such file"),
    }


BAD_MATS = ["text", "v73", "missing_field", "missing_struct", "missing_path", "truncated", "empty", "no_variables",
            "not_a_struct", "nan_contact_label", "text_contacts", *(f"missing_{f}" for f in REQUIRED_FIELDS)]


@pytest.mark.parametrize("case", BAD_MATS)
def test_bad_mat(pgr, data_file, tmp_path: Path, case: str) -> None:
    path, needle = _bad_mats(tmp_path, data_file)[case]
    out = tmp_path / "out.parquet"
    # a good file first: nothing at all may be written when a later file is bad
    code, _, err = pgr("import-syngrasp", data_file(FILES[0]), path, "-o", out)
    assert_one_error_line(code, err, path.name, needle)
    assert not out.exists()
    assert no_leftovers(tmp_path)


def test_bad_mat_subprocess(data_file, tmp_path: Path) -> None:
    path, needle = _bad_mats(tmp_path, data_file)["v73"]
    proc = run_pgr("import-syngrasp", path, "-o", tmp_path / "out.parquet")
    assert_one_error_line(proc.returncode, proc.stderr, "v73.mat", needle)
    assert not (tmp_path / "out.parquet").exists()
