"""Bad input through the real CLI: exit code 2, one line naming file/row/field, no traceback,
no output file (and a previous output left intact)."""

from __future__ import annotations

import math
import os
import shutil
import signal
import struct
import subprocess
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import EXAMPLES, assert_one_error_line, grasp_row, no_leftovers, pgr_command, run_pgr, wide_row, write_grasps

from pgr_cli.schema import GRASP_SCHEMA

NUMERIC_FIELDS = ("points", "normals", "center", "jacobian", "synergy", "kq", "kz", "kc", "wrench", "mu", "fmin", "fmax")


def _full_row(**overrides) -> dict:
    """The helper grasp with every optional numeric field given."""
    full = dict(kq=np.eye(9).tolist(), kz=np.eye(3).tolist(), kc=[1.0] * 3, wrench=[0.0] * 6, mu=0.8, fmin=1.0, fmax=30.0)
    return grasp_row(**{**full, **overrides})


def _with_value(field: str, value: float) -> dict:
    """The full row with ``value`` as the first number of ``field``."""
    row = _full_row()
    x = row[field]
    if isinstance(x, list):
        target = x[0] if isinstance(x[0], list) else x
        target[0] = value
    else:
        row[field] = value
    return row


def _bad_rows() -> dict[str, tuple[dict, str]]:
    """name -> (row, field the error must name)."""
    good = grasp_row()
    nan_points = [list(p) for p in good["points"]]
    nan_points[1][2] = math.nan
    ragged = [list(n) for n in good["normals"]]
    ragged[2] = ragged[2][:2]
    short_normal = [list(n) for n in good["normals"]]
    short_normal[2] = [0.1, 0.0, 0.0]
    cases = {
        "nan": (grasp_row(points=nan_points), "points"),
        "jacobian_rows": (grasp_row(jacobian=np.eye(9)[:8].tolist()), "jacobian"),
        "synergy_rows": (grasp_row(synergy=np.ones((8, 3)).tolist()), "synergy"),
        "ragged": (grasp_row(normals=ragged), "normals"),
        "short_normal": (grasp_row(normals=short_normal), "normals"),
        "mu_zero": (grasp_row(mu=0.0), "mu"),
        "mu_negative": (grasp_row(mu=-0.5), "mu"),
        "fmax_le_fmin": (grasp_row(fmin=5.0, fmax=5.0), "fmax"),
        "no_contacts": (grasp_row(points=[], normals=[], jacobian=[]), "points"),
        "null_center": (grasp_row(center=None), "center"),
        "kc_length": (grasp_row(kc=[1.0, 1.0]), "kc"),
        "null_in_list": (grasp_row(center=[0.0, None, 0.0]), "center"),
        "zero_normal": (grasp_row(normals=[[0.0, 0.0, 0.0]] + good["normals"][1:]), "normals"),
        "fmin_negative": (grasp_row(fmin=-1.0), "fmin"),
        "fmax_below_fmin": (grasp_row(fmin=5.0, fmax=2.0), "fmax"),
        "fmax_zero_default_fmin": (grasp_row(fmax=0.0), "fmax"),
        "jacobian_too_many_rows": (grasp_row(jacobian=np.eye(10, 9).tolist()), "jacobian"),
        "synergy_vs_jacobian_columns": (grasp_row(jacobian=np.eye(9, 8).tolist()), "synergy"),
        "synergy_no_columns": (grasp_row(synergy=[[]] * 9), "synergy"),
        "ragged_points": (grasp_row(points=[good["points"][0], good["points"][1][:2], good["points"][2]]), "points"),
        "ragged_jacobian": (grasp_row(jacobian=[r[: 9 - (i % 2)] for i, r in enumerate(np.eye(9).tolist())]), "jacobian"),
        "ragged_synergy": (grasp_row(synergy=[[0.5, 0.0, 0.0]] * 8 + [[0.5]]), "synergy"),
        "center_length": (grasp_row(center=[0.0, 0.0]), "center"),
        "points_width": (grasp_row(points=[p + [0.0] for p in good["points"]]), "points"),
        "normals_count": (grasp_row(normals=good["normals"][:2]), "normals"),
        "wrench_length": (grasp_row(wrench=[0.0] * 5), "wrench"),
        "kq_not_spd": (grasp_row(kq=(-np.eye(9)).tolist()), "kq"),
        "kz_shape": (grasp_row(kz=np.eye(2).tolist()), "kz"),
        "kc_zero": (grasp_row(kc=[1.0, 0.0, 1.0]), "kc"),
        "null_points": (grasp_row(points=None), "points"),
        "too_many_joints": (grasp_row(jacobian=np.ones((9, 300)).tolist(), synergy=np.ones((300, 3)).tolist()), "jacobian"),
        "too_many_synergies": (grasp_row(synergy=np.ones((9, 300)).tolist()), "synergy"),
        "null_matrix_row": (grasp_row(jacobian=[None] + np.eye(9).tolist()[1:]), "jacobian"),
    }
    for field in NUMERIC_FIELDS:
        for name, value in (("nan", math.nan), ("inf", math.inf), ("-inf", -math.inf)):
            cases[f"{name}_{field}"] = (_with_value(field, value), field)
    return cases


BAD_ROWS = _bad_rows()


@pytest.mark.parametrize("case", sorted(BAD_ROWS))
def test_bad_row(pgr, tmp_path: Path, case: str) -> None:
    row, field = BAD_ROWS[case]
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row("ok"), dict(row, grasp_id="Bad1")])
    out = tmp_path / "results.parquet"
    code, _, err = pgr("evaluate", grasps, "-o", out, "-H", "bf")
    assert_one_error_line(code, err, "grasps.parquet", "row 1", "'Bad1'", f"field '{field}'")
    assert not out.exists()
    assert no_leftovers(tmp_path)


def test_missing_file(pgr, tmp_path: Path) -> None:
    out = tmp_path / "results.parquet"
    code, _, err = pgr("evaluate", tmp_path / "nope.parquet", "-o", out)
    assert_one_error_line(code, err, "nope.parquet", "no such file")
    assert not out.exists()


def _snappy_file(path: Path, rows: int = 300) -> bytes:
    table = pa.Table.from_pylist([grasp_row(str(i)) for i in range(rows)], schema=GRASP_SCHEMA)
    pq.write_table(table, path, compression="snappy")
    return path.read_bytes()


def _corrupt_pages(data: bytes, fraction: float) -> bytes:
    """Flip 64 bytes at ``fraction`` of the data pages; the footer stays readable."""
    footer = struct.unpack("<I", data[-8:-4])[0]
    end = len(data) - 8 - footer
    start = int(4 + fraction * (end - 4))
    out = bytearray(data)
    for k in range(start, min(start + 64, end)):
        out[k] ^= 0x5A
    return bytes(out)


BAD_FILES = {
    "text": (lambda data: b"grasp_id,points\nA,1\n", "not a Parquet file"),
    "empty": (lambda data: b"", "not a Parquet file"),
    "truncated_half": (lambda data: data[: len(data) // 2], "not a Parquet file"),
    "truncated_tail": (lambda data: data[:-7], "not a Parquet file"),
    "corrupt_pages_early": (lambda data: _corrupt_pages(data, 0.1), "cannot read"),
    "corrupt_pages_late": (lambda data: _corrupt_pages(data, 0.7), "cannot read"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_file(pgr, tmp_path: Path, case: str) -> None:
    make, needle = BAD_FILES[case]
    grasps = tmp_path / "grasps.parquet"
    grasps.write_bytes(make(_snappy_file(tmp_path / "good.parquet")))
    out = tmp_path / "results.parquet"
    code, _, err = pgr("evaluate", grasps, "-o", out, "-H", "h2")
    assert_one_error_line(code, err, "grasps.parquet", needle)
    assert not out.exists()
    assert no_leftovers(tmp_path)


def test_zero_rows(pgr, tmp_path: Path) -> None:
    grasps = tmp_path / "grasps.parquet"
    pq.write_table(GRASP_SCHEMA.empty_table(), grasps)
    out = tmp_path / "results.parquet"
    code, _, err = pgr("evaluate", grasps, "-o", out)
    assert_one_error_line(code, err, "grasps.parquet", "no grasps")
    assert not out.exists()


@pytest.mark.parametrize("column", ["grasp_id", "points", "normals", "center", "jacobian", "synergy"])
def test_missing_column(pgr, tmp_path: Path, column: str) -> None:
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row()], drop=(column,))
    out = tmp_path / "results.parquet"
    code, _, err = pgr("evaluate", grasps, "-o", out)
    assert_one_error_line(code, err, "grasps.parquet", f"field '{column}'", "missing")
    assert not out.exists()


WRONG_TYPES = {
    "grasp_id": pa.array([7]),
    "points": pa.array(["not numbers"]),
    "normals": pa.array([[1.0, 0.0, 0.0]]),  # a list where a list of lists is expected
    "center": pa.array([[[0.0, 0.0, 0.0]]]),  # one level too deep
    "jacobian": pa.array([[["a", "b"]]]),
    "synergy": pa.array([True]),
    "kq": pa.array([1.0]),
    "kc": pa.array([["1"]]),
    "mu": pa.array(["0.8"]),
    "fmax": pa.array([[30.0]]),
    "wrench": pa.array([{"x": 1.0}]),
}


@pytest.mark.parametrize("column", sorted(WRONG_TYPES))
def test_wrong_column_type(pgr, tmp_path: Path, column: str) -> None:
    table = pa.Table.from_pylist([grasp_row()])
    values = WRONG_TYPES[column]
    if column in table.schema.names:
        table = table.set_column(table.schema.get_field_index(column), column, values)
    else:
        table = table.append_column(column, values)
    pq.write_table(table, tmp_path / "grasps.parquet")
    out = tmp_path / "r.parquet"
    code, _, err = pgr("evaluate", tmp_path / "grasps.parquet", "-o", out)
    assert_one_error_line(code, err, "grasps.parquet", f"field '{column}'", "type")
    assert not out.exists()


@pytest.mark.parametrize(
    "options, needle",
    [
        (["--mu", "0"], ("--mu", "must be a finite number > 0, got 0.0")),
        (["--mu", "-1"], ("--mu", "must be a finite number > 0, got -1.0")),
        (["--mu", "nan"], ("--mu", "must be a finite number > 0, got NaN")),
        (["--fmin", "10", "--fmax", "5"], ("--fmax", "must be > fmin 10.0, got 5.0")),
        (["--fmin", "5", "--fmax", "5"], ("--fmax", "must be > fmin 5.0, got 5.0")),
        (["--fmin", "-1"], ("--fmin", "must be a finite number >= 0, got -1.0")),
        (["-H", "h9"], ("--heuristic", "unknown value 'h9'", "bf, h1, h2, h3, h4")),
        (["--objective", "best"], ("--objective", "'best' is not one of 'syngrasp', 'margin'")),
        (["--compat", "matlab"], ("--compat", "'matlab' is not one of 'none', 'syngrasp'")),
        (["--solver", "nelder"], ("--solver", "'nelder' is not one of 'newton', 'clarabel'")),
        (["--kg", "0"], ("--kg", "must be between 1 and 4294967296, got 0")),
        (["--threads", "-2"], ("--threads", "must be between 0 (one per core) and", "got -2")),
        (["--max-combinations", "abc"], ("--max-combinations", "'abc' is not a number")),
        (["--max-combinations", "0"], ("--max-combinations", "'0' is not a positive integer")),
        (["--max-combinations", "1.5"], ("--max-combinations", "'1.5' is not a positive integer")),
        (["--max-combinations", "1e30"], ("--max-combinations", "must be between 1 and 18446744073709551615")),
    ],
)
def test_bad_option(pgr, tmp_path: Path, options: list[str], needle: str | tuple[str, ...]) -> None:
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row()])
    out = tmp_path / "results.parquet"
    code, _, err = pgr("evaluate", grasps, "-o", out, *options)
    assert_one_error_line(code, err, *((needle,) if isinstance(needle, str) else needle))
    assert not out.exists()


def test_fmax_option_below_file_fmin(pgr, tmp_path: Path) -> None:
    """--fmax alone is checked against each row's fmin (file value or default 1)."""
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row()])
    code, _, err = pgr("evaluate", grasps, "-o", tmp_path / "r.parquet", "--fmax", "0.5")
    assert_one_error_line(code, err, "row 0", "fmax")


def test_combination_limit(pgr, tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row("A"), grasp_row("B")])
    out = tmp_path / "results.parquet"
    code, _, err = pgr("evaluate", grasps, "-o", out, "-H", "h2", "-H", "bf", "--max-combinations", "26")
    assert_one_error_line(code, err, "row 0", "'A'", "bf needs 27 combinations", "--max-combinations 26")
    assert not out.exists()


def test_max_combinations_accepts_float_notation(pgr, tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row()])
    code, _, err = pgr("evaluate", grasps, "-o", tmp_path / "r.parquet", "-H", "bf", "--max-combinations", "2.7e1")
    assert code == 0, err


def test_existing_output_kept_on_failure(pgr, tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row(), grasp_row("bad", mu=0.0)])
    out = tmp_path / "results.parquet"
    out.write_bytes(b"previous results")
    code, _, err = pgr("evaluate", grasps, "-o", out)
    assert_one_error_line(code, err, "row 1", "field 'mu'")
    assert out.read_bytes() == b"previous results"
    assert no_leftovers(tmp_path)


def test_output_is_input(pgr, tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row()])
    before = grasps.read_bytes()
    code, _, err = pgr("evaluate", grasps, "-o", grasps)
    assert_one_error_line(code, err, "input file")
    assert grasps.read_bytes() == before


def test_usage_error_is_one_line(pgr, tmp_path: Path) -> None:
    code, _, err = pgr("evaluate")
    assert_one_error_line(code, err)
    code, _, err = pgr("no-such-command")
    assert_one_error_line(code, err)
    code, _, err = pgr("import-syngrasp", tmp_path)  # -o is required
    assert_one_error_line(code, err, "-o")


# The subprocess runs check the real entry point: exit status, stderr, no traceback.


@pytest.mark.parametrize("case", ["nan", "ragged", "no_contacts", "inf_mu", "zero_normal", "fmin_negative", "synergy_rows", "too_many_joints"])
def test_subprocess_bad_row(tmp_path: Path, case: str) -> None:
    row, field = BAD_ROWS[case]
    grasps = write_grasps(tmp_path / "grasps.parquet", [dict(row, grasp_id="X")])
    out = tmp_path / "results.parquet"
    proc = run_pgr("evaluate", grasps, "-o", out)
    assert_one_error_line(proc.returncode, proc.stderr, "grasps.parquet", "row 0", "'X'", f"field '{field}'")
    assert not out.exists()


@pytest.mark.parametrize("case", ["empty", "truncated_half", "corrupt_pages_early"])
def test_subprocess_bad_file(tmp_path: Path, case: str) -> None:
    make, needle = BAD_FILES[case]
    grasps = tmp_path / "grasps.parquet"
    grasps.write_bytes(make(_snappy_file(tmp_path / "good.parquet")))
    proc = run_pgr("evaluate", grasps, "-o", tmp_path / "r.parquet")
    assert_one_error_line(proc.returncode, proc.stderr, "grasps.parquet", needle)
    assert not (tmp_path / "r.parquet").exists()


def test_subprocess_combination_limit(tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "grasps.parquet", [wide_row("big", nc=13, nq=40)])
    proc = run_pgr("evaluate", grasps, "-o", tmp_path / "r.parquet", "-H", "bf", "--max-combinations", "1e6")
    assert_one_error_line(proc.returncode, proc.stderr, "row 0", "bf needs 1594323 combinations", "--max-combinations 1000000")
    assert not (tmp_path / "r.parquet").exists()


def test_subprocess_missing_file_and_bad_option(tmp_path: Path) -> None:
    proc = run_pgr("evaluate", tmp_path / "missing.parquet", "-o", tmp_path / "r.parquet")
    assert_one_error_line(proc.returncode, proc.stderr, "missing.parquet")
    grasps = write_grasps(tmp_path / "grasps.parquet", [grasp_row()])
    proc = run_pgr("evaluate", grasps, "-o", tmp_path / "r.parquet", "--mu", "0")
    assert_one_error_line(proc.returncode, proc.stderr, "--mu")
    assert not (tmp_path / "r.parquet").exists()


@pytest.mark.parametrize("sig, code, message", [(signal.SIGINT, 130, "pgr: interrupted"), (signal.SIGTERM, 143, "pgr: terminated")])
def test_subprocess_interrupt(tmp_path: Path, sig: int, code: int, message: str) -> None:
    """Ctrl-C (or SIGTERM) during a long brute force (13 contacts, 1.6 million combinations):
    stops within a second with one line, no output, no temporary file, the previous output
    left intact."""
    grasps = write_grasps(tmp_path / "big.parquet", [wide_row("big", nc=13, nq=40)])
    out = tmp_path / "results.parquet"
    out.write_bytes(b"previous results")
    child = subprocess.Popen(
        [*pgr_command(), "evaluate", grasps, "-o", out, "-H", "bf", "--threads", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    # the temporary output appears once the input is validated, right before the search starts
    deadline = time.monotonic() + 120
    while no_leftovers(tmp_path) and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    if child.poll() is not None:
        pytest.fail(f"pgr ended before the signal: {child.communicate()}")
    with open(f"/proc/{child.pid}/status") as f:  # what the child does with signals, shown if it fails
        masks = [line.strip() for line in f if line.startswith(("SigIgn", "SigCgt"))]
    sent = time.monotonic()
    child.send_signal(sig)
    got, err = child.communicate(timeout=60)
    elapsed = time.monotonic() - sent
    assert child.returncode == code, (err, got[-300:], masks, f"{elapsed:.2f} s")
    assert err.strip().splitlines() == [message]
    assert elapsed < 1.0, f"{elapsed:.2f} s from the signal to exit"
    assert out.read_bytes() == b"previous results"
    assert no_leftovers(tmp_path)


def test_interrupt_leaves_no_worker_threads() -> None:
    """A KeyboardInterrupt while ``_core.evaluate`` runs (raised from its progress callback, as
    Python raises it from the signal handler) stops the workers: the call returns at once and
    the process is back to its threads of before."""
    from pgr_cli import _core
    from pgr_cli.schema import row_to_grasp

    grasp = row_to_grasp(wide_row("big", nc=13, nq=40))
    before = len(os.listdir("/proc/self/task"))
    started = time.monotonic()

    def progress(done: int, total: int) -> None:
        if time.monotonic() - started > 0.5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _core.evaluate([grasp], ["bf"], threads=2, progress=progress)
    assert time.monotonic() - started < 1.5
    deadline = time.monotonic() + 2.0
    while len(os.listdir("/proc/self/task")) > before and time.monotonic() < deadline:
        time.sleep(0.05)
    assert len(os.listdir("/proc/self/task")) <= before


# --- an output onto an input of the run: every command that writes refuses it ------------------

REPO = Path(__file__).resolve().parents[1]
PATTERN_FILE = "patterns:\n  - {state1: 2, state2: 2, rest: detached}\n"  # a heuristic file of pgr learn


def _snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (symlinks as their target's bytes): to check nothing changed."""
    return {os.fspath(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize(
    "target, role", [("hands/gripper3.urdf", "the URDF file"), ("hands/gripper3.yaml", "the hand file"), ("link.png", "the URDF file")]
)  # link.png -> hands/gripper3.urdf
def test_hand_show_plot_onto_its_inputs_is_refused(pgr, tmp_path: Path, target: str, role: str) -> None:
    """``hand show --plot`` onto the hand file, the URDF it names or a link to it: one line,
    exit 2, nothing printed or written (the URDF was replaced by a PNG)."""
    shutil.copytree(REPO / "grasps" / "hands", tmp_path / "hands")
    os.symlink("hands/gripper3.urdf", tmp_path / "link.png")
    before = _snapshot(tmp_path)
    code, out, err = pgr("hand", "show", tmp_path / "hands" / "gripper3.yaml", "--plot", tmp_path / target)
    assert_one_error_line(code, err, "option --plot", os.fspath(tmp_path / target), f"is the same file as {role}")
    assert out == "" and _snapshot(tmp_path) == before and no_leftovers(tmp_path / "hands")
    assert (tmp_path / "link.png").is_symlink()


def test_evaluate_output_onto_a_copy_of_a_heuristic_file_is_refused(pgr, tmp_path: Path) -> None:
    """Two copies of a heuristic file (same name and content: one label, run once) are both
    inputs: ``-o`` onto the second is refused, not written over it."""
    first, second = tmp_path / "a" / "mine.yaml", tmp_path / "b" / "mine.yaml"
    for path in (first, second):
        path.parent.mkdir()
        path.write_text(PATTERN_FILE)
    before = _snapshot(tmp_path)
    code, out, err = pgr("evaluate", EXAMPLES, "-H", first, "-H", second, "-o", second)
    assert_one_error_line(code, err, "option -o", os.fspath(second), "is the same file as the heuristic file")
    assert out == "" and _snapshot(tmp_path) == before and no_leftovers(second.parent)


def test_posegrid_plots_onto_the_heuristic_file_of_its_config_is_refused(pgr, tmp_path: Path) -> None:
    """The config's heuristic file is read even when ``-H`` replaces it: a plot of ``--plots``
    onto it is refused."""
    shutil.copytree(REPO / "grasps" / "hands", tmp_path / "hands")
    (tmp_path / "pgr.png").write_text(PATTERN_FILE)
    study = tmp_path / "study.yaml"
    study.write_text(
        "hand: hands/gripper3.yaml\nobject: {type: cube, dims: [50, 50, 50]}\n"
        "grid:\n  x: {start: 0, stop: 0, step: 4}\n  y: {start: 0, stop: 0, step: 4}\n  z: 30\n"
        "grasp_type: power\nvariation: {method: per_side, pos_step_mm: 2, rot_step_deg: 2, kmax: 1, psi: 3}\n"
        "heuristic: pgr.png\n"
    )
    before = _snapshot(tmp_path)
    code, out, err = pgr("posegrid", study, "-o", tmp_path / "grid.parquet", "-H", "h4", "--plots", tmp_path)
    assert_one_error_line(code, err, "option --plots", "pgr.png", "is the same file as the heuristic file")
    assert out == "" and _snapshot(tmp_path) == before and no_leftovers(tmp_path)


def test_learn_refuses_coverage_and_budget_together(pgr, tmp_path: Path) -> None:
    """``--budget`` replaces the coverage target: both given is one line, exit 2, nothing
    written; each alone still runs."""
    results = tmp_path / "bf.parquet"
    code, _, err = pgr("evaluate", EXAMPLES, "-H", "bf", "-o", results)
    assert code == 0, err
    before = _snapshot(tmp_path)
    out, figs = tmp_path / "h.yaml", tmp_path / "figs"
    code, stdout, err = pgr("learn", results, "-o", out, "--budget", "0.5", "--coverage", "0.5", "--plots", figs)
    assert_one_error_line(code, err, "option --coverage", "--budget", "not both")
    assert stdout == "" and _snapshot(tmp_path) == before and no_leftovers(tmp_path)
    for option in ("--budget", "--coverage"):
        code, _, err = pgr("learn", results, "-o", out, option, "0.5", "--folds", "0")
        assert code == 0, err
