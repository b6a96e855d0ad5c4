"""A heuristic file is bounded by what it holds, not by its bytes: over MAX_PATTERNS patterns
(in any YAML style, or repeated by aliases) it is refused before it is parsed or anything is
evaluated, and a pattern given twice is refused at its line."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from helpers import assert_one_error_line, grasp_row, write_grasps

from pgr_cli.limits import MAX_PATTERNS

BLOCK = "  - {state1: 1, state2: 1, rest: detached}\n"


def _many(n: int, style: str) -> str:
    if style == "flow":
        return "patterns:\n" + "".join(f"  - {{state1: {i % 40}, state2: {i // 40}, rest: detached}}\n" for i in range(n))
    if style == "block":
        return "patterns:\n" + "".join(f"  - state1: {i % 40}\n    state2: {i // 40}\n    rest: detached\n" for i in range(n))
    if style == "quoted":
        return "patterns: [" + ", ".join(f'{{"state1": {i % 40}, "state2": {i // 40}, "state3": 1}}' for i in range(n)) + "]\n"
    raise ValueError(style)


@pytest.mark.parametrize("style, n", [("flow", 100_000), ("block", MAX_PATTERNS + 1), ("quoted", 20_000)])
def test_too_many_patterns_are_refused_before_the_file_is_parsed(tmp_path: Path, pgr, style: str, n: int) -> None:
    """100,000 repeated patterns (4 MB) took 28 s and 646 MB before a grasp was evaluated."""
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    heuristic = tmp_path / "many.yaml"
    heuristic.write_text(_many(n, style))
    out = tmp_path / "r.parquet"
    started = time.perf_counter()
    code, _, err = pgr("evaluate", grasps, "-H", heuristic, "-o", out)
    assert time.perf_counter() - started < 5.0
    assert_one_error_line(code, err, "many.yaml", "field 'patterns'", f"{n:,} patterns", f"at most {MAX_PATTERNS:,}")
    assert not out.exists()


def test_patterns_repeated_by_aliases_are_counted(tmp_path: Path, pgr) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    heuristic = tmp_path / "alias.yaml"
    heuristic.write_text("p: &p {state1: 1, state2: 1, rest: detached}\npatterns: [" + ", ".join(["*p"] * 5000) + "]\n")
    code, _, err = pgr("evaluate", grasps, "-H", heuristic, "-o", tmp_path / "r.parquet")
    # the file's own key 'p' is refused first, or the count: either way one line, no evaluation
    assert_one_error_line(code, err, "alias.yaml")
    heuristic.write_text("patterns: [&p {state1: 1, state2: 1, rest: detached}, " + ", ".join(["*p"] * 5000) + "]\n")
    code, _, err = pgr("evaluate", grasps, "-H", heuristic, "-o", tmp_path / "r.parquet")
    assert_one_error_line(code, err, "alias.yaml", "field 'patterns'", "5,001 patterns")


def test_the_cap_itself_is_accepted(tmp_path: Path, pgr) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])  # 3 contacts
    heuristic = tmp_path / "cap.yaml"
    distinct = [f"  - {{state1: {i % 10}, state2: {i // 10}, state3: {i % 7}}}\n" for i in range(MAX_PATTERNS - 1)]
    heuristic.write_text("patterns:\n" + BLOCK + "".join(distinct))
    code, _, err = pgr("evaluate", grasps, "-H", heuristic, "-o", tmp_path / "r.parquet")
    assert code == 0, err


@pytest.mark.parametrize(
    "patterns, line, k, first",
    [
        (BLOCK * 2, 3, 1, 1),
        (BLOCK + "  - {state1: 2, state2: 0, rest: detached}\n" + BLOCK, 4, 2, 1),
        ("  - {state1: 1, state2: 1, state3: 1}\n  - {state1: 1, state2: 1, rest: detached}\n  - {state1: 1, state2: 1, state3: 1}\n", 4, 2, 1),
        ("  - {state1: 0, state2: 3, rest: detached}\n" + BLOCK + "  - state1: 1\n    state2: 1\n    rest: detached\n", 4, 2, 2),
    ],
)
def test_a_pattern_given_twice_is_refused(tmp_path: Path, pgr, patterns: str, line: int, k: int, first: int) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    heuristic = tmp_path / "twice.yaml"
    heuristic.write_text("patterns:\n" + patterns)
    code, _, err = pgr("evaluate", grasps, "-H", heuristic, "-o", tmp_path / "r.parquet")
    assert_one_error_line(code, err, "twice.yaml", f"line {line}", f"'patterns.{k}'", "given twice", f"first as pattern {first}")


def test_a_limit_names_the_learned_heuristic_that_exceeds_it(tmp_path: Path, pgr) -> None:
    """Two heuristic files in one run: the enumeration over --max-combinations is named by the
    file whose set it is (the core gives its position), also when --budget makes the count match
    neither file's whole set (the first file used to be named then)."""
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])  # 3 contacts
    small, large = tmp_path / "small.yaml", tmp_path / "large.yaml"
    small.write_text("patterns:\n  - {state1: 3, state2: 0, rest: detached}\n")  # 1 combination at 3 contacts
    large.write_text("patterns:\n  - {state1: 1, state2: 1, rest: detached}\n")  # 6
    out = tmp_path / "r.parquet"
    for order in ((small, large), (large, small)):
        code, _, err = pgr("evaluate", grasps, "-H", order[0], "-H", order[1], "--budget", "4", "--max-combinations", "3", "-o", out)
        line = assert_one_error_line(code, err, "learned:large@", "needs 4 combinations", "--max-combinations 3")
        assert "learned:small@" not in line
        assert not out.exists()
