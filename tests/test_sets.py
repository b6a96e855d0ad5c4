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
    ranks = _core.rank_combinations("learned", nc, every, patterns=learned)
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
        _core.rank_combinations("bf", 4, ["1111"], patterns=[(2, 2, None)])
    with pytest.raises(Exception, match="heuristic"):
        _core.rank_combinations("h9", 4, ["1111"])
