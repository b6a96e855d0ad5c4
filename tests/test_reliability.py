"""Runs that are big or fail part-way: streaming with flat memory, a failure inside the core
turns into an error row (the batch goes on, exit code 1), the previous output survives a failed
run, and panics never reach Python as anything but a clean exception."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import HELD, grasp_row, held_grasp_row, no_leftovers, pgr_command, run_pgr, sphere_grasp, wide_row, write_grasps, write_many

PEAK_RSS = (
    "import resource, sys\nfrom pgr_cli.cli import run\ncode = run(sys.argv[1:])\nprint(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\nsys.exit(code)\n"
)


def _peak_kib(grasps: Path, out: Path) -> int:
    env = dict(os.environ, MALLOC_ARENA_MAX="2")  # fewer malloc arenas: less allocator noise in the peak
    proc = subprocess.run(
        [sys.executable, "-c", PEAK_RSS, "evaluate", str(grasps), "-o", str(out), "-H", "h2"], capture_output=True, text=True, timeout=600, env=env
    )
    assert proc.returncode == 0, proc.stderr
    return int(proc.stdout.strip().splitlines()[-1])


def test_ten_thousand_rows_stream_with_flat_memory(tmp_path: Path) -> None:
    """10,000 heavy rows (a 15 x 30 Jacobian and an 8 kB source each: 124 MiB in Arrow, several
    times that as Python objects) need about the peak memory of 1,000 rows: the file is read,
    evaluated and written in batches."""
    row = dict(wide_row("w"), source="x" * 8000)
    small = write_many(tmp_path / "small.parquet", 1_000, row)
    big = write_many(tmp_path / "big.parquet", 10_000, row)
    small_peak = _peak_kib(small, tmp_path / "small_results.parquet")
    big_peak = _peak_kib(big, tmp_path / "big_results.parquet")
    assert pq.read_metadata(tmp_path / "big_results.parquet").num_rows == 10_000
    growth_mib = (big_peak - small_peak) / 1024
    assert growth_mib < 40, f"peak RSS grew by {growth_mib:.1f} MiB from 1,000 to 10,000 rows"


def test_a_failing_grasp_gives_an_error_row_and_exit_1(tmp_path: Path, fault_injection) -> None:
    """A panic inside the core for one grasp (injected through PGR_INJECT_PANIC) becomes an
    `error` value on that grasp's rows; the others are evaluated; exit code 1 and a summary."""
    grasps = write_grasps(tmp_path / "g.parquet", [held_grasp_row(gid, ex) for gid, ex in zip("abc", HELD)])
    out = tmp_path / "r.parquet"
    clean = run_pgr("evaluate", grasps, "-o", out, "-H", "bf", "-H", "h2")
    assert clean.returncode == 0, clean.stderr
    expected = pq.read_table(out)
    assert expected["error"].null_count == expected.num_rows
    assert min(expected["pgr"].to_pylist()) > 1  # grasps that hold: the rows compared below are not ~0
    proc = subprocess.run(
        [*pgr_command(), "evaluate", str(grasps), "-o", str(out), "-H", "bf", "-H", "h2"],
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, PGR_INJECT_PANIC="1"),
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "panicked" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 3, proc.stderr
    assert all(line.startswith("pgr: warning: ") and "row 1 (grasp 'b')" in line for line in lines[:2])
    assert "heuristic bf" in lines[0] and "heuristic h2" in lines[1] and "injected fault" in lines[0]
    assert lines[2].startswith("pgr: error: 2 of 6 (grasp, heuristic) evaluations failed")
    results = pq.read_table(out)
    assert results["grasp_id"].to_pylist() == ["a", "a", "b", "b", "c", "c"]
    errors = results["error"].to_pylist()
    assert [e is not None for e in errors] == [False, False, True, True, False, False]
    pgr = results["pgr"].to_pylist()
    assert all(p != p for p in pgr[2:4]) and results["best_states"].to_pylist()[2:4] == ["", ""]
    keep = [n for n in results.schema.names if n not in ("seconds",)]
    for k in (0, 1, 4, 5):
        assert results.select(keep).slice(k, 1).equals(expected.select(keep).slice(k, 1))
    assert no_leftovers(tmp_path)


def test_api_reports_the_error_column(tmp_path: Path, monkeypatch, fault_injection) -> None:
    import pgr_cli

    monkeypatch.setenv("PGR_INJECT_PANIC", "0")
    res = pgr_cli.evaluate(write_grasps(tmp_path / "g.parquet", [grasp_row("a"), grasp_row("b")]), heuristic="h4")
    assert res["error"].to_pylist()[1] is None
    assert "injected fault" in res["error"].to_pylist()[0]


def test_set_functions_refuse_absurd_sizes_cleanly() -> None:
    """Calls that would exhaust memory or overflow inside the core raise ValueError instead."""
    from pgr_cli import _core

    for call in (
        lambda: _core.count_combinations("bf", 10**12),
        lambda: _core.list_combinations("bf", 10**7),
        lambda: _core.list_combinations("h4", 70_000),
        lambda: _core.list_combinations("bf", 64),
    ):
        with pytest.raises(ValueError):
            call()
    assert _core.count_combinations("bf", 64) == 2**64 - 1  # saturated: over any limit


def test_compare_leaves_error_rows_out(tmp_path: Path, monkeypatch, caplog, fault_injection) -> None:
    """The statistics without the failed grasp are those of the clean run without it (H2 is
    35 % below BF on cube-80-25, equal on the others: the mean error depends on who is left out)."""
    import pyarrow.compute as pc

    import pgr_cli

    grasps = write_grasps(tmp_path / "g.parquet", [held_grasp_row(gid, ex) for gid, ex in zip("abc", HELD)])
    clean = pgr_cli.evaluate(grasps, heuristic=["bf", "h2"])
    without_b = pgr_cli.compare(clean.filter(pc.not_equal(clean["grasp_id"], "b")), baseline="bf")
    monkeypatch.setenv("PGR_INJECT_PANIC", "1")
    with caplog.at_level("WARNING", logger="pgr"):
        table = pgr_cli.compare(pgr_cli.evaluate(grasps, heuristic=["bf", "h2"]), baseline="bf")
    assert "2 result(s) with an error" in caplog.text
    assert table["n_grasps"].to_pylist()[:2] == [2, 2]
    assert table["mean_error_pct"].to_pylist() == without_b["mean_error_pct"].to_pylist()
    assert table["equal_pct"].to_pylist() == without_b["equal_pct"].to_pylist()
    assert table["mean_error_pct"].to_pylist() != pgr_cli.compare(clean, baseline="bf")["mean_error_pct"].to_pylist()


def test_an_internal_error_outside_a_search_is_one_line_exit_1(pgr, tmp_path: Path, monkeypatch) -> None:
    """A core failure that no (grasp, heuristic) pair can absorb (the core raises InternalError)
    ends the CLI with one line and exit code 1, no traceback, no output."""
    from pgr_cli import core

    def broken(*args, **kwargs):
        raise core.InternalError("internal error in pgr's core (please report): boom")

    monkeypatch.setattr(core, "evaluate", broken)  # every call of the core goes through pgr_cli.core
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    out = tmp_path / "r.parquet"
    code, _, err = pgr("evaluate", grasps, "-o", out)
    assert code == 1 and "Traceback" not in err
    assert err.strip().splitlines() == ["pgr: error: internal error in pgr's core (please report): boom"]
    assert not out.exists() and no_leftovers(tmp_path)


def _ill_conditioned(seed: int) -> dict:
    """A 4-contact grasp with Jacobian columns scaled over 18 decades: the maps of some of its
    combinations (whose Gc is well conditioned: they pass the structural check) cannot be
    solved. (Contact stiffnesses over 12 decades used to give failed solves too; those
    combinations are now refused as not numerically determined.)"""
    grasp = sphere_grasp(seed, 4, 0, 2)
    rng = np.random.default_rng(seed)
    nq = grasp["jacobian"].shape[1]
    grasp["jacobian"] = np.ascontiguousarray(grasp["jacobian"] * np.logspace(-12, 6, nq)[rng.permutation(nq)])
    return grasp


def test_failed_solves_are_counted_and_reported(pgr, tmp_path: Path) -> None:
    """A combination whose solve fails is counted in n_failed, warned about, and never the
    maximum: PGR is the best of the combinations that were solved."""
    from pgr_cli import _core

    grasp = _ill_conditioned(14)
    row = {"grasp_id": "ill", **{k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in grasp.items()}}
    out = tmp_path / "r.parquet"
    code, stdout, err = pgr("evaluate", write_grasps(tmp_path / "g.parquet", [row]), "-o", out, "-H", "bf")
    assert code == 0, err
    results = pq.read_table(out).to_pylist()[0]
    assert results["n_failed"] >= 1 and results["error"] is None
    assert "failed" in stdout  # the summary table's column
    assert [line for line in err.splitlines() if "solve failed" in line], err
    values = [_core.combination_quality(grasp, s) for s in _core.list_combinations("bf", 4)]
    solved = [v for v in values if v is not None]
    assert results["n_admissible"] == len(solved) + results["n_failed"]  # failed solves passed the structural check
    assert results["pgr"] == max(solved)


def test_a_huge_jacobian_is_refused_not_an_abort(tmp_path: Path) -> None:
    """A 3 x 200,000 Jacobian (4.8 MB) once made the core allocate 320 GB for the default joint
    stiffness and abort the process; now it is an input error."""
    from helpers import assert_one_error_line

    nq = 200_000
    row = grasp_row("huge", points=[[30.0, 0.0, 0.0]], normals=[[-1.0, 0.0, 0.0]], jacobian=np.ones((3, nq)).tolist(), synergy=np.ones((nq, 1)).tolist())
    grasps = write_grasps(tmp_path / "g.parquet", [row])
    proc = run_pgr("evaluate", grasps, "-o", tmp_path / "r.parquet")
    assert_one_error_line(proc.returncode, proc.stderr, "row 0", "field 'jacobian'", "at most 256")
    assert not (tmp_path / "r.parquet").exists()


def test_results_do_not_depend_on_the_core_calls(tmp_path: Path) -> None:
    """Read in batches of 2 (core calls of 2, 2, 1 grasps; the core builds each grasp's model
    only while it scores it), the results and the progress are those of one call."""
    import pyarrow as pa

    import pgr_cli
    from pgr_cli import api

    grasps = write_grasps(tmp_path / "g.parquet", [held_grasp_row(f"g{i}", ex) for i, ex in enumerate(HELD)])
    whole = pgr_cli.evaluate(grasps, heuristic=["bf", "h1", "h2"])
    assert min(whole["pgr"].to_pylist()[::3]) > 1  # BF: grasps that hold
    calls: list[tuple[int, int]] = []
    batches = list(api.iter_evaluate(grasps, api.Settings(heuristics=["bf", "h1", "h2"]), progress=lambda d, t: calls.append((d, t)), batch_size=2))
    assert [b.num_rows for b in batches] == [6, 6, 3]
    split = pa.Table.from_batches(batches)
    keep = [n for n in split.schema.names if n != "seconds"]
    assert split.select(keep).equals(whole.select(keep))
    done = [d for d, _ in calls]
    assert done == sorted(done) and calls[-1][0] == calls[-1][1] == sum(split["n_combinations"].to_pylist())
