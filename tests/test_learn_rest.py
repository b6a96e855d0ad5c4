"""Patterns whose rest is sticking, sliding or detached: the core's sets, the heuristic file,
``pgr learn --rest`` and ``--cv-by contacts``."""

from __future__ import annotations

import itertools
import re
from math import comb
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from helpers import assert_one_error_line, grasp_row, run_ok, write_grasps

from pgr_cli import _core
from pgr_cli.cliapp import CvBy, LearnRest
from pgr_cli.errors import InputError
from pgr_cli.heuristicfile import fit, heuristic_text, load_heuristic, pattern_count, pattern_label, profile_keys
from pgr_cli.learn import CV_BY, learn
from pgr_cli.learn_choice import REST_STATES

# patterns with the rest (None) in each state, exact ones, and ones that coincide once fitted
FAMILIES = [
    [(2, None, 3)],
    [(None, 1, 2)],
    [(1, 1, None)],
    [(2, None, 3), (2, 2, None), (None, 0, 3), (0, None, 0)],
    [(None, 2, 1), (1, 2, 1), (1, None, 1), (None, 0, 0), (9, None, 0)],
    [(0, 0, None), (None, 0, 0), (0, None, 0)],
]


def _counts(s: str) -> tuple[int, int, int]:
    return (s.count("1"), s.count("2"), s.count("3"))


def _fitted(p: tuple, nc: int) -> tuple[int, int, int] | None:
    """A pattern's (n1, n2, n3) at nc contacts, from its definition."""
    rest = nc - sum(x for x in p if x is not None)
    if rest < 0 or (None not in p and rest != 0):
        return None
    return tuple(rest if x is None else x for x in p)  # type: ignore[return-value]


@pytest.mark.parametrize("family", FAMILIES, ids=lambda f: " ".join(map(pattern_label, f)))
@pytest.mark.parametrize("nc", [1, 3, 5, 6, 7])
def test_a_pattern_set_is_the_combinations_with_its_counts(family: list[tuple], nc: int) -> None:
    """Against a filter of all 3^nc combinations: the set holds every combination whose counts one
    pattern fits, once; patterns in the family's order, each as its exact (n1, n2, n3); the
    count, the listing and the ranks agree."""
    wanted = {"".join(s) for s in itertools.product("123", repeat=nc) if any(_counts("".join(s)) == _fitted(p, nc) for p in family)}
    listed = _core.list_combinations({"kind": "learned", "patterns": family}, nc, limit=10**6)
    fitting = [p for p in family if _fitted(p, nc) is not None]
    if not fitting:  # no pattern fits: BF, as evaluate runs it
        assert listed == _core.list_combinations("bf", nc, limit=10**6)
        return
    assert len(listed) == len(set(listed)) == _core.count_combinations({"kind": "learned", "patterns": family}, nc)
    assert set(listed) == wanted
    exact = list(dict.fromkeys(_fitted(p, nc) for p in fitting))
    assert listed == _core.list_combinations({"kind": "learned", "patterns": exact}, nc, limit=10**6)
    assert listed == [s for e in exact for s in _core.list_combinations({"kind": "learned", "patterns": [e]}, nc, limit=10**6)]
    assert _core.rank_combinations({"kind": "learned", "patterns": family}, nc, listed) == list(range(len(listed)))
    outside = sorted({"".join(s) for s in itertools.product("123", repeat=nc)} - wanted)[:20]
    assert _core.rank_combinations({"kind": "learned", "patterns": family}, nc, outside) == [None] * len(outside)
    # the Python helpers count and fit as the core does
    assert sum(pattern_count(c, nc) for c in dict.fromkeys(fit(p, nc) for p in fitting)) == len(listed)


def test_rest_detached_is_the_triple_with_n3_none() -> None:
    for nc in range(4, 9):
        listed = _core.list_combinations({"kind": "learned", "patterns": [(2, 2, None), (2, 3, None)]}, nc, limit=10**6)
        assert sorted(listed) == sorted(_core.list_combinations("h4", nc, limit=10**6))
        exact = [(2, n2, nc - 2 - n2) for n2 in (2, 3) if nc >= 2 + n2]
        assert listed == _core.list_combinations({"kind": "learned", "patterns": exact}, nc, limit=10**6)


@pytest.mark.parametrize("bad", [(None, None, 2), (1, None, None), (None, None, None)])
def test_the_core_refuses_a_pattern_with_two_rests(bad: tuple) -> None:
    with pytest.raises(_core.InputError) as e:
        _core.count_combinations({"kind": "learned", "patterns": [(1, 1, None), bad]}, 5)
    field, text = e.value.args[1:3]
    assert field == "patterns" and "\n" not in text
    assert "(" + ", ".join("None" if x is None else str(x) for x in bad) + ")" in text


def test_labels_keep_the_rest_detached_form() -> None:
    assert [pattern_label(p) for p in [(2, 3), (2, 3, None), (2, None, 3), (None, 2, 3), (1, 2, 3)]] == ["(2,3)", "(2,3)", "(2,*,3)", "(*,2,3)", "(1,2,3)"]


# --- the heuristic file ---------------------------------------------------------------------------

FORMS = {
    "{state1: 2, state2: 3, rest: detached}": (2, 3, None),
    "{state1: 2, state3: 3, rest: sliding}": (2, None, 3),
    "{state2: 1, state3: 4, rest: sticking}": (None, 1, 4),
    "{state1: 1, state2: 1, state3: 2}": (1, 1, 2),
}


def test_the_file_reads_every_form_and_round_trips(tmp_path: Path) -> None:
    path = tmp_path / "h.yaml"
    path.write_text("patterns:\n" + "".join(f"  - {k}\n" for k in FORMS))
    h = load_heuristic(path)
    assert h.patterns == tuple(FORMS.values())
    assert [p.fits(4) for p in h.spec.patterns] == [False, False, False, True]
    assert [p.fits(7) for p in h.spec.patterns] == [True, True, True, False]
    again = tmp_path / "again.yaml"
    again.write_text(heuristic_text(h.spec.model_dump(exclude_none=True), again))
    assert load_heuristic(again).patterns == h.patterns


@pytest.mark.parametrize(
    "pattern, needle",
    [
        ("{state1: 2, state2: 3, rest: sliding}", "'rest: sliding' takes state1 and state3"),
        ("{state1: 2, state3: 3, rest: sticking}", "'rest: sticking' takes state2 and state3"),
        ("{state2: 2, state3: 3, rest: detached}", "'rest: detached' takes state1 and state2"),
        ("{state1: 2, state2: 2, state3: 1, rest: detached}", "'rest: detached' takes state1 and state2"),
        ("{state1: 2, state3: 3}", "'rest: sliding' with state1 and state3"),
        ("{state3: 3, rest: sticking}", "'rest: sticking' takes state2 and state3"),
        ("{state1: 2, state3: 3, rest: stuck}", "rest"),
    ],
)
def test_the_file_refuses_a_pattern_of_no_form(tmp_path: Path, pgr, pattern: str, needle: str) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    heuristic = tmp_path / "bad.yaml"
    heuristic.write_text(f"patterns:\n  - {{state1: 1, state2: 1, rest: detached}}\n  - {pattern}\n")
    code, _, err = pgr("evaluate", grasps, "-H", heuristic, "-o", tmp_path / "r.parquet")
    line = assert_one_error_line(code, err, needle, "bad.yaml")
    assert "patterns" in line and ("[1]" in line or "line 3" in line), line


def test_the_file_refuses_a_sliding_rest_pattern_given_twice(tmp_path: Path, pgr) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    heuristic = tmp_path / "twice.yaml"
    heuristic.write_text("patterns:\n  - {state1: 1, state3: 1, rest: sliding}\n  - {state3: 1, state1: 1, rest: sliding}\n")
    code, _, err = pgr("evaluate", grasps, "-H", heuristic, "-o", tmp_path / "r.parquet")
    assert_one_error_line(code, err, "twice.yaml", "state1 1, state3 1, rest sliding", "given twice")


def test_a_contacts_cross_validation_section_is_checked(tmp_path: Path) -> None:
    entry = "{trained_max: 5, contacts: 6, grasps: 2, covered_pct: 50.0, combination_pct: 3.0}"
    ok = tmp_path / "ok.yaml"
    ok.write_text(f"patterns:\n  - {{state1: 1, state2: 1, rest: detached}}\ncross_validation: {{by: contacts, held_out: [{entry}]}}\n")
    assert load_heuristic(ok).spec.cross_validation.held_out[0].contacts == 6  # type: ignore[union-attr]
    for bad in (entry.replace("contacts: 6", "contacts: 5"), entry.replace("trained_max: 5, ", "")):
        path = tmp_path / "bad.yaml"
        path.write_text(f"patterns:\n  - {{state1: 1, state2: 1, rest: detached}}\ncross_validation: {{by: contacts, held_out: [{bad}]}}\n")
        with pytest.raises(InputError, match="held_out 1"):
            load_heuristic(path)


# --- pgr learn --rest, --cv-by contacts -----------------------------------------------------------


def _synthetic(path: Path, contacts: list[int], optimum) -> Path:
    """bf rows with the pattern profile whose one optimum at nc contacts is ``optimum(nc)``
    (n1, n2): PGR 2, every other pattern's best 1."""
    rows = []
    for k, nc in enumerate(contacts):
        n1, n2 = optimum(nc)
        keys = profile_keys(nc)
        rows.append(
            {
                "grasp_id": f"g{k}",
                "heuristic": "bf",
                "objective": "syngrasp",
                "pgr": 2.0,
                "best_states": "1" * n1 + "2" * n2 + "3" * (nc - n1 - n2),
                "n_contacts": nc,
                "pattern_pgr": [2.0 if key == (n1, n2) else 1.0 for key in keys],
            }
        )
    pq.write_table(pa.Table.from_pylist(rows), path)
    return path


SLIDING_OPTIMA = lambda nc: (2, nc - 5)  # noqa: E731  2 sticking, 3 detached, the rest sliding
CONTACTS = [5, 5, 6, 6, 6, 7, 7, 8, 8, 8]


def test_learn_rest_sliding_finds_the_pattern_that_transfers(tmp_path: Path) -> None:
    results = _synthetic(tmp_path / "bf.parquet", CONTACTS, SLIDING_OPTIMA)
    sliding = tmp_path / "sliding.yaml"
    out = run_ok("learn", results, "-o", sliding, "--rest", "sliding", "--coverage", "1", "--folds", "0")
    assert "state1 2, state3 3, rest sliding: 100.0 % of the optima" in out
    doc = yaml.safe_load(sliding.read_text())
    assert doc["patterns"] == [{"state1": 2, "state3": 3, "rest": "sliding", "frequency": 1.0}]
    detached = tmp_path / "detached.yaml"
    run_ok("learn", results, "-o", detached, "--coverage", "1", "--folds", "0")
    assert len(load_heuristic(detached).patterns) == 4  # one (2, nc - 5, rest) per contact count
    # at 13 contacts the optimum's pattern (2, 8, 3) is in the sliding-rest set only
    optimum = "11" + "2" * 8 + "333"
    assert _core.rank_combinations({"kind": "learned", "patterns": list(load_heuristic(sliding).patterns)}, 13, [optimum]) == [0]
    assert _core.rank_combinations({"kind": "learned", "patterns": list(load_heuristic(detached).patterns)}, 13, [optimum]) == [None]
    # --rest any picks among all three generalizations: one pattern covers every grasp
    anyrest = learn(results, 1.0, folds=0, rest="any")
    assert [p for p, _ in anyrest.chosen] == [(2, None, 3)]


def test_learn_cv_by_contacts_holds_out_the_larger_grasps(tmp_path: Path) -> None:
    results = _synthetic(tmp_path / "bf.parquet", CONTACTS, SLIDING_OPTIMA)
    counts = sorted(set(CONTACTS))
    for rest, covered in (("sliding", 100.0), ("detached", 0.0)):
        path = tmp_path / f"{rest}.yaml"
        out = run_ok("learn", results, "-o", path, "--rest", rest, "--coverage", "1", "--cv-by", "contacts")
        assert "cross-validation by contacts" in out
        cv = yaml.safe_load(path.read_text())["cross_validation"]
        assert cv["by"] == "contacts" and "folds" not in cv and "mean" not in cv
        held = cv["held_out"]
        assert [(f["trained_max"], f["contacts"]) for f in held] == [(k, nc) for k in counts[:-1] for nc in counts if nc > k]
        assert [f["grasps"] for f in held] == [CONTACTS.count(f["contacts"]) for f in held]
        assert {f["covered_pct"] for f in held} == {covered} == {f["equal_pct"] for f in held}
        if rest == "detached":
            assert all(f["mean_error_pct"] == pytest.approx(50.0) for f in held)
        load_heuristic(path)


def test_learn_cv_by_contacts_needs_two_contact_counts(tmp_path: Path, pgr) -> None:
    results = _synthetic(tmp_path / "bf.parquet", [6, 6, 6], SLIDING_OPTIMA)
    code, _, err = pgr("learn", results, "-o", tmp_path / "h.yaml", "--cv-by", "contacts")
    assert_one_error_line(code, err, "--cv-by", "two contact counts")


def test_rest_detached_is_the_default_bit_for_bit(tmp_path: Path) -> None:
    results = _synthetic(tmp_path / "bf.parquet", CONTACTS * 2, lambda nc: (2, 2) if nc % 2 else (3, 0))
    texts = []
    for args in ([], ["--rest", "detached"], ["--rest", "detached", "--cv-by", "grasp"]):
        path = tmp_path / "h.yaml"
        out = run_ok("learn", results, "-o", path, "--folds", "4", *args)
        texts.append((re.sub(r"in [0-9.]+ s", "", out), [line for line in path.read_text().splitlines() if not line.startswith("date:")]))
    assert texts[0] == texts[1] == texts[2]
    assert "rest: detached" in "\n".join(texts[0][1])


def test_the_cli_choices_are_the_learners() -> None:
    assert [r.value for r in LearnRest] == list(REST_STATES)
    assert [c.value for c in CvBy] == list(CV_BY)


def test_generalized_candidates_fit_larger_grasps_exactly() -> None:
    """A sliding-rest candidate of an optimum fits the grasp's nc back to it, and 13 contacts to
    the counts with the sliding ones grown."""
    for nc in range(5, 9):
        key = SLIDING_OPTIMA(nc)
        assert fit((key[0], None, nc - sum(key)), nc) == key
        assert fit((key[0], None, nc - sum(key)), 13) == (2, 8)
        assert pattern_count((2, None, 3), 13) == comb(13, 2) * comb(11, 8)
