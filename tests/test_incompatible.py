"""Inputs that do not go together are refused, not combined: results of runs with another
frame, objective, friction or force bounds compared or learned from as one; a learning budget
that no pattern fits."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import EXAMPLES, assert_one_error_line, run_ok

# options of the two runs whose rows are put in one results file, and the needles of the refusal
MIXES = [
    (["--compat", "none"], ["--compat", "syngrasp"], ("row 7", "field 'compat'", "frame (--compat)", "'syngrasp'", "'none'")),
    ([], ["--objective", "margin"], ("field 'objective'", "mix objectives")),
    ([], ["--mu", "0.3"], ("row 7", "field 'mu'", "friction (--mu)", "0.3")),
    ([], ["--fmin", "0.5"], ("row 7", "field 'fmin'", "--fmin", "0.5")),
    ([], ["--fmax", "50"], ("row 7", "field 'fmax'", "--fmax", "50")),
]


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    """grasps/example.parquet (7 grasps) evaluated with bf and with h4 under each option set."""
    d = tmp_path_factory.mktemp("mix")
    out: dict[str, Path] = {}
    for opts in {tuple(o) for a, b, _ in MIXES for o in (a, b)}:
        for h in ("bf", "h4"):
            path = d / f"{h}{'_'.join(opts) or '_default'}.parquet"
            run_ok("evaluate", EXAMPLES, "-H", h, *opts, "-o", path)
            out[h + " ".join(opts)] = path
    return out


def _mixed(tmp_path: Path, first: Path, second: Path) -> Path:
    path = tmp_path / "mixed.parquet"
    pq.write_table(pa.concat_tables([pq.read_table(first), pq.read_table(second)], promote_options="default"), path)
    return path


@pytest.mark.parametrize("case", MIXES, ids=[" ".join(b) for _, b, _ in MIXES])
def test_compare_refuses_rows_of_runs_with_other_options(runs, tmp_path: Path, pgr, case) -> None:
    """bf of one run against h4 of another: one line naming the file, the first row of the
    other run and the setting (before, --compat none against syngrasp printed a mean error of
    4.7e12 % and exited 0)."""
    a, b, needles = case
    mixed = _mixed(tmp_path, runs["bf" + " ".join(a)], runs["h4" + " ".join(b)])
    code, out, err = pgr("compare", mixed)
    line = assert_one_error_line(code, err, "mixed.parquet", *needles)
    assert out == "", out
    assert "Traceback" not in err and line


@pytest.mark.parametrize("case", MIXES[2:], ids=[" ".join(b) for _, b, _ in MIXES[2:]])
def test_learn_refuses_bf_rows_of_runs_with_other_options(runs, tmp_path: Path, pgr, case) -> None:
    a, b, needles = case
    mixed = _mixed(tmp_path, runs["bf" + " ".join(a)], runs["bf" + " ".join(b)])
    out = tmp_path / "h.yaml"
    code, _, err = pgr("learn", mixed, "-o", out, "--folds", "0")
    assert_one_error_line(code, err, "mixed.parquet", *needles)
    assert not out.exists()


def test_compare_of_one_run_still_works(runs, tmp_path: Path, pgr) -> None:
    mixed = _mixed(tmp_path, runs["bf"], runs["h4"])
    code, out, err = pgr("compare", mixed)
    assert code == 0 and "h4" in out, err


@pytest.fixture(scope="module")
def profile(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("budget") / "bf.parquet"
    run_ok("evaluate", EXAMPLES, "-H", "bf", "--pattern-profile", "-o", path)
    return path


@pytest.mark.parametrize("budget", ["0.02", "0.001", "1e-9"])
def test_a_budget_below_the_cheapest_pattern_is_refused(profile, tmp_path: Path, pgr, budget: str) -> None:
    """Before: exit 0, "100 % of bf" and a file with ``patterns: []`` that evaluate -H refuses.
    Now one line with the budget that would be needed; and that budget learns a pattern."""
    out = tmp_path / "h.yaml"
    code, stdout, err = pgr("learn", profile, "-o", out, "--budget", budget, "--folds", "0")
    line = assert_one_error_line(code, err, "--budget", "below the cost of the cheapest pattern", "give --budget")
    assert not out.exists() and stdout == ""
    need = line.split("give --budget ")[1].split()[0]
    assert float(need) > float(budget)
    code, stdout, err = pgr("learn", profile, "-o", out, "--budget", need, "--folds", "0")
    assert code == 0, err
    assert "state1" in out.read_text()
    run_ok("evaluate", EXAMPLES, "-H", out, "-o", tmp_path / "r.parquet")
