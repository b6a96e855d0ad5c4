"""The progress bar of each long command, as a user sees it on a terminal: the real program
under a pseudo-terminal, its screen read back. One bar whose total is the command's work
(combinations of evaluate, grasps scored by grasp --noise, grid cells of posegrid, the
selections of learn), done equal to the total at the end, and for the longer runs a state part
way (the bar advances as the work is done, not all at once at the end)."""

from __future__ import annotations

import os
import pty
import re
import select
import subprocess
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

REPO = Path(__file__).resolve().parents[1]
PGR = [sys.executable, "-m", "pgr_cli"]

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")


def run_on_terminal(*args: object, cwd: Path = REPO) -> tuple[int, list[str]]:
    """Run ``pgr ARGS`` on a pseudo-terminal 160 columns wide; its exit code and the lines of
    its screen (every redraw of the bar is a line; colours and cursor moves removed)."""
    master, slave = pty.openpty()
    env = {**os.environ, "COLUMNS": "160", "LINES": "40", "TERM": "xterm"}
    proc = subprocess.Popen([*PGR, *map(str, args)], stdin=slave, stdout=slave, stderr=slave, cwd=cwd, env=env, close_fds=True)
    os.close(slave)
    out = b""
    while True:
        ready, _, _ = select.select([master], [], [], 0.1)
        if ready:
            try:
                chunk = os.read(master, 1 << 16)
            except OSError:  # the program has closed the terminal
                break
            if not chunk:
                break
            out += chunk
        elif proc.poll() is not None:
            break
    proc.wait(timeout=300)
    os.close(master)
    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", out.decode("utf-8", "replace"))
    return proc.returncode, [line for line in re.split(r"[\r\n]+", text) if line.strip()]


def bar_states(lines: list[str], description: str) -> list[tuple[int, int]]:
    """(done, total) of every drawn state of the bar whose description starts so."""
    states = []
    for line in lines:
        m = re.match(rf"\s*{re.escape(description)}.*?\s(\d+)/(\d+) elapsed \d+:\d\d:\d\d left", line)
        if m:
            states.append((int(m.group(1)), int(m.group(2))))
    return states


def check_bar(states: list[tuple[int, int]], total: int, part_way: bool) -> None:
    assert states, "no progress bar drawn"
    assert states[-1] == (total, total), states[-5:]
    assert all(t == total for _, t in states), "the total is the work from the start"
    assert [d for d, _ in states] == sorted(d for d, _ in states), "done never goes back"
    if part_way:
        assert any(0 < d < total for d, _ in states), states


def test_evaluate_counts_the_combinations(tmp_path: Path, vizzy_table) -> None:
    """Over 11 core calls (2,640 grasps: the 132 Vizzy grasps 20 times, batches of 256), one
    bar whose total is every combination from the start."""
    grasps = tmp_path / "vizzy.parquet"
    pq.write_table(pa.concat_tables([vizzy_table] * 20), grasps)
    code, lines = run_on_terminal("evaluate", grasps, "-H", "bf", "--threads", "1", "-o", tmp_path / "r.parquet")
    assert code == 0, lines[-3:]
    work = sum(pq.read_table(tmp_path / "r.parquet")["n_combinations"].to_pylist())
    check_bar(bar_states(lines, "combinations"), work, part_way=True)
    assert any("combinations, 2640 of 2640 grasps" in line for line in lines)


def test_posegrid_counts_the_cells(tmp_path: Path) -> None:
    code, lines = run_on_terminal("posegrid", REPO / "grasps" / "cube60.yaml", "--threads", "1", "-o", tmp_path / "g.parquet")
    assert code == 0, lines[-3:]
    check_bar(bar_states(lines, "grid cells"), 56, part_way=True)


def test_grasp_with_noise_counts_each_pose_and_its_samples(tmp_path: Path) -> None:
    cfg = tmp_path / "noisy.yaml"
    cfg.write_text(
        (REPO / "grasps" / "example.yaml").read_text().replace("hand: hands/", f"hand: {REPO / 'grasps' / 'hands'}/") + "\nnoise: {samples: 40, seed: 1}\n"
    )
    code, lines = run_on_terminal("grasp", cfg, "-o", tmp_path / "g.parquet", "--noise", "--threads", "1")
    assert code == 0, lines[-3:]
    poses = pq.read_table(tmp_path / "g.parquet").num_rows
    check_bar(bar_states(lines, "grasps scored"), poses * 41, part_way=False)
    check_bar(bar_states(lines, "poses closed on"), poses, part_way=False)


def test_learn_counts_its_selections(tmp_path: Path, vizzy_table) -> None:
    grasps = tmp_path / "vizzy.parquet"
    pq.write_table(vizzy_table, grasps)
    code, _ = run_on_terminal("--no-progress", "evaluate", grasps, "-H", "bf", "--pattern-profile", "-o", tmp_path / "r.parquet")
    assert code == 0
    code, lines = run_on_terminal("learn", tmp_path / "r.parquet", "-o", tmp_path / "h.yaml", "--folds", "4")
    assert code == 0, lines[-3:]
    check_bar(bar_states(lines, "learning"), 5, part_way=False)


def test_no_progress_and_quiet(tmp_path: Path) -> None:
    """``--no-progress`` draws no bar; ``--quiet`` prints nothing but warnings and errors."""
    args = ("posegrid", REPO / "grasps" / "cube60.yaml", "-o", tmp_path / "g.parquet")
    code, lines = run_on_terminal("--no-progress", *args)
    assert code == 0 and not bar_states(lines, "grid cells") and any(line.startswith("best by PGR") for line in lines)
    code, lines = run_on_terminal("--quiet", *args)
    assert code == 0 and lines == [], lines
