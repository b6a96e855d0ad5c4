"""Signals and pipes (failure class 14): Ctrl-C or SIGTERM at any moment of the start-up (the
imports take a few tenths of a second) gives the one line and 130 / 143 within a second; a
reader that goes away (``pgr compare ... | head -1``) ends the report quietly with the files
written; off a terminal the tables are printed whole, not cut to 80 columns."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from helpers import grasp_row, no_leftovers, pgr_command, run_pgr, wide_row, write_grasps

import pgr_cli


def _handles_sigterm(pid: int) -> bool:
    """The process has installed its SIGTERM handler (the first thing ``pgr`` does)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            caught = next(line for line in f if line.startswith("SigCgt:"))
    except (FileNotFoundError, StopIteration):
        return False
    return bool(int(caught.split()[1], 16) >> (signal.SIGTERM - 1) & 1)


@pytest.fixture(scope="module")
def big(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("signals")
    return write_grasps(folder / "big.parquet", [wide_row("big", nc=13, nq=40)])  # minutes of brute force


@pytest.mark.parametrize("sig, code, line", [(signal.SIGINT, 130, "pgr: interrupted"), (signal.SIGTERM, 143, "pgr: terminated")])
@pytest.mark.parametrize("delay", [0.0, 0.02, 0.05, 0.1, 0.2, 0.35])
def test_a_signal_during_start_up_is_one_line(big: Path, tmp_path: Path, sig: int, code: int, line: str, delay: float) -> None:
    """From the moment ``pgr`` can catch signals (its handlers are installed before numpy,
    pyarrow and typer are imported), through the imports and the argument parsing into the
    run: the one line, the exit code, within a second, the previous output intact."""
    out = tmp_path / "results.parquet"
    out.write_bytes(b"previous results")
    child = subprocess.Popen(
        [*pgr_command(), "evaluate", big, "-o", out, "-H", "bf", "--threads", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 30
    while not _handles_sigterm(child.pid) and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.001)
    time.sleep(delay)
    assert child.poll() is None, child.communicate()
    sent = time.monotonic()
    child.send_signal(sig)
    _, err = child.communicate(timeout=30)
    assert child.returncode == code, err
    assert err.strip().splitlines() == [line]
    assert time.monotonic() - sent < 1.0
    assert out.read_bytes() == b"previous results"
    assert no_leftovers(tmp_path)


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("pipe")
    grasps = write_grasps(folder / "g.parquet", [grasp_row(f"grasp-with-a-long-name-{k}") for k in range(3)])
    table = pgr_cli.evaluate(grasps, heuristic=["bf", "h1", "h2", "h3", "h4"])
    pq.write_table(table, folder / "r.parquet")
    return folder / "r.parquet"


@pytest.mark.parametrize("command", ["compare", "evaluate"])
def test_a_closed_pipe_ends_the_report_quietly(results: Path, tmp_path: Path, command: str) -> None:
    """``pgr compare r.parquet -o t.parquet | head -0``: exit 0, nothing on stderr, the file written."""
    args = [results, "-o", tmp_path / "t.parquet"] if command == "compare" else [results.with_name("g.parquet"), "-o", tmp_path / "t.parquet", "-H", "bf"]
    read, write = os.pipe()
    os.close(read)  # the reader is gone before pgr writes a byte
    try:
        proc = subprocess.run([*pgr_command(), command, *map(str, args)], stdout=write, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert pq.read_metadata(tmp_path / "t.parquet").num_rows > 0


def test_tables_are_printed_whole_off_a_terminal(results: Path) -> None:
    """Redirected to a file, rich would cut the tables to 80 columns ("gra…", "0.0…")."""
    for args in (
        ("compare", results),
        ("evaluate", results.with_name("g.parquet"), "-o", results.with_name("x.parquet"), "-H", "bf", "-H", "h1", "-H", "h2", "-H", "h3", "-H", "h4"),
    ):
        proc = run_pgr(*args, timeout=120)
        assert proc.returncode == 0, proc.stderr
        assert "…" not in proc.stdout, proc.stdout
        if args[0] == "evaluate":  # five heuristics do not fit in 80 columns
            assert max(map(len, proc.stdout.splitlines())) > 80
    assert "grasp-with-a-long-name-" in run_pgr("compare", results).stdout


def test_a_stop_that_cpython_dropped_is_raised_again() -> None:
    """CPython drops the exception of a signal handler that runs inside compile() (a module
    imported without its .pyc, e.g. under PYTHONDONTWRITEBYTECODE): the run would go on
    after Ctrl-C. The long calls' progress reports raise it again (errors.raise_lost_stop)."""
    from pgr_cli import errors

    previous = errors.catch_stop_signals()
    try:
        errors.raise_lost_stop()  # nothing raised yet: nothing to raise again
        try:
            errors._raise_stopped(signal.SIGTERM, None)
        except errors.Stopped:
            pass  # dropped, as compile() drops it
        with pytest.raises(errors.Stopped) as e:
            errors.raise_lost_stop()
        assert e.value.exit_code == 143
        errors.restore_signals(errors.catch_stop_signals())  # installing the handlers again keeps it
        with pytest.raises(errors.Stopped):
            errors.raise_lost_stop()
        assert errors.report_stop(e.value) == 143  # reported: the next run starts clean
        errors.raise_lost_stop()
    finally:
        errors.restore_signals(previous)


def _drop_a_stop(signum: int) -> None:
    """What CPython does to a handler's exception inside compile() or a weakref callback."""
    from pgr_cli import errors

    try:
        errors._raise_stopped(signum, None)
    except errors.Stopped:
        pass


def test_a_stop_dropped_during_start_up_ends_the_run(capsys: pytest.CaptureFixture[str]) -> None:
    """SIGTERM while ``pgr`` imports its modules, its exception dropped (``Exception ignored in
    _get_module_lock.<locals>.cb``): the run does not go on to exit 0, it reports the stop."""
    from pgr_cli import cli, errors

    previous = errors.catch_stop_signals()  # as pgr_cli.__main__ does before the imports
    try:
        _drop_a_stop(signal.SIGTERM)
        assert cli.run(["--help"]) == 143
        assert capsys.readouterr().err.strip().splitlines() == ["pgr: terminated"]
        assert cli.run(["--help"]) == 0  # reported: the next run starts clean
    finally:
        errors.restore_signals(previous)
        errors._raised.clear()


def test_a_stop_dropped_in_a_callback_prints_no_traceback() -> None:
    """A Stopped raised inside a weakref callback (where CPython dropped the SIGTERM of a run
    during its start-up imports) is not printed as ``Exception ignored in ...``; any other
    unraisable error still is; the stop is reported as the one line."""
    script = (
        "import sys, weakref\n"
        "from pgr_cli import errors\n"
        "errors.catch_stop_signals()\n"
        "class T: pass\n"
        "for cause in (lambda: errors._raise_stopped(15, None), lambda: 1 / 0):\n"
        "    t = T(); r = weakref.ref(t, lambda _, c=cause: c()); del t\n"
        "try:\n"
        "    errors.raise_lost_stop()\n"
        "except errors.Stopped as e:\n"
        "    sys.exit(errors.report_stop(e))\n"
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 143, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[-1] == "pgr: terminated" and "Stopped" not in proc.stderr
    assert any("ZeroDivisionError" in line for line in lines)  # other errors are not hidden


def test_a_dropped_stop_keeps_the_previous_output(tmp_path: Path) -> None:
    """A stop dropped after the last progress report: the new output does not replace the old."""
    from pgr_cli import errors
    from pgr_cli.io import atomic_output

    out = tmp_path / "sub" / "results.txt"
    previous = errors.catch_stop_signals()
    try:
        with pytest.raises(errors.Stopped):
            with atomic_output(out) as tmp:
                Path(tmp).write_text("new results")
                _drop_a_stop(signal.SIGINT)
        assert not (tmp_path / "sub").exists()  # nor the folder made for it, nor a temporary file
        out.parent.mkdir()
        out.write_text("previous results")
        with pytest.raises(errors.Stopped):  # still pending: not reported yet
            with atomic_output(out) as tmp:
                Path(tmp).write_text("new results")
        assert out.read_text() == "previous results"
        assert os.listdir(out.parent) == ["results.txt"]
    finally:
        errors.restore_signals(previous)
        errors._raised.clear()
