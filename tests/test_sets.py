"""The combination sets of SPEC §5: counts for nc = 1..13 against the formulas, the rules of
each set and the enumeration order (which decides ties)."""

from __future__ import annotations

import pytest
from helpers import spec_count as formula

from pgr_cli import _core


@pytest.mark.parametrize("nc", range(1, 14))
@pytest.mark.parametrize("h", ["bf", "h2", "h3", "h4"])
def test_counts_follow_the_formulas(h, nc):
    assert _core.count_combinations(h, nc) == formula(h, nc)


@pytest.mark.parametrize("nc", range(1, 9))
def test_sets_enumerate_what_they_count_by_their_rule(nc):
    rules = {
        "bf": lambda s: True,
        "h2": lambda s: s.count("1") == 3 and s.count("3") == nc - 3,
        "h3": lambda s: s.count("1") == 3 and s.count("1") + s.count("2") + s.count("3") == nc,
        "h4": (lambda s: s.count("1") == 2 and s.count("2") in (2, 3)) if nc >= 4 else (lambda s: True),
    }
    for h, rule in rules.items():
        combos = _core.list_combinations(h, nc)
        assert len(combos) == formula(h, nc) == len(set(combos)), h
        assert all(len(c) == nc and rule(c) for c in combos), h
        # a cursor started anywhere agrees with the enumeration from the start
        for start in range(0, len(combos), max(1, len(combos) // 7)):
            assert _core.list_combinations(h, nc, start=start, limit=3) == combos[start : start + 3]


def test_enumeration_order():
    assert _core.list_combinations("bf", 2) == ["11", "12", "13", "21", "22", "23", "31", "32", "33"]
    assert _core.list_combinations("h2", 4) == ["1113", "1131", "1311", "3111"]
    assert _core.list_combinations("h3", 4)[:4] == ["1112", "1113", "1121", "1131"]
    # h4: state-1 pairs in order; inside, the 2-subsets then the 3-subsets of the rest as state 2
    assert _core.list_combinations("h4", 5)[:5] == ["11223", "11232", "11322", "11222", "12123"]
    assert _core.count_combinations("h2", 5, kg=2) == 10


@pytest.mark.parametrize("nc", [1, 3, 6])
def test_rank_is_the_inverse_of_the_enumeration(nc):
    """_core.rank_combinations (the learner's anytime points): each listed combination's rank is
    its position, every other combination has none; a learned set where no pattern fits is BF's."""
    every = [format_states(code, nc) for code in range(3**nc)]
    for h in ("bf", "h2", "h3", "h4"):
        listed = _core.list_combinations(h, nc)
        where = {s: i for i, s in enumerate(listed)}
        assert _core.rank_combinations(h, nc, every) == [where.get(s) for s in every], h
    learned = [(2, 2, None), (3, 0, None)]
    ranks = _core.rank_combinations({"kind": "learned", "patterns": learned}, nc, every)
    ordered = sorted((r, s) for r, s in zip(ranks, every) if r is not None)
    assert [r for r, _ in ordered] == list(range(len(ordered)))
    fits = [(s.count("1"), s.count("2")) for _, s in ordered]
    want = {1: [], 3: [(3, 0)], 6: [(2, 2)] * 90 + [(3, 0)] * 20}[nc]
    assert fits == want if want else len(ordered) == 3**nc  # one contact: no pattern fits, BF
    assert _core.rank_combinations("h2", nc, ["1" * (nc + 1), "0" * nc, "x" * nc]) == [None, None, None]


def format_states(code: int, nc: int) -> str:
    return "".join(str(1 + code // 3 ** (nc - 1 - i) % 3) for i in range(nc))


def test_rank_refuses_patterns_without_a_learned_heuristic():
    with pytest.raises(Exception, match="patterns"):
        _core.rank_combinations({"kind": "bf", "patterns": [(2, 2, None)]}, 4, ["1111"])
    with pytest.raises(Exception, match="heuristic"):
        _core.rank_combinations("h9", 4, ["1111"])


def test_a_heuristic_spec_names_its_rows_and_errors():
    """A learned heuristic crosses the boundary as a spec: its rows carry its label (and its
    position), as does the limit error of its set; two learned heuristics stay apart."""
    from helpers import grasp_row

    from pgr_cli.schema import row_to_grasp

    grasp = row_to_grasp(grasp_row())
    a = {"kind": "learned", "label": "learned:a@000001", "patterns": [(1, 1, None)]}
    b = {"kind": "learned", "label": "learned:b@000002", "patterns": [(0, 1, None), (2, 0, None), (1, 0, None)]}
    out = _core.evaluate([grasp], ["bf", a, b, "h4"])
    assert out["heuristic"] == ["bf", "learned:a@000001", "learned:b@000002", "h4"]
    assert list(out["heuristic_index"]) == [0, 1, 2, 3]
    assert list(out["n_combinations"][1:3]) == [_core.count_combinations(a, 3), _core.count_combinations(b, 3)] == [6, 9]
    with pytest.raises(_core.CombinationLimitError) as e:
        _core.evaluate([grasp], [a, b], max_combinations=_core.count_combinations(b, 3) - 1)
    assert (e.value.heuristic, e.value.position) == ("learned:b@000002", 1)
    assert _core.count_combinations({"kind": "h4"}, 6) == _core.count_combinations("h4", 6)


@pytest.mark.parametrize(
    "spec, needle",
    [
        ("learned", "a learned heuristic is a spec"),
        ({"kind": "learned"}, "needs its 'patterns'"),
        ({"label": "x", "patterns": []}, "needs its 'kind'"),
        ({"kind": "learned", "patterns": [(1, 1, None)], "colour": 1}, "unknown key 'colour'"),
        ({"kind": "learned", "patterns": "22"}, "a list of (n1, n2, n3)"),
        ({"kind": "h9"}, "unknown heuristic 'h9'"),
        (3, "a set's name or a spec"),
    ],
)
def test_a_bad_heuristic_spec_is_refused_in_one_line(spec, needle):
    with pytest.raises(_core.InputError) as e:
        _core.count_combinations(spec, 4)
    assert e.value.input == "options" and e.value.field == "heuristic"
    assert needle in e.value.message and "\n" not in e.value.message
