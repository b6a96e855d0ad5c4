"""Reliability: the failure classes decided in the core: norms of huge user data
(class 5), ``--kg`` above a grasp's contacts (7), hands beyond the model limit (11), thread
counts (17), and every long path stopping within a second of a signal (18). All through the
real CLI: the exit code, the one line, no traceback, nothing written."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from helpers import assert_one_error_line, held_grasp_row, no_leftovers, pgr_command, run_pgr, write_grasps

from pgr_cli import vocabulary

REPO = Path(__file__).resolve().parents[1]
VIZZY = REPO / "grasps" / "hands" / "vizzy.yaml"


def _held(tmp_path: Path, name: str = "g.parquet", **overrides) -> Path:
    return write_grasps(tmp_path / name, [held_grasp_row("held", **overrides)])


# --- class 5: huge but finite values ---------------------------------------------------------


@pytest.mark.parametrize("scale", [1e50, 0.75, 7.5])
def test_long_normals_are_renormalised_exactly_with_a_short_warning(tmp_path: Path, scale: float) -> None:
    """A normal of length 1e50 (or 0.75, 7.5) is renormalised: the PGR is the unit normals'
    one, and the warning prints the length in 4 digits."""
    row = held_grasp_row("held")
    base = run_pgr("evaluate", _held(tmp_path), "-o", tmp_path / "a.parquet", "-H", "bf")
    assert base.returncode == 0, base.stderr
    scaled = write_grasps(tmp_path / "s.parquet", [held_grasp_row("held", normals=(np.asarray(row["normals"]) * scale).tolist())])
    proc = run_pgr("evaluate", scaled, "-o", tmp_path / "b.parquet", "-H", "bf")
    assert proc.returncode == 0, proc.stderr
    a, b = (pq.read_table(tmp_path / f)["pgr"][0].as_py() for f in ("a.parquet", "b.parquet"))
    assert b == pytest.approx(a, rel=1e-12)
    warnings = [line for line in proc.stderr.splitlines() if "renormalised" in line]
    assert warnings and all(len(w) < 200 for w in warnings), proc.stderr
    assert {1e50: "1.000e50", 0.75: "length 0.75 ", 7.5: "length 7.5 "}[scale] in warnings[0], warnings[0]


@pytest.mark.parametrize("field, value", [("normals", 1e155), ("points", 1e200), ("jacobian", 1e120), ("wrench", 1e300)])
def test_magnitudes_that_would_overflow_are_refused(tmp_path: Path, field: str, value: float) -> None:
    """Entries above 1e100 (mm, N) would overflow when squared in the maps: one line naming the
    field, exit 2, nothing written."""
    row = held_grasp_row("held")
    data = np.asarray(row[field] if row.get(field) is not None else np.zeros(6), dtype=float)
    data.flat[0] = value
    if field == "normals":
        data = np.asarray(row["normals"]) * value
    grasps = write_grasps(tmp_path / "g.parquet", [held_grasp_row("held", **{field: data.tolist()})])
    out = tmp_path / "r.parquet"
    proc = run_pgr("evaluate", grasps, "-o", out)
    assert_one_error_line(proc.returncode, proc.stderr, f"field '{field}'", "not supported")
    assert not out.exists()


# --- class 7: --kg above the contact count ---------------------------------------------------


@pytest.mark.parametrize("heuristic, kg", [("h2", 7), ("h3", 7), ("h2", 100)])
def test_kg_above_the_contacts_is_refused(tmp_path: Path, heuristic: str, kg: int) -> None:
    grasps = _held(tmp_path)  # 6 contacts
    out = tmp_path / "r.parquet"
    proc = run_pgr("evaluate", grasps, "-o", out, "-H", heuristic, "--kg", kg)
    assert_one_error_line(proc.returncode, proc.stderr, "row 0", "field 'kg'", f"kg = {kg}", "has 6")
    assert not out.exists()


def test_kg_equal_to_the_contacts_runs(tmp_path: Path) -> None:
    proc = run_pgr("evaluate", _held(tmp_path), "-o", tmp_path / "r.parquet", "-H", "h2", "--kg", 6)
    assert proc.returncode == 0, proc.stderr
    assert pq.read_table(tmp_path / "r.parquet")["n_combinations"][0].as_py() == 1


# --- class 11: hands beyond the model limit --------------------------------------------------


def _long_finger_hand(tmp_path: Path, joints: int) -> Path:
    hand = {
        "name": "long",
        "motors": ["m"],
        "closing": {"start": [0.0], "max_rounds": 3},
        "fingers": [
            {"name": "f", "base": np.eye(4).tolist(), "joints": [{"dh": [0.0, 0.5, 0.0, 0.0], "motor": "m", "linear": [0.001, 0.0]} for _ in range(joints)]}
        ],
    }
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(hand))
    return path


@pytest.mark.parametrize("joints", [300, 1000])
def test_a_hand_beyond_the_joint_limit_is_one_line(tmp_path: Path, joints: int) -> None:
    """More joints than a grasp model supports: the hand file named, the limit said."""
    hand = _long_finger_hand(tmp_path, joints)
    cfg = tmp_path / "g.yaml"
    cfg.write_text(f"hand: {hand.name}\nobject: {{type: sphere, radius: 40}}\nposes:\n  - {{id: p, center: [{joints * 0.5 - 20}, 0, 0]}}\n")
    out = tmp_path / "g.parquet"
    proc = run_pgr("grasp", cfg, "-o", out)
    err = assert_one_error_line(proc.returncode, proc.stderr, "long.yaml", "at most 256")
    assert "KeyError" not in err
    assert not out.exists()


# --- class 17: thread counts -----------------------------------------------------------------


@pytest.mark.parametrize("threads", [vocabulary.MAX_THREADS + 1, 10_000, 65_536])
def test_thread_counts_beyond_the_cap_are_refused(tmp_path: Path, threads: int) -> None:
    out = tmp_path / "r.parquet"
    proc = run_pgr("evaluate", _held(tmp_path), "-o", out, "--threads", threads)
    assert_one_error_line(proc.returncode, proc.stderr, "--threads", str(vocabulary.MAX_THREADS))
    grid = tmp_path / "grid.parquet"
    proc = run_pgr("posegrid", REPO / "grasps" / "cube60.yaml", "-o", grid, "--threads", threads)
    assert_one_error_line(proc.returncode, proc.stderr, "--threads")
    assert not out.exists() and not grid.exists()


def test_the_cap_is_eight_per_core() -> None:
    """The cap is 8 threads per core of the cores this process may use (the core counts them
    with Rust's available_parallelism: the CPUs of the affinity mask, or their count)."""
    import os

    cores = {os.cpu_count() or 1, len(os.sched_getaffinity(0))}
    assert vocabulary.MAX_THREADS_PER_CORE == 8
    assert vocabulary.MAX_THREADS in {8 * c for c in cores}, (vocabulary.MAX_THREADS, cores)


# --- class 18: every long path stops within a second ------------------------------------------


def _slow_grasp_config(tmp_path: Path) -> Path:
    """A closing that takes minutes: a tiny step that never touches, many rounds, many poses."""
    hand = yaml.safe_load(VIZZY.read_text())
    hand["closing"].update({"step": 1e-6, "stop_step": 1e-9, "restart_step": 1e-6, "max_rounds": 1_000_000})
    (tmp_path / "slow.yaml").write_text(yaml.safe_dump(hand))
    poses = "".join(f"  - {{id: p{k}, center: [500, {k}, 30]}}\n" for k in range(8))
    cfg = tmp_path / "slow_grasp.yaml"
    cfg.write_text(f"hand: slow.yaml\nobject: {{type: cube, dims: [60, 60, 60]}}\nposes:\n{poses}")
    return cfg


def _big_grid_config(tmp_path: Path) -> Path:
    text = (REPO / "grasps" / "cube60.yaml").read_text().replace("hands/vizzy.yaml", str(VIZZY))
    cfg = yaml.safe_load(text)
    cfg["grid"]["x"] = {"start": 60, "stop": 90, "step": 1}
    cfg["grid"]["y"] = {"start": -30, "stop": 10, "step": 1}
    path = tmp_path / "big_grid.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("command", ["grasp", "posegrid"])
def test_long_runs_stop_within_a_second(tmp_path: Path, command: str, sig: int, code: int) -> None:
    cfg = _slow_grasp_config(tmp_path) if command == "grasp" else _big_grid_config(tmp_path)
    out = tmp_path / "out.parquet"
    out.write_bytes(b"previous")
    child = subprocess.Popen([*pgr_command(), command, str(cfg), "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(2.5)  # well into the run
    assert child.poll() is None, child.communicate()
    sent = time.monotonic()
    child.send_signal(sig)
    _, err = child.communicate(timeout=30)
    stopped = time.monotonic() - sent
    assert child.returncode == code, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert stopped < 1.0, f"stopped after {stopped:.2f} s"  # the documented bound of the signal contract
    assert out.read_bytes() == b"previous"
    assert no_leftovers(tmp_path)


def test_no_pose_is_scored_after_a_cancel() -> None:
    """A cancelled grid returns no cells and stops scoring: the call waits for its workers, and
    the 1,200 cells (kmax 10, bf) take minutes, so a core that kept scoring after the cancel
    would not return within the bound; the callback's ``done`` (cells scored) had not reached
    the grid's end. (``rust/tests/posevar.rs`` reads the same counter after the cancel: it stops
    growing.)"""
    from pgr_cli import _core
    from pgr_cli.config import load_hand

    hand = load_hand(VIZZY)
    calls = []

    def progress(done: int, total: int) -> None:
        calls.append(done)
        if len(calls) == 2:
            raise KeyboardInterrupt

    centers = np.array([(x, y, 30.5) for x in range(60, 90) for y in range(-30, 10)], dtype=float)
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        _core.posegrid(hand.core(), {"type": "cube", "dims": [60, 60, 60]}, centers, hand.closing_core(), {"kmax": 10}, "bf", compat=True, progress=progress)
    assert time.monotonic() - started < 1.5
    assert len(calls) == 2 and calls == sorted(calls) and calls[-1] < len(centers), calls
