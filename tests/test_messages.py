"""What pgr prints stays readable whatever the input holds: an error line is bounded (a few
names and a count), a file's control characters never reach the terminal (error lines, warning
lines and tables alike), a refusal names what is at fault (the option, not the grasp file), a
.mat file's sparse matrix is read as its matrix, a library's warning is a ``pgr: warning:`` line,
and an over-long output path is one line."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import scipy.io
import scipy.sparse
from conftest import REPO
from helpers import EXAMPLES, assert_one_error_line, grasp_row, run_ok, write_grasps
from test_import import FILES

GOOD = (REPO / "grasps" / "hands" / "gripper3.urdf").read_text()
HAND = "name: h\nurdf: hand.urdf\npalm: palm\n"


@pytest.mark.parametrize("n", [5, 1000, 100_000])
def test_a_urdf_with_many_stray_links_is_one_short_line(tmp_path: Path, pgr, n: int) -> None:
    """100,000 stray links gave a 1.19 MB error line: now a few names and the count."""
    stray = "".join(f'<link name="stray{i}"/>' for i in range(n))
    (tmp_path / "hand.urdf").write_text(GOOD.replace('<link name="palm"/>', '<link name="palm"/>' + stray))
    (tmp_path / "hand.yaml").write_text(HAND)
    code, out, err = pgr("hand", "show", tmp_path / "hand.yaml")
    line = assert_one_error_line(code, err, "hand.urdf", "link 'stray0'", f"{n + 1} roots", "a URDF is one tree")
    assert len(line) < 400, len(line)
    assert f"({n + 1} in all)" in line


ESC = "\x1b[2J\x1b[31m"


def _no_control(text: str) -> None:
    assert not [c for c in text if not c.isprintable() and c not in "\n"], repr(text[:200])


def test_control_characters_of_a_heuristic_name_reach_no_table(tmp_path: Path, pgr) -> None:
    """A heuristic file named with an escape sequence: evaluate's summary table shows it escaped."""
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a"), grasp_row("b")])
    heuristic = tmp_path / f"h{ESC}x.yaml"
    heuristic.write_text("patterns:\n  - {state1: 1, state2: 1, rest: detached}\n")
    code, out, err = pgr("evaluate", grasps, "-H", "bf", "-H", heuristic, "-o", tmp_path / "r.parquet")
    assert code == 0, err
    _no_control(out)
    _no_control(err)
    assert "\\x1b[2J" in out


@pytest.mark.parametrize("name", [f"h4{ESC}", "bell\x07and\x08back", "[bold]markup[/bold]"])
def test_control_characters_of_a_results_file_reach_no_table(tmp_path: Path, pgr, name: str) -> None:
    """pgr compare prints the results file's heuristic names and grasp ids: escaped, verbatim."""
    results = tmp_path / "r.parquet"
    run_ok("evaluate", EXAMPLES, "-H", "bf", "-H", "h4", "-o", results)
    t = pq.read_table(results)
    renamed = [name if h == "h4" else h for h in t["heuristic"].to_pylist()]
    ids = [f"{g}{ESC}" for g in t["grasp_id"].to_pylist()]
    t = t.set_column(t.column_names.index("heuristic"), "heuristic", pa.array(renamed))
    t = t.set_column(t.column_names.index("grasp_id"), "grasp_id", pa.array(ids))
    pq.write_table(t, results)
    code, out, err = pgr("compare", results)
    assert code == 0, err
    _no_control(out)
    shown = "".join(c if c.isprintable() else repr(c)[1:-1] for c in name)
    assert shown[:10] in out, out


def test_control_characters_in_an_error_line_are_escaped(tmp_path: Path, pgr) -> None:
    code, _, err = pgr("evaluate", tmp_path / f"no{ESC}such.parquet", "-H", "bf", "-o", tmp_path / "r.parquet")
    assert code == 2
    _no_control(err)


@pytest.mark.parametrize(
    "args, option",
    [
        (["--mass", "1e300"], "--mass"),
        (["--mass", "1e99", "--gravity", "0,0,-1e10"], "--mass"),
        (["--wrench", "0,0,1e200,0,0,0"], "--wrench"),
        (["--wrench", "0,0,0,0,-1e101,0"], "--wrench"),
    ],
)
def test_a_load_option_too_large_names_the_option(tmp_path: Path, pgr, args: list[str], option: str) -> None:
    """--mass 1e300 was blamed on "row 0 field 'wrench'" of the grasp file."""
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    code, out, err = pgr("evaluate", grasps, "-H", "bf", *args, "-o", tmp_path / "r.parquet")
    line = assert_one_error_line(code, err, f"option {option}", "1e+100")
    assert "row 0" not in line and "g.parquet" not in line
    assert not (tmp_path / "r.parquet").exists()


def _with_sparse(tmp_path: Path, data_file, field: str, value) -> Path:
    m = scipy.io.loadmat(data_file(FILES[0]), squeeze_me=False, struct_as_record=True)
    hand = m["hand"].copy()
    hand[field][0, 0] = value(hand[field][0, 0])
    path = tmp_path / f"sparse_{field}.mat"
    scipy.io.savemat(path, {"hand": hand, "obj": m["obj"]})
    return path


@pytest.mark.parametrize("field", ["S", "cp"])
def test_a_sparse_matrix_of_a_mat_file_is_read_as_its_matrix(tmp_path: Path, pgr, data_file, field: str) -> None:
    """MATLAB's sparse(...) was called "a cell or struct array"."""
    dense = tmp_path / "dense.parquet"
    run_ok("import-syngrasp", data_file(FILES[0]), "-o", dense)
    path = _with_sparse(tmp_path, data_file, field, scipy.sparse.csc_matrix)
    out = tmp_path / "sparse.parquet"
    code, _, err = pgr("import-syngrasp", path, "-o", out)
    assert code == 0, err
    a, b = pq.read_table(dense).to_pylist()[0], pq.read_table(out).to_pylist()[0]
    for k in ("points", "synergy", "finger", "link", "alpha"):
        assert a[k] == b[k], k


def test_a_huge_sparse_matrix_is_refused_as_sparse(tmp_path: Path, pgr, data_file) -> None:
    path = _with_sparse(tmp_path, data_file, "S", lambda s: scipy.sparse.csc_matrix((100_000, 100_000)))
    code, _, err = pgr("import-syngrasp", path, "-o", tmp_path / "o.parquet")
    assert_one_error_line(code, err, "sparse_S.mat", "hand.S", "sparse 100000x100000 matrix")
    assert "cell or struct" not in err


@pytest.mark.parametrize("category", [RuntimeWarning, UserWarning])
def test_a_library_warning_is_one_pgr_warning_line(tmp_path: Path, pgr, monkeypatch, category) -> None:
    """numpy's RuntimeWarning (overflow, invalid value) printed its own two lines."""
    import importlib

    compare = importlib.import_module("pgr_cli.compare")
    original = compare.print_comparison

    def noisy(*a, **k):
        if category is RuntimeWarning:
            with np.errstate(over="warn"):
                np.float64(1e308) * np.float64(10.0)
        else:
            warnings.warn("a library's note", category)
        return original(*a, **k)

    monkeypatch.setattr(compare, "print_comparison", noisy)
    results = tmp_path / "r.parquet"
    run_ok("evaluate", EXAMPLES, "-H", "bf", "-H", "h4", "-o", results)
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        code, out, err = pgr("compare", results)
    assert code == 0, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("pgr: warning: ") and category.__name__ in lines[0], err


def _long_folder(tmp_path: Path) -> Path:
    """A folder path over PATH_MAX (4096 bytes) of names each under NAME_MAX."""
    return tmp_path.joinpath(*["d" * 200] * 21)


@pytest.mark.parametrize("command", ["learn", "posegrid", "evaluate"])
def test_an_output_path_over_path_max_is_one_line(tmp_path: Path, pgr, command: str) -> None:
    """A PATH_MAX-long --plots of learn was a traceback; posegrid's passed the up-front check and
    replaced the previous grid before failing."""
    long = _long_folder(tmp_path)
    assert len(os.fsencode(long)) > 4096
    if command == "learn":
        results = tmp_path / "r.parquet"
        run_ok("evaluate", EXAMPLES, "-H", "bf", "--pattern-profile", "-o", results)
        out = tmp_path / "h.yaml"
        args = ["learn", results, "-o", out, "--folds", "0", "--plots", long]
        option = "--plots"
    elif command == "posegrid":
        out = tmp_path / "grid.parquet"
        args = ["posegrid", REPO / "grasps" / "cube60.yaml", "-o", out, "--plots", long]
        option = "--plots"
    else:
        out = long / "r.parquet"
        args = ["evaluate", EXAMPLES, "-H", "bf", "-o", out]
        option = "-o"
    previous = b"previous output"
    if command != "evaluate":
        out.write_bytes(previous)
    code, stdout, err = pgr(*args)
    assert_one_error_line(code, err, f"option {option}", "reaches the system's limit of 4096")
    if command != "evaluate":
        assert out.read_bytes() == previous
    assert not (tmp_path / ("d" * 200)).exists()
