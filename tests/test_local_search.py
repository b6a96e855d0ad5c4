"""``pgr evaluate --local-search``: the walk after each set but BF's, from the CLI and the API:
never worse than the set, never better than BF, counted in n_combinations, the same on the
cluster executor's whole-pair path, and refused in one line when its budget is not one."""

from __future__ import annotations

import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from pgr_cli import api

EXAMPLE = Path(__file__).resolve().parents[1] / "grasps" / "example.parquet"


def _by(table, key: str) -> dict:
    rows = table.to_pylist()
    return {(r["grasp_id"], r["heuristic"]): r[key] for r in rows}


def test_the_walk_betters_the_sets_within_its_budget_and_not_after_bf() -> None:
    plain = api.evaluate(EXAMPLE, heuristic=["bf", "h2", "h4"], threads=1)
    walked = api.evaluate(EXAMPLE, heuristic=["bf", "h2", "h4"], threads=1, local_search=50)
    pgr, n = _by(plain, "pgr"), _by(plain, "n_combinations")
    wpgr, wn = _by(walked, "pgr"), _by(walked, "n_combinations")
    better = 0
    for (g, h), q in pgr.items():
        if h == "bf":
            assert (wpgr[g, h], wn[g, h]) == (q, n[g, h])
            continue
        assert q <= wpgr[g, h] <= pgr[g, "bf"] * (1 + 1e-12), (g, h)
        assert 1 <= wn[g, h] - n[g, h] <= 50, (g, h)
        better += wpgr[g, h] > q
    assert better > 0, "the walk should better some set on the example grasps"


def test_the_cli_takes_a_fraction_or_a_count(tmp_path: Path, pgr) -> None:
    out = tmp_path / "r.parquet"
    code, _, err = pgr("evaluate", EXAMPLE, "-H", "h4", "--local-search", "3%", "--threads", "1", "-o", out)
    assert code == 0, err
    api_rows = api.evaluate(EXAMPLE, heuristic="h4", threads=1, local_search=0.03)
    cli_rows = pq.read_table(out)
    assert cli_rows.column("pgr").to_pylist() == api_rows.column("pgr").to_pylist()
    assert cli_rows.column("n_combinations").to_pylist() == api_rows.column("n_combinations").to_pylist()


@pytest.mark.parametrize(
    "value, words",
    [("0", "between 1 and"), ("1.5", "in (0, 1]"), ("x", "a number of combinations (1000, 1e6)"), ("2.5e1", "in (0, 1]")],
)
def test_a_bad_budget_is_one_line(tmp_path: Path, pgr, value: str, words: str) -> None:
    out = tmp_path / "r.parquet"
    code, outs, err = pgr("evaluate", EXAMPLE, "--local-search", value, "-o", out)
    assert code == 2
    assert err.count("\n") == 1 and "option --local-search" in err and words in err, err
    assert not out.exists()


def test_the_cluster_path_runs_walks_as_whole_pairs() -> None:
    from pgr_cli.settings import Settings

    assert Settings(heuristics="h4", local_search=100).whole_pairs
    assert not Settings(heuristics="h4").whole_pairs


def test_the_many_contact_data_set_is_its_script_s_and_builds() -> None:
    import importlib.util

    from pgr_cli.config import load_grasp_config
    from pgr_cli.grasping import grasp_table

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("many_contacts", root / "benchmarks" / "many_contacts.py")
    assert spec is not None and spec.loader is not None
    script = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("many_contacts", script)  # its dataclass looks its module up
    spec.loader.exec_module(script)
    for data in script.SETS:
        assert data.text() == data.config.read_text(), f"{data.config.name} is not what benchmarks/many_contacts.py --write-config writes"
        cfg, hand = load_grasp_config(data.config)
        table = grasp_table(cfg, hand)
        counts = [len(p) for p in table.column("points").to_pylist()]
        assert sorted(counts) == sorted(nc for nc in data.counts for _ in range(data.per_count))
