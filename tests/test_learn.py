"""`pgr learn` (issue 11): the seed's data-driven heuristic as a method, on the 132 Vizzy grasps,
and its bad input through the real CLI."""

from __future__ import annotations

import hashlib
from collections import Counter
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
import yaml
from helpers import assert_one_error_line, grasp_row, held_grasp_row, run_ok, run_pgr, write_grasps

from pgr_cli.compare import compare, equal_pgr
from pgr_cli.heuristicfile import load_heuristic

H4_PATTERNS = {(2, 2), (2, 3)}  # the seed's H4: 2 sticking, 2 or 3 sliding, the rest detached


@pytest.fixture(scope="module")
def vizzy(tmp_path_factory, data_dir: Path) -> dict[str, Path]:
    """The 132 Vizzy grasps, their bf + h4 results (--compat syngrasp), and heuristics learned
    from them at 90 % and 95 % coverage."""
    d = tmp_path_factory.mktemp("learn")
    grasps = d / "vizzy.parquet"
    run_ok("import-syngrasp", data_dir / "grasps", "-o", grasps)
    results = d / "bf.parquet"
    run_ok("evaluate", grasps, "-H", "bf", "-H", "h4", "--compat", "syngrasp", "-o", results)
    out = {"grasps": grasps, "results": results}
    for cov in ("0.90", "0.95"):
        out[cov] = d / f"vizzy{cov[2:]}.yaml"
        run_ok("learn", results, "-o", out[cov], "--coverage", cov)
    return out


def _patterns(path: Path) -> list[tuple[int, int]]:
    doc = yaml.safe_load(path.read_text())
    assert all(p["rest"] == "detached" for p in doc["patterns"])
    return [(p["state1"], p["state2"]) for p in doc["patterns"]]


def _bf_optima(results: Path) -> list[str]:
    t = pq.read_table(results)
    return t.filter(pc.equal(t["heuristic"], "bf"))["best_states"].to_pylist()


def test_the_seeds_derivation_at_90_percent_contains_h4s_patterns(vizzy) -> None:
    doc = yaml.safe_load(vizzy["0.90"].read_text())
    assert H4_PATTERNS <= set(_patterns(vizzy["0.90"]))
    # the frequencies and coverage are those of the BF optima, counted here independently
    optima = [s for s in _bf_optima(vizzy["results"]) if s]
    freq = Counter((s.count("1"), s.count("2")) for s in optima)
    for p in doc["patterns"]:
        assert p["frequency"] == pytest.approx(freq[(p["state1"], p["state2"])] / len(optima), abs=1e-6)
    shares = [p["frequency"] for p in doc["patterns"]]
    assert shares == sorted(shares, reverse=True)  # most frequent first
    assert doc["coverage"]["reached"] >= 0.90 > doc["coverage"]["reached"] - shares[-1]  # no pattern more than needed
    t = doc["training"]
    assert t["grasps"] + t["skipped_pgr0"] == 132 and t["grasps"] == len(optima)
    assert t["sha256"] == hashlib.sha256(vizzy["results"].read_bytes()).hexdigest()
    assert (t["compat"], t["objective"], t["mu"], t["fmin"], t["fmax"]) == ("syngrasp", "syngrasp", [0.8], [1.0], [30.0])


def test_more_coverage_extends_the_family(vizzy) -> None:
    p90, p95 = _patterns(vizzy["0.90"]), _patterns(vizzy["0.95"])
    assert p95[: len(p90)] == p90 and len(p95) >= len(p90)
    assert yaml.safe_load(vizzy["0.95"].read_text())["coverage"]["reached"] >= 0.95


def test_evaluating_with_the_learned_heuristic_is_at_least_as_good_as_h4(vizzy, tmp_path: Path) -> None:
    out = tmp_path / "learned.parquet"
    run_ok("evaluate", vizzy["grasps"], "-H", "bf", "-H", "h4", "-H", vizzy["0.90"], "--compat", "syngrasp", "-o", out)
    label = f"learned:vizzy90@{hashlib.sha256(vizzy['0.90'].read_bytes()).hexdigest()[:6]}"
    stats = {r["heuristic"]: r for r in compare(pq.read_table(out)).to_pylist() if r["n_contacts"] is None}
    assert set(stats) == {"bf", "h4", label}
    assert stats[label]["equal_pct"] >= stats["h4"]["equal_pct"]
    # the family contains H4's patterns: its PGR is at least H4's on every grasp
    t = pq.read_table(out)
    pgr = {h: t.filter(pc.equal(t["heuristic"], h))["pgr"].to_numpy() for h in ("bf", "h4", label)}
    assert np.all((pgr[label] >= pgr["h4"]) | equal_pgr(pgr[label], pgr["h4"]))
    assert np.all((pgr[label] <= pgr["bf"]) | equal_pgr(pgr[label], pgr["bf"]))


def test_a_family_of_h4s_two_patterns_scores_as_h4(vizzy, tmp_path: Path) -> None:
    """Same set, other order: the same PGR on every grasp (BF below 4 contacts, as H4)."""
    path = tmp_path / "h4like.yaml"
    path.write_text("patterns:\n  - {state1: 2, state2: 2, rest: detached}\n  - {state1: 2, state2: 3, rest: detached}\n")
    out = tmp_path / "h4like.parquet"
    run_ok("evaluate", vizzy["grasps"], "-H", "h4", "-H", path, "--compat", "syngrasp", "-o", out)
    t = pq.read_table(out)
    h4 = t.filter(pc.equal(t["heuristic"], "h4"))
    learned = t.filter(pc.invert(pc.equal(t["heuristic"], "h4")))
    assert equal_pgr(learned["pgr"].to_numpy(), h4["pgr"].to_numpy()).all()
    assert learned["n_combinations"].to_pylist() == h4["n_combinations"].to_pylist()
    assert load_heuristic(path).patterns == ((2, 2, None), (2, 3, None))


def _results_with(tmp_path: Path, source: Path, name: str, edit) -> Path:
    path = tmp_path / name
    pq.write_table(edit(pq.read_table(source)), path)
    return path


def test_grasps_without_an_admissible_combination_are_left_out_and_reported(vizzy, tmp_path: Path, pgr) -> None:
    def blank_first_ten(t: pa.Table) -> pa.Table:
        states = t["best_states"].to_pylist()
        bf_rows = [i for i, h in enumerate(t["heuristic"].to_pylist()) if h == "bf"][:10]
        for i in bf_rows:
            states[i] = ""
        return t.set_column(t.column_names.index("best_states"), "best_states", pa.array(states))

    results = _results_with(tmp_path, vizzy["results"], "blanked.parquet", blank_first_ten)
    code, out, err = pgr("learn", results, "-o", tmp_path / "h.yaml")
    assert code == 0, err
    assert "10 grasps with PGR 0 left out" in out
    training = yaml.safe_load((tmp_path / "h.yaml").read_text())["training"]
    assert (training["grasps"], training["skipped_pgr0"]) == (122, 10)


# --- bad input: one line, exit 2, nothing written --------------------------------------------


@pytest.mark.parametrize(
    "case, needle",
    [
        ("no_bf", "no bf rows"),
        ("all_pgr0", "PGR 0"),
        ("mixed", "mix compat"),
        ("coverage0", "--coverage"),
        ("coverage2", "--coverage"),
        ("missing", "no such file"),
    ],
)
def test_learn_refuses_bad_input(vizzy, tmp_path: Path, pgr, case: str, needle: str) -> None:
    src = vizzy["results"]
    args: list[object] = []
    if case == "no_bf":
        results = _results_with(tmp_path, src, "r.parquet", lambda t: t.filter(pc.equal(t["heuristic"], "h4")))
    elif case == "all_pgr0":
        results = _results_with(tmp_path, src, "r.parquet", lambda t: t.set_column(
            t.column_names.index("best_states"), "best_states", pa.array([""] * t.num_rows)))
    elif case == "mixed":
        results = _results_with(tmp_path, src, "r.parquet", lambda t: t.set_column(
            t.column_names.index("compat"), "compat", pa.array([i % 4 < 2 for i in range(t.num_rows)])))
    elif case == "missing":
        results = tmp_path / "nosuch.parquet"
    else:
        results, args = src, ["--coverage", "0" if case == "coverage0" else "1.5"]
    output = tmp_path / "out" / "h.yaml"
    code, _, err = pgr("learn", results, "-o", output, *args)
    assert_one_error_line(code, err, needle)
    assert not output.exists() and not output.parent.exists()


@pytest.mark.parametrize(
    "text, needle",
    [
        ("patterns: [", "not valid YAML"),
        ("patterns:\n  - {state1: 2, state2: 2, rest: detached}\nbudget: 3\n", "budget"),
        ("patterns:\n  - {state1: 2, state2: 2, rest: detached, colour: red}\n", "colour"),
        ("patterns:\n  - {state1: -1, state2: 2, rest: detached}\n", "state1"),
        ("patterns:\n  - {state1: 2.5, state2: 2, rest: detached}\n", "state1"),
        ("patterns:\n  - {state1: 2, state2: two, rest: detached}\n", "state2"),
        ("patterns:\n  - {state1: 2, state2: 2}\n", "rest: detached"),
        ("patterns: []\n", "patterns"),
        ("patterns:\n  - {state1: 4, state2: 4, rest: detached}\n", "no pattern fits any grasp"),
        ("patterns:\n  - {state1: 1, state2: 1, state3: 2}\n", "no pattern fits any grasp"),
    ],
)
def test_evaluate_refuses_a_bad_heuristic_file(tmp_path: Path, pgr, text: str, needle: str) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a"), grasp_row("b")])  # 3 contacts each
    heuristic = tmp_path / "bad.yaml"
    heuristic.write_text(text)
    out = tmp_path / "r.parquet"
    code, _, err = pgr("evaluate", grasps, "-H", heuristic, "-o", out)
    line = assert_one_error_line(code, err, needle)
    assert "bad.yaml" in line
    assert not out.exists()


def test_evaluate_refuses_a_heuristic_that_is_neither_a_name_nor_a_file(tmp_path: Path, pgr) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    out = tmp_path / "r.parquet"
    code, _, err = pgr("evaluate", grasps, "-H", tmp_path / "nosuch.yaml", "-o", out)
    assert_one_error_line(code, err, "--heuristic", "nosuch.yaml", "bf, h1, h2, h3, h4")
    assert not out.exists()


def test_a_grasp_no_pattern_fits_is_enumerated_by_bf_with_a_warning(tmp_path: Path, pgr) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("tri"), held_grasp_row("held")])
    heuristic = tmp_path / "h.yaml"
    heuristic.write_text("patterns:\n  - {state1: 2, state2: 2, rest: detached}\n")
    out = tmp_path / "r.parquet"
    code, _, err = pgr("evaluate", grasps, "-H", "bf", "-H", heuristic, "-o", out)
    assert code == 0, err
    assert "no pattern fits the grasps with [3] contacts" in err
    t = pq.read_table(out).to_pylist()
    assert t[1]["n_combinations"] == t[0]["n_combinations"] == 27  # the 3-contact grasp: bf
    assert 0 < t[3]["n_combinations"] < t[2]["n_combinations"]


def test_a_posegrid_config_takes_a_learned_heuristic(vizzy, tmp_path: Path) -> None:
    """``heuristic: FILE.yaml`` in a posegrid config (relative to it): the 90 % file learned
    with --compat syngrasp is H4's family, so its grid PGR is H4's; the file is an input of
    the run (an -o naming it is refused), and -H on the command line wins over it."""
    import shutil

    learned = tmp_path / "myhand.yaml"
    shutil.copy(vizzy["0.90"], learned)
    repo = Path(__file__).resolve().parents[1]
    body = (f"hand: {repo / 'grasps' / 'hands' / 'vizzy.yaml'}\nobject: {{type: cube, dims: [60, 60, 60]}}\n"
            "grid: {x: {start: 71, stop: 83, step: 6}, y: {start: -5, stop: -5, step: 1}, z: 30.5}\n"
            "compat: syngrasp\nvariation: {method: per_side, kmax: 1}\n")
    (tmp_path / "learned.yaml").write_text(body + "heuristic: myhand.yaml\n")
    (tmp_path / "h4.yaml").write_text(body + "heuristic: h4\n")
    run_ok("posegrid", tmp_path / "learned.yaml", "-o", tmp_path / "l.parquet")
    run_ok("posegrid", tmp_path / "h4.yaml", "-o", tmp_path / "h.parquet")
    a, b = (pq.read_table(tmp_path / f) for f in ("l.parquet", "h.parquet"))
    assert a["pgr"].to_pylist() == b["pgr"].to_pylist()
    assert min(a["pgr"].to_pylist()) > 1
    proc = run_pgr("posegrid", tmp_path / "learned.yaml", "-o", learned)
    assert_one_error_line(proc.returncode, proc.stderr, "heuristic file")
    run_ok("posegrid", tmp_path / "learned.yaml", "-o", tmp_path / "h2.parquet", "-H", "h2")
    h2 = pq.read_table(tmp_path / "h2.parquet")["pgr"].to_pylist()
    assert h2 != a["pgr"].to_pylist()  # -H h2 ran, not the file's patterns
    (tmp_path / "missing.yaml").write_text(body + "heuristic: nowhere.yaml\n")
    proc = run_pgr("posegrid", tmp_path / "missing.yaml", "-o", tmp_path / "m.parquet")
    assert_one_error_line(proc.returncode, proc.stderr, "key 'heuristic'", "nowhere.yaml")
