"""Hostile output and input paths through the real CLI (failure classes 1-4, 12, 13).

Every refused run: exit code 2, one ``pgr: error:`` line, no traceback, and the folder of the
study exactly as before (nothing written, no temporary file or folder left, inputs and a
previous output intact). The refusals come before any computation: a run that would take
minutes (a 13-contact brute force) is refused within seconds.
"""

from __future__ import annotations

import os
import shutil
import signal
import stat
import subprocess
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from conftest import REPO
from helpers import assert_one_error_line, grasp_row, pgr_command, run_pgr, wide_row, write_grasps

import pgr_cli

VIZZY = REPO / "grasps" / "hands" / "vizzy.yaml"
QUICK = 60  # s: a refusal comes at once; the runs below would take minutes


def snapshot(folder: Path) -> dict[str, object]:
    """Every entry under ``folder``: file bytes, symlink targets, folders, other kinds."""
    out: dict[str, object] = {}
    for path in sorted(folder.rglob("*")):
        rel = str(path.relative_to(folder))
        if path.is_symlink():
            out[rel] = ("link", os.readlink(path))
        elif path.is_dir():
            out[rel] = "dir"
        elif path.is_file():
            out[rel] = path.read_bytes()
        else:
            out[rel] = stat.S_IFMT(path.stat().st_mode)
    return out


def refused(study: Path, *args: object, needles: tuple[str, ...] = ()) -> str:
    """Run pgr in ``study``; the run must be refused and leave the folder as it was."""
    before = snapshot(study)
    proc = run_pgr(*args, cwd=study, timeout=QUICK)
    line = assert_one_error_line(proc.returncode, proc.stderr, *needles)
    assert proc.stdout == ""
    assert snapshot(study) == before
    return line


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """A folder with a grasp config, a pose-grid config, their hand file, a grasp file, a
    results file, a previous output, links to the inputs and special files."""
    d = tmp_path_factory.mktemp("study")
    (d / "hands").mkdir()
    shutil.copy(VIZZY, d / "hands" / "vizzy.yaml")
    cube = "hand: hands/vizzy.yaml\nobject: {type: cube, dims: [60, 60, 60]}\n"
    (d / "grasp.yaml").write_text(cube + "poses:\n  - {id: a, center: [71, -5, 30.5]}\n")
    (d / "grid.yaml").write_text(cube + "grid: {x: {start: 71, stop: 74, step: 3}, y: {start: -5, stop: -5, step: 1}, z: 30.5}\nvariation: {kmax: 1}\n")
    write_grasps(d / "g.parquet", [grasp_row("a"), grasp_row("b")])
    write_grasps(d / "big.parquet", [wide_row("big", nc=13, nq=40)])  # brute force: minutes
    pq.write_table(pgr_cli.evaluate(d / "g.parquet", heuristic=["bf", "h2"]), d / "r.parquet")
    (d / "previous.parquet").write_bytes(b"previous output")
    os.symlink("grasp.yaml", d / "grasp-link.yaml")
    os.link(d / "hands" / "vizzy.yaml", d / "hand-hardlink.yaml")
    os.symlink("g.parquet", d / "g-link.parquet")
    os.link(d / "r.parquet", d / "r-hardlink.parquet")
    (d / "figs").mkdir()
    os.symlink("../r.parquet", d / "figs" / "pgr_per_grasp.png")
    (d / "gridfigs").mkdir()
    os.link(d / "grid.yaml", d / "gridfigs" / "pgr.png")
    os.mkfifo(d / "fifo")
    (d / "somedir").mkdir()
    return d


# --- 1. an output that is an input of the run, by identity --------------------------------------


@pytest.mark.parametrize(
    "args, role",
    [
        (("grasp", "grasp.yaml", "-o", "grasp.yaml"), "the config"),
        (("grasp", "grasp.yaml", "-o", "grasp-link.yaml"), "the config"),  # a symlink to it
        (("grasp", "grasp.yaml", "-o", "hands/vizzy.yaml"), "the hand file"),
        (("posegrid", "grid.yaml", "-o", "hand-hardlink.yaml"), "the hand file"),  # a hard link to it
        (("posegrid", "grid.yaml", "-o", "new.parquet", "--plots", "gridfigs"), "the config"),  # gridfigs/pgr.png
        (("evaluate", "g.parquet", "-o", "g-link.parquet"), "the input file"),
        (("compare", "r.parquet", "-o", "r-hardlink.parquet"), "the results file"),
        (("compare", "r.parquet", "--plots", "figs"), "the results file"),  # figs/pgr_per_grasp.png
        (("compare", "r.parquet", "-o", "cfigs/time_per_grasp.png", "--plots", "cfigs"), "the -o output"),
    ],
)
def test_an_output_that_is_an_input_is_refused(study: Path, args: tuple[str, ...], role: str) -> None:
    refused(study, *args, needles=("same file as", role))


def test_import_syngrasp_refuses_to_overwrite_a_mat_file(tmp_path: Path, data_file) -> None:
    (tmp_path / "mats").mkdir()
    shutil.copy(data_file("grasps/4cp01.mat"), tmp_path / "mats" / "4cp01.mat")
    os.symlink("mats/4cp01.mat", tmp_path / "link.mat")
    for args in (("mats/4cp01.mat", "-o", "mats/4cp01.mat"), ("mats", "-o", "link.mat"), ("link.mat", "-o", "mats/4cp01.mat")):
        refused(tmp_path, "import-syngrasp", *args, needles=("same file as the input file",))


# --- 2, 13. outputs that are not regular files or cannot be written, before any computation -----

NAME_MAX = 255


@pytest.mark.parametrize(
    "args, needles",
    [
        (("grasp", "grasp.yaml", "-o", "/dev/null"), ("-o", "/dev/null", "character device")),
        (("evaluate", "big.parquet", "-H", "bf", "--threads", "1", "-o", "/dev/null"), ("character device",)),
        (("compare", "r.parquet", "-o", "/dev/null"), ("character device",)),
        (("posegrid", "grid.yaml", "-o", "fifo"), ("fifo", "FIFO")),
        (("evaluate", "big.parquet", "-H", "bf", "--threads", "1", "-o", "somedir"), ("somedir", "is a directory")),
        (("grasp", "grasp.yaml", "-o", "grasp.yaml/out.parquet"), ("grasp.yaml is not a directory",)),
        (("evaluate", "big.parquet", "-H", "bf", "--threads", "1", "-o", "new/" + "n" * (NAME_MAX - 9) + ".parquet"), ("temporary file", "255")),
        (("grasp", "grasp.yaml", "-o", "/proc/pgr-out.parquet"), ("cannot write in /proc",)),  # even as root
        (("grasp", "grasp.yaml", "-o", "o" * 300 + ".parquet"), ("the name is 308 bytes",)),
        (("grasp", "grasp.yaml", "-o", "d" * 300 + "/g.parquet"), ("a folder name of 300 bytes",)),
        (("compare", "r.parquet", "--plots", "g.parquet"), ("--plots", "g.parquet", "not a folder")),
        (("compare", "r.parquet", "--plots", "/dev/null"), ("--plots", "character device")),
        # the GRID file is not written either: the plot folder is checked before the grid is computed
        (("posegrid", "grid.yaml", "-o", "out.parquet", "--plots", "grasp.yaml"), ("--plots", "not a folder")),
        (("posegrid", "grid.yaml", "-o", "out.parquet", "--plots", "somedir/x/" + "p" * (NAME_MAX + 1)), ("--plots", "folder name")),
    ],
)
def test_an_output_that_cannot_be_written_is_refused_first(study: Path, args: tuple[str, ...], needles: tuple[str, ...]) -> None:
    started = time.monotonic()
    refused(study, *args, needles=needles)
    assert time.monotonic() - started < QUICK / 2
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def _lock(folder: Path, locked: bool) -> None:
    """Make ``folder`` unwritable (or writable again): mode 555, and for root, who writes through
    modes, the immutable attribute (``chattr +i``, ext4 and most Linux file systems)."""
    if os.geteuid() == 0:
        subprocess.run(["chattr", "+i" if locked else "-i", str(folder)], check=True)
    else:
        folder.chmod(0o555 if locked else 0o755)


def test_a_read_only_folder_is_refused_first(study: Path, tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    _lock(locked, True)
    try:
        for args in (("grasp", "grasp.yaml", "-o", locked / "g.parquet"), ("evaluate", "big.parquet", "-H", "bf", "-o", locked / "sub" / "r.parquet")):
            refused(study, *args, needles=("cannot write in",))
        assert not list(locked.iterdir())
    finally:
        _lock(locked, False)


# --- 3. inputs that are not regular files never block ---------------------------------------------


def test_a_non_regular_input_is_refused_without_blocking(study: Path, tmp_path: Path) -> None:
    (tmp_path / "fifo-hand.yaml").write_text(
        f"hand: {study / 'fifo'}\nobject: {{type: cube, dims: [60, 60, 60]}}\nposes:\n  - {{id: a, center: [71, -5, 30.5]}}\n"
    )
    cases = [
        (("grasp", "fifo", "-o", "out.parquet"), ("fifo", "FIFO", "not a regular file")),
        (("grasp", tmp_path / "fifo-hand.yaml", "-o", "out.parquet"), ("key 'hand'", "FIFO")),
        (("posegrid", "/dev/zero", "-o", "out.parquet"), ("/dev/zero", "character device")),
        (("posegrid", "somedir", "-o", "out.parquet"), ("somedir", "directory")),
        (("evaluate", "fifo", "-o", "out.parquet"), ("fifo", "FIFO")),
        (("compare", "fifo"), ("fifo", "FIFO")),
        (("import-syngrasp", "fifo", "-o", "out.parquet"), ("fifo", "FIFO")),
        (("evaluate", "i" * 300, "-o", "out.parquet"), ("cannot read", "too long")),
    ]
    for args, needles in cases:
        refused(study, *args, needles=needles)


# --- 4. a failed run removes the folders it created for its outputs --------------------------------


def test_a_failed_run_leaves_no_new_folders(study: Path) -> None:
    write_grasps(study / "bad.parquet", [grasp_row("ok"), grasp_row("bad", mu=0.0)])
    (study / "far.yaml").write_text((study / "grasp.yaml").read_text().replace("[71, -5, 30.5]", "[500, 0, 0]"))
    try:
        cases = [
            (("evaluate", "bad.parquet", "-o", "new1/a/r.parquet"), ("row 1", "field 'mu'")),  # the writer was open
            (("grasp", "far.yaml", "-o", "new2/a/g.parquet"), ("without touching",)),
            (("compare", "r.parquet", "--baseline", "h9", "-o", "new3/t.parquet", "--plots", "new4/figs"), ("h9",)),
        ]
        for args, needles in cases:
            refused(study, *args, needles=needles)
    finally:
        (study / "bad.parquet").unlink()
        (study / "far.yaml").unlink()


def test_an_interrupted_run_leaves_no_new_folders(study: Path) -> None:
    before = snapshot(study)
    child = subprocess.Popen(
        [*pgr_command(), "evaluate", "big.parquet", "-H", "bf", "--threads", "1", "-o", "new5/a/r.parquet"],
        cwd=study,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + QUICK
    while not (study / "new5" / "a").exists() and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)  # the folders appear with the temporary results file
    time.sleep(0.5)
    assert child.poll() is None, child.communicate()
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=QUICK)
    assert child.returncode == 130 and err.strip().splitlines() == ["pgr: interrupted"], err
    assert snapshot(study) == before


# --- 12. a Parquet file with two columns of the same name ------------------------------------------


def test_a_duplicated_column_name_is_one_line(study: Path, tmp_path: Path) -> None:
    grasps, results = pq.read_table(study / "g.parquet"), pq.read_table(study / "r.parquet")
    cases = [
        ("evaluate", grasps, "points"),
        ("evaluate", grasps, "grasp_id"),
        ("evaluate", grasps, "mu"),
        ("compare", results, "pgr"),
        ("compare", results, "heuristic"),
    ]
    for command, table, column in cases:
        extra = table[column] if column in table.column_names else pa.array([1.0] * table.num_rows)
        name = f"{command}-{column}.parquet"
        pq.write_table(pa.Table.from_arrays([*table.columns, extra], names=[*table.column_names, column]), tmp_path / name)
        refused(tmp_path, command, name, "-o", "out.parquet", needles=(name, f"field '{column}'", "two columns"))


def test_a_full_disk_while_writing_is_one_line(pgr, tmp_path: Path, monkeypatch) -> None:
    """An OSError raised by pyarrow while the output is written (ENOSPC, EDQUOT) is one line,
    exit 2, no temporary file left, a previous output intact."""
    import errno

    import pyarrow.parquet as pq
    from helpers import held_grasp_row, write_grasps

    grasps = write_grasps(tmp_path / "g.parquet", [held_grasp_row("a"), held_grasp_row("b", "cube-71-5")])
    out = tmp_path / "r.parquet"
    out.write_bytes(b"previous")

    def full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    for method in ("write_batch", "write_table"):
        monkeypatch.setattr(pq.ParquetWriter, method, full)
    code, _, err = pgr("evaluate", grasps, "-o", out, "-H", "bf")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "No space left on device" in lines[0] and str(out) in lines[0], err
    assert out.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.parquet", "r.parquet"]
