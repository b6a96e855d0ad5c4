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

FILES = ["grasps/4cp01.mat", "grasps/5cp01.mat", "grasps/CubePos2_1.mat", "drawn/PalmarPinch.mat", "drawn/LargeDiameter.mat"]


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


BAD_MATS = [
    "text",
    "v73",
    "missing_field",
    "missing_struct",
    "missing_path",
    "truncated",
    "empty",
    "no_variables",
    "not_a_struct",
    "nan_contact_label",
    "text_contacts",
    *(f"missing_{f}" for f in REQUIRED_FIELDS),
]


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


# --- every field the importer reads is checked: shape, real numeric dtype, finite, whole numbers
# where it labels or indexes, in range (one line naming the file and the field, exit 2, nothing
# written). Each case is FILES[0] (4cp01.mat: 4 fingers of 3 joints, 13 joints with the wrist,
# 3 synergies, 4 contacts) with the fields of ``changes`` replaced.


def _modified(folder: Path, data_file, name: str, changes: dict) -> Path:
    """FILES[0] with fields replaced: ``{"hand.qin": value}``, or a callable that takes the
    stored value (as float) and returns the new one; ``hand.F(2).base`` names a field of the
    second finger."""
    structs = _records(data_file)
    for field, change in changes.items():
        name_, key = field.split(".", 1)
        if key.startswith("F("):
            f, key = int(key[2 : key.index(")")]), key.rsplit(".", 1)[1]
            target = structs[name_]["F"][0, 0][0, f - 1]
        else:
            target = structs[name_]
        old = target[key][0, 0]
        target[key][0, 0] = change(np.array(old, dtype=float)) if callable(change) else change
    path = folder / f"{name}.mat"
    scipy.io.savemat(path, structs)
    return path


def _cp(row: int, col: int, value: float):
    def change(cp):
        cp[row, col] = value
        return cp

    return change


def _at(index, value):
    def change(a):
        a[index] = value
        return a

    return change


def _drop_last_joint(a):
    return a[:-1]


BAD_FIELDS = {  # case: (changes, field, needle)
    # the reviewer's four defects
    "qin_empty": ({"hand.qin": np.zeros((0, 1))}, "hand.qin", "is empty"),
    "cp_complex": ({"hand.cp": lambda cp: cp * (1 + 1j)}, "hand.cp", "complex"),
    "qin_999": ({"hand.qin": _at(5, 999)}, "hand.qin", "finger 999"),
    "qin_negative": ({"hand.qin": _at(5, -5)}, "hand.qin", "finger -5"),
    "alpha_7": ({"hand.cp": lambda cp: np.vstack([cp[:5], np.full((1, cp.shape[1]), 7.0), cp[6:]])}, "hand.cp(6,:)", "[0, 1]"),
    # the same class, in the other fields
    **{
        f"complex_{f}": ({f: lambda a: a * (1 + 1j)}, f, "complex")
        for f in ("hand.qin", "hand.qinf", "hand.S", "hand.Kq", "obj.center", "obj.normals", "hand.F(2).base", "hand.F(2).DHpars")
    },
    "logical_Kq": ({"hand.Kq": np.eye(13, dtype=bool)}, "hand.Kq", "logical"),
    "logical_qinf": ({"hand.qinf": lambda a: a != 0}, "hand.qinf", "logical"),
    "cell_cp": ({"hand.cp": lambda cp: np.array([[cp]], dtype=object)}, "hand.cp", "not a numeric array"),
    "alpha_negative": ({"hand.cp": _cp(5, 1, -0.1)}, "hand.cp(6,:)", "alpha -0.1"),
    "contact_type_2": ({"hand.cp": _cp(6, 0, 2)}, "hand.cp(7,:)", "hard-finger"),
    "contact_finger_5": ({"hand.cp": _cp(3, 0, 5)}, "hand.cp(4,:)", "finger 5"),
    "contact_link_4": ({"hand.cp": _cp(4, 0, 4)}, "hand.cp(5,:)", "link 4"),
    "contact_point_nan": ({"hand.cp": _cp(1, 2, np.nan)}, "hand.cp(1:3,:)", "finite"),
    "cp_14_rows": ({"hand.cp": lambda cp: np.vstack([cp, cp])}, "hand.cp", "expected 7 x nc"),
    "qinf_out_of_finger": ({"hand.qinf": _at(3, 4)}, "hand.qinf", "joints 1..3"),
    "qinf_duplicate": ({"hand.qinf": _at(2, 1)}, "hand.qinf", "both joint 1 of finger 1"),
    "qinf_short": ({"hand.qinf": _drop_last_joint}, "hand.qinf", "expected a vector of 13"),
    "qin_two_wrists": ({"hand.qin": _at(1, 0)}, "hand.qin", "both the wrist"),
    "qin_matrix": ({"hand.qin": lambda a: np.hstack([a, a])}, "hand.qin", "13 x 2"),
    "joint_not_listed": (
        {"hand.qin": _drop_last_joint, "hand.qinf": _drop_last_joint, "hand.S": _drop_last_joint, "hand.Kq": lambda k: k[:-1, :-1]},
        "hand.qin",
        "joint 3 of finger 4",
    ),
    "normals_3_contacts": ({"obj.normals": lambda n: n[:, :3]}, "obj.normals", "expected 3 x 4"),
    "center_matrix": ({"obj.center": lambda c: np.vstack([c, c]).T}, "obj.center", "expected a vector of 3"),
    "S_3d": ({"hand.S": lambda s: np.stack([s, s], axis=2)}, "hand.S", "13 x 3 x 2"),
    "Kq_14_rows": ({"hand.Kq": lambda k: np.vstack([k, k[:1]])}, "hand.Kq", "expected 13 x 13"),
    "Kq_not_positive": ({"hand.Kq": -np.eye(13)}, "hand.Kq", "positive definite"),
    "base_bottom_row": ({"hand.F(2).base": _at((3, 0), 1.0)}, "hand.F(2).base", "bottom row"),
    "base_not_rotation": ({"hand.F(2).base": lambda b: np.diag([2.0, 2.0, 2.0, 1.0]) @ b}, "hand.F(2).base", "not a rotation"),
    "dh_inf": ({"hand.F(2).DHpars": _at((1, 1), np.inf)}, "hand.F(2).DHpars", "finite"),
    "dh_huge": ({"hand.F(2).DHpars": _at((1, 3), 1e200)}, "hand.F(2).DHpars", "1e+100"),
}


@pytest.mark.parametrize("case", BAD_FIELDS)
def test_bad_field(pgr, data_file, tmp_path: Path, case: str) -> None:
    changes, field, needle = BAD_FIELDS[case]
    path = _modified(tmp_path, data_file, case, changes)
    out = tmp_path / "out.parquet"
    code, _, err = pgr("import-syngrasp", data_file(FILES[1]), path, "-o", out)
    assert_one_error_line(code, err, f"{case}.mat: field '{field}': ", needle)
    assert not out.exists()
    assert no_leftovers(tmp_path)


def test_bad_field_subprocess(data_file, tmp_path: Path) -> None:
    """No numpy warning (ComplexWarning) besides the one error line."""
    path = _modified(tmp_path, data_file, "cp_complex", BAD_FIELDS["cp_complex"][0])
    proc = run_pgr("import-syngrasp", path, "-o", tmp_path / "out.parquet")
    assert_one_error_line(proc.returncode, proc.stderr, "cp_complex.mat: field 'hand.cp': ", "complex")
    assert not (tmp_path / "out.parquet").exists()


@pytest.mark.parametrize("alpha", [0.0, 1.0])
def test_alpha_range_ends(pgr, data_file, tmp_path: Path, alpha: float) -> None:
    """alpha in [0, 1] closed (the reference data has contacts at alpha = 1)."""
    path = _modified(tmp_path, data_file, "alpha_end", {"hand.cp": _cp(5, 0, alpha)})
    code, _, err = pgr("import-syngrasp", path, "-o", tmp_path / "g.parquet")
    assert code == 0, err
    assert pq.read_table(tmp_path / "g.parquet")["alpha"].to_pylist()[0][0] == alpha
