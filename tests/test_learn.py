"""`pgr learn`: the seed's data-driven heuristic as a method, on the 132 Vizzy grasps,
and its bad input through the real CLI."""

from __future__ import annotations

import hashlib
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
import yaml
from helpers import EXAMPLES, assert_one_error_line, grasp_row, held_grasp_row, run_ok, run_pgr, write_grasps

from pgr_cli import _core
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


def _bf_optima(results: Path) -> list[tuple[str, float]]:
    """(best_states, pgr) of the bf rows."""
    t = pq.read_table(results)
    bf = t.filter(pc.equal(t["heuristic"], "bf"))
    return list(zip(bf["best_states"].to_pylist(), bf["pgr"].to_pylist()))


def test_the_seeds_derivation_at_90_percent_contains_h4s_patterns(vizzy) -> None:
    doc = yaml.safe_load(vizzy["0.90"].read_text())
    assert H4_PATTERNS <= set(_patterns(vizzy["0.90"]))
    # the frequencies and coverage are those of the BF optima, counted here independently
    floor = _core.defaults()["syngrasp_feasible_floor"]
    optima = [s for s, v in _bf_optima(vizzy["results"]) if s and v >= floor]  # the grasps above the feasibility floor
    freq = Counter((s.count("1"), s.count("2")) for s in optima)
    for p in doc["patterns"]:
        assert p["frequency"] == pytest.approx(freq[(p["state1"], p["state2"])] / len(optima), abs=1e-6)
    shares = [p["frequency"] for p in doc["patterns"]]
    assert shares == sorted(shares, reverse=True)  # most frequent first
    assert doc["coverage"]["reached"] >= 0.90 > doc["coverage"]["reached"] - shares[-1]  # no pattern more than needed
    t = doc["training"]
    assert t["grasps"] + t["skipped_pgr0"] + t["skipped_infeasible"] == 132 and t["grasps"] == len(optima)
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
        """No admissible combination, as evaluate writes it: PGR 0 and no arg-max."""
        states, pgr = t["best_states"].to_pylist(), t["pgr"].to_pylist()
        bf_rows = [i for i, h in enumerate(t["heuristic"].to_pylist()) if h == "bf"][:10]
        for i in bf_rows:
            states[i], pgr[i] = "", 0.0
        t = t.set_column(t.column_names.index("best_states"), "best_states", pa.array(states))
        return t.set_column(t.column_names.index("pgr"), "pgr", pa.array(pgr))

    results = _results_with(tmp_path, vizzy["results"], "blanked.parquet", blank_first_ten)
    code, out, err = pgr("learn", results, "-o", tmp_path / "h.yaml")
    assert code == 0, err
    assert "10 grasps with PGR 0 and 3 below the feasibility floor 6.7e-07 left out" in out
    training = yaml.safe_load((tmp_path / "h.yaml").read_text())["training"]
    assert (training["grasps"], training["skipped_pgr0"], training["skipped_infeasible"]) == (119, 10, 3)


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
        results = _results_with(
            tmp_path,
            src,
            "r.parquet",
            lambda t: t.set_column(t.column_names.index("best_states"), "best_states", pa.array([""] * t.num_rows)).set_column(
                t.column_names.index("pgr"), "pgr", pa.array([0.0] * t.num_rows)
            ),
        )
    elif case == "mixed":
        results = _results_with(
            tmp_path, src, "r.parquet", lambda t: t.set_column(t.column_names.index("compat"), "compat", pa.array([i % 4 < 2 for i in range(t.num_rows)]))
        )
    elif case == "missing":
        results = tmp_path / "nosuch.parquet"
    else:
        results, args = src, ["--coverage", "0" if case == "coverage0" else "1.5"]
    output = tmp_path / "out" / "h.yaml"
    code, _, err = pgr("learn", results, "-o", output, *args)
    assert_one_error_line(code, err, needle)
    assert not output.exists() and not output.parent.exists()


# --- bad values in the bf rows: every value learn reads is checked against its row -----------

EVERY = "every"  # an edit of every bf row


@pytest.fixture(scope="module")
def example(tmp_path_factory) -> dict[str, Path]:
    """grasps/example.parquet (7 grasps, 5-6 contacts) evaluated with bf (pattern profile) and
    h2, h3, h4, h1: its bf rows are the file's rows 0, 5, 10, ...; and bf alone under margin."""
    d = tmp_path_factory.mktemp("learn_example")
    out = {"syngrasp": d / "syngrasp.parquet", "margin": d / "margin.parquet"}
    run_ok("evaluate", EXAMPLES, *[a for h in ("bf", "h2", "h3", "h4", "h1") for a in ("-H", h)], "--pattern-profile", "-o", out["syngrasp"])
    run_ok("evaluate", EXAMPLES, "-H", "bf", "--pattern-profile", "--objective", "margin", "-o", out["margin"])
    return out


def _edited(tmp_path: Path, source: Path, edits: list, recast: dict | None = None) -> Path:
    """``source`` with ``edits``, each (column, k, value): the value of the k-th bf row (EVERY:
    of each bf row), or value(columns, row) computed from the row; ``recast``: column -> a
    function of the whole column (another type)."""
    t = pq.read_table(source)
    cols = {c: t[c].to_pylist() for c in t.column_names}
    bf = [i for i, h in enumerate(cols["heuristic"]) if h == "bf"]
    for column, k, value in edits:
        for i in bf if k == EVERY else [bf[k]]:
            cols[column][i] = value(cols, i) if callable(value) else value
    table = pa.table({c: pa.array(v, t.schema.field(c).type) for c, v in cols.items()})
    for name, f in (recast or {}).items():
        table = table.set_column(table.column_names.index(name), name, f(table[name]))
    path = tmp_path / "r.parquet"
    pq.write_table(table, path)
    return path


def _profile_with(j, value):
    """An edit of pattern_pgr: entry j (a function of the row's values, or an index) set to value(pgr)."""

    def edit(cols, i):
        prof = list(cols["pattern_pgr"][i])
        at = j(cols, i) if callable(j) else j
        prof[at] = value(cols["pgr"][i])
        return prof

    return edit


def _arg_max_entry(cols, i) -> int:
    from pgr_cli.heuristicfile import profile_keys

    s = cols["best_states"][i]
    return profile_keys(cols["n_contacts"][i]).index((s.count("1"), s.count("2")))


NO_PROFILE = ("pattern_pgr", EVERY, None)

BAD_VALUES = [
    # (id, source, edits, recast, extra args, file row, field, needle)
    ("n_contacts-700", "syngrasp", [NO_PROFILE, ("n_contacts", 0, 700)], None, ["--folds", "0"], 0, "n_contacts", "700 contacts"),
    ("n_contacts-1e9", "syngrasp", [("n_contacts", 0, 10**9)], None, [], 0, "n_contacts", "1000000000 contacts"),
    ("n_contacts-41", "syngrasp", [NO_PROFILE, ("n_contacts", 2, 41)], None, [], 10, "n_contacts", "1 to 40"),
    ("n_contacts-0", "syngrasp", [("n_contacts", 2, 0)], None, [], 10, "n_contacts", "0 contacts"),
    ("n_contacts-negative", "syngrasp", [("n_contacts", 2, -3)], None, [], 10, "n_contacts", "-3 contacts"),
    ("n_contacts-null", "syngrasp", [("n_contacts", 2, None)], None, [], 10, "n_contacts", "null"),
    ("n_contacts-not-the-states'", "syngrasp", [NO_PROFILE, ("n_contacts", 0, 7)], None, [], 0, "best_states", "7 contacts"),
    (
        "n_contacts-not-the-profile's",
        "syngrasp",
        [("n_contacts", 2, 4), ("best_states", 2, "1131")],
        None,
        [],
        10,
        "pattern_pgr",
        "its 4 contacts have 15 patterns",
    ),
    ("best_states-not-digits", "syngrasp", [("best_states", 0, "1x2345")], None, [], 0, "best_states", "'1x2345'"),
    ("best_states-digit-0", "syngrasp", [("best_states", 0, "311130")], None, [], 0, "best_states", "one digit 1, 2 or 3"),
    ("best_states-short", "syngrasp", [("best_states", 0, "12")], None, [], 0, "best_states", "not the states of 6 contacts"),
    ("best_states-long", "syngrasp", [("best_states", 0, "3111331")], None, [], 0, "best_states", "not the states of 6 contacts"),
    ("best_states-empty-pgr>0", "syngrasp", [("best_states", 2, "")], None, [], 10, "best_states", "empty"),
    ("best_states-null", "syngrasp", [("best_states", 2, None)], None, [], 10, "best_states", "null"),
    ("best_states-margin-nan", "margin", [("pgr", 1, math.nan)], None, [], 1, "best_states", "PGR is NaN"),
    ("pgr-nan", "syngrasp", [("pgr", 2, math.nan)], None, [], 10, "pgr", "NaN under the syngrasp objective"),
    ("pgr-inf", "syngrasp", [("pgr", 2, math.inf)], None, [], 10, "pgr", "+inf"),
    ("pgr-margin-inf", "margin", [("pgr", 2, -math.inf)], None, [], 2, "pgr", "-inf"),
    ("pgr-negative", "syngrasp", [("pgr", 2, -1.0)], None, [], 10, "pgr", "negative"),
    ("pgr-huge", "syngrasp", [("pgr", 2, 1e300)], None, [], 10, "pgr", "beyond"),
    ("pgr-null", "syngrasp", [("pgr", 2, None)], None, [], 10, "pgr", "null"),
    ("pattern_pgr-inf", "syngrasp", [("pattern_pgr", 2, _profile_with(0, lambda p: math.inf))], None, [], 10, "pattern_pgr", "(0, 0) is inf"),
    ("pattern_pgr-negative", "syngrasp", [("pattern_pgr", 2, _profile_with(0, lambda p: -1.0))], None, [], 10, "pattern_pgr", "(0, 0) is -1"),
    ("pattern_pgr-above-pgr", "syngrasp", [("pattern_pgr", 2, _profile_with(-1, lambda p: 2 * p))], None, [], 10, "pattern_pgr", "above the PGR"),
    (
        "pattern_pgr-arg-max-not-pgr",
        "syngrasp",
        [("pattern_pgr", 2, _profile_with(_arg_max_entry, lambda p: p / 2))],
        None,
        [],
        10,
        "pattern_pgr",
        "not the PGR",
    ),
    ("pattern_pgr-null-row", "syngrasp", [("pattern_pgr", 2, None)], None, [], 10, "pattern_pgr", "null"),
    ("pattern_pgr-short", "syngrasp", [("pattern_pgr", 2, lambda c, i: c["pattern_pgr"][i][:-1])], None, [], 10, "pattern_pgr", "has 20 values"),
    ("mu-nan", "syngrasp", [("mu", 2, math.nan)], None, [], 10, "mu", "mu nan is not finite"),
    ("mu-null", "syngrasp", [("mu", 2, None)], None, [], 10, "mu", "null"),
    ("fmax-below-fmin", "syngrasp", [("fmax", 2, 0.5)], None, [], 10, "fmax", "not above fmin"),
    ("kg-zero", "syngrasp", [("kg", 2, 0)], None, [], 10, "kg", "kg 0"),
    ("compat-null", "syngrasp", [("compat", 2, None)], None, [], 10, "compat", "null"),
    ("objective-unknown", "syngrasp", [("objective", EVERY, "speed")], None, [], 0, "objective", "unknown objective 'speed'"),
    ("grasp_id-null", "syngrasp", [("grasp_id", 2, None)], None, [], 10, "grasp_id", "null"),
    ("exhaustive-null", "syngrasp", [("exhaustive", 2, None)], None, [], 10, "exhaustive", "null"),
]


@pytest.mark.parametrize("source, edits, recast, args, row, field, needle", [c[1:] for c in BAD_VALUES], ids=[c[0] for c in BAD_VALUES])
def test_learn_refuses_a_bf_row_with_a_bad_value(example, tmp_path: Path, pgr, source, edits, recast, args, row, field, needle) -> None:
    """One line naming the file, the row (in the file) and the field, before anything of the
    row's size is built (10^9 contacts: no pattern list, no 3^nc), exit 2, nothing written."""
    results = _edited(tmp_path, example[source], edits, recast)
    output = tmp_path / "out" / "h.yaml"
    code, _, err = pgr("learn", results, "-o", output, *args)
    assert_one_error_line(code, err, f"{results}: row {row}", f"field {field!r}", needle)
    assert not output.exists() and not output.parent.exists()


@pytest.mark.parametrize(
    "column, cast, expected",
    [
        ("n_contacts", lambda a: pc.cast(a, pa.float64()), "expected int64"),
        ("pgr", lambda a: pc.cast(a, pa.string()), "expected double"),
        ("best_states", lambda a: pa.array([[int(c) for c in s] for s in a.to_pylist()], pa.list_(pa.int64())), "expected string"),
        (
            "pattern_pgr",
            lambda a: pa.array([None if v is None else [str(x) for x in v] for v in a.to_pylist()], pa.list_(pa.string())),
            "expected list<double>",
        ),
    ],
)
def test_learn_refuses_a_column_of_the_wrong_type(example, tmp_path: Path, pgr, column: str, cast, expected: str) -> None:
    results = _edited(tmp_path, example["syngrasp"], [], {column: cast})
    output = tmp_path / "h.yaml"
    code, _, err = pgr("learn", results, "-o", output)
    assert_one_error_line(code, err, f"{results}: field {column!r}: column has type", expected)
    assert not output.exists()


def test_pgr_0_is_decided_from_the_pgr_not_from_best_states(example, tmp_path: Path, pgr) -> None:
    """PGR 0 on every bf row (their arg-max states kept) is nothing to learn from; PGR 0 on one
    row leaves that grasp out (the arg-max of quality 0 of an admissible combination is kept by
    evaluate's core, so its states are not an error)."""
    output = tmp_path / "out" / "h.yaml"
    code, _, err = pgr("learn", _edited(tmp_path, example["syngrasp"], [("pgr", EVERY, 0.0)]), "-o", output)
    assert_one_error_line(code, err, "r.parquet: field 'pgr': none of the 7 bf rows holds its object (7 with PGR 0")
    assert not output.exists() and not output.parent.exists()
    one = _edited(tmp_path, example["syngrasp"], [("pgr", 2, 0.0), ("pattern_pgr", 2, lambda c, i: [0.0 if v == v else v for v in c["pattern_pgr"][i]])])
    code, out, err = pgr("learn", one, "-o", output, "--folds", "0")
    assert code == 0, err
    assert "(1 grasps with PGR 0 left out)" in out
    assert yaml.safe_load(output.read_text())["training"]["skipped_pgr0"] == 1


def test_margin_rows_without_an_admissible_combination_and_negative_margins_are_accepted(example, tmp_path: Path, pgr) -> None:
    """Under the margin objective nothing admissible is PGR NaN with empty best_states (left
    out), and a negative PGR is an optimum (an admissible combination whose forces miss a limit)."""
    nan_row = [("pgr", 1, math.nan), ("best_states", 1, ""), ("pattern_pgr", 1, lambda c, i: [math.nan] * len(c["pattern_pgr"][i]))]
    negative = [("pgr", 2, -0.5), ("pattern_pgr", 2, lambda c, i: [-0.5 if k == _arg_max_entry(c, i) else math.nan for k in range(len(c["pattern_pgr"][i]))])]
    results = _edited(tmp_path, example["margin"], nan_row + negative)
    output = tmp_path / "h.yaml"
    code, out, err = pgr("learn", results, "-o", output, "--folds", "0")
    assert code == 0, err
    assert "(1 grasps with PGR 0 left out)" in out
    training = yaml.safe_load(output.read_text())["training"]
    assert (training["objective"], training["grasps"], training["skipped_pgr0"]) == ("margin", 6, 1)
    load_heuristic(output)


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
    body = (
        f"hand: {repo / 'grasps' / 'hands' / 'vizzy.yaml'}\nobject: {{type: cube, dims: [60, 60, 60]}}\n"
        "grid: {x: {start: 71, stop: 83, step: 6}, y: {start: -5, stop: -5, step: 1}, z: 30.5}\n"
        "compat: syngrasp\nvariation: {method: per_side, kmax: 1}\n"
    )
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


def test_the_shipped_vizzy_heuristic_is_what_learn_derives(vizzy, tmp_path: Path) -> None:
    """``grasps/heuristics/vizzy.yaml`` (the quick start's learned heuristic) is what ``pgr learn
    --coverage 0.9`` derives from BF with pattern profiles on the 132 reference grasps in the
    default frame: the same patterns and figures (a snapshot of the program's own output,
    regenerated with those two commands)."""
    results = tmp_path / "train.parquet"
    run_ok("evaluate", vizzy["grasps"], "-H", "bf", "--pattern-profile", "-o", results)
    run_ok("learn", results, "-o", tmp_path / "vizzy.yaml", "--coverage", "0.9")
    shipped, derived = (yaml.safe_load(p.read_text()) for p in (EXAMPLES.parent / "heuristics" / "vizzy.yaml", tmp_path / "vizzy.yaml"))
    for key in ("patterns", "coverage", "cross_validation"):
        assert shipped[key] == derived[key], key
    assert {k: v for k, v in shipped["training"].items() if k not in ("file", "sha256")} == {
        k: v for k, v in derived["training"].items() if k not in ("file", "sha256")
    }  # the file's bytes hold timings
