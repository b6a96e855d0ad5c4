"""`pgr learn` with the pattern profile: `evaluate --pattern-profile`, the
cross-validation, the coverage-vs-cost curve, `--budget` (learn and evaluate), on the 132 Vizzy
grasps in both frames. The learner's figures are checked against real evaluations of the
heuristic files it writes (through `pgr evaluate` and `pgr compare`), not against itself, on
the grasps it learns from: those whose BF PGR is at least the feasibility floor (124 of the 132
in the default frame, 129 in SynGrasp's; docs/method.md §4a)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
import yaml
from helpers import assert_one_error_line, run_ok

from pgr_cli.compare import compare, equal_pgr, percent_error
from pgr_cli.heuristicfile import load_heuristic, pattern_count, profile_keys
from pgr_cli.learn import folds_of, held_out, learn, mean_figures
from pgr_cli.learn_choice import budgeted, choose, coverage_at, fixed_points

FRAMES = {"syngrasp": ["--compat", "syngrasp"], "none": []}
TRAINED = {"none": 124, "syngrasp": 129}  # the grasps above the feasibility floor
H4 = [(2, 2), (2, 3)]


@pytest.fixture(scope="module")
def profiled(tmp_path_factory, data_dir: Path) -> dict[str, Path]:
    """The 132 Vizzy grasps and, per frame, bf (with the pattern profile) + h1..h4 results."""
    d = tmp_path_factory.mktemp("learn_cv")
    grasps = d / "vizzy.parquet"
    run_ok("import-syngrasp", data_dir / "grasps", "-o", grasps)
    out: dict[str, Path] = {"grasps": grasps, "dir": d}
    for frame, flag in FRAMES.items():
        out[frame] = d / f"bf_{frame}.parquet"
        run_ok("evaluate", grasps, *[a for h in ("bf", "h1", "h2", "h3", "h4") for a in ("-H", h)], "--pattern-profile", *flag, "-o", out[frame])
    return out


def _family_file(path: Path, family: list[tuple[int, int]]) -> Path:
    path.write_text("patterns:\n" + "".join(f"  - {{state1: {a}, state2: {b}, rest: detached}}\n" for a, b in family))
    return path


def _bf(results: Path) -> pa.Table:
    t = pq.read_table(results)
    return t.filter(pc.equal(t["heuristic"], "bf"))


def _stats(results: Path, heuristic: str, ids: list[str]) -> dict:
    """pgr compare's figures of ``heuristic`` over the grasps ``ids`` (the learner's)."""
    t = pq.read_table(results)
    t = t.filter(pc.is_in(t["grasp_id"], pa.array(ids)))
    return next(r for r in compare(t).to_pylist() if r["n_contacts"] is None and r["heuristic"] == heuristic)


@pytest.mark.parametrize("frame", FRAMES)
def test_the_profile_is_each_patterns_best_and_its_maximum_is_bf(profiled, frame: str, tmp_path: Path) -> None:
    t = pq.read_table(profiled[frame])
    assert t.filter(pc.invert(pc.equal(t["heuristic"], "bf")))["pattern_pgr"].null_count == 132 * 4
    bf = _bf(profiled[frame]).to_pylist()
    for r in bf:
        prof = np.array(r["pattern_pgr"], dtype=np.float64)
        keys = profile_keys(r["n_contacts"])
        assert len(prof) == len(keys) == (r["n_contacts"] + 1) * (r["n_contacts"] + 2) // 2
        assert sum(pattern_count(k, r["n_contacts"]) for k in keys) == 3 ** r["n_contacts"]
        assert np.nanmax(prof) == r["pgr"]  # bit for bit: the pattern sets partition BF's
        at = keys.index((r["best_states"].count("1"), r["best_states"].count("2")))
        assert prof[at] == r["pgr"]
    # independently: a one-pattern heuristic file (state3 form) evaluated by the core gives the entry
    sample = [bf[k] for k in (0, 40, 90, 131)]
    for r in sample:
        nc = r["n_contacts"]
        for key in [(0, 0), (nc, 0), (1, nc - 1), (2, 1)]:
            h = tmp_path / f"p{key[0]}{key[1]}.yaml"
            h.write_text(f"patterns:\n  - {{state1: {key[0]}, state2: {key[1]}, state3: {nc - key[0] - key[1]}}}\n")
            one = tmp_path / "one.parquet"
            pq.write_table(pq.read_table(profiled["grasps"]).filter(pc.equal(pq.read_table(profiled["grasps"])["grasp_id"], r["grasp_id"])), one)
            res = tmp_path / "res.parquet"
            run_ok("evaluate", one, "-H", h, *FRAMES[frame], "-o", res)
            got = pq.read_table(res).to_pylist()[0]
            want = r["pattern_pgr"][profile_keys(nc).index(key)]
            assert got["n_combinations"] == pattern_count(key, nc)
            assert (math.isnan(want) and got["best_states"] == "") or got["pgr"] == want, (r["grasp_id"], key)


@pytest.mark.parametrize("frame", FRAMES)
def test_in_sample_figures_are_the_evaluation_of_the_written_file(profiled, frame: str, tmp_path: Path) -> None:
    """The learner's own figures for the family it writes equal pgr compare of pgr evaluate
    with that file (% equal, mean % error, combinations), to 1e-12."""
    learned = learn(profiled[frame], 0.9)
    path = tmp_path / "h.yaml"
    run_ok("learn", profiled[frame], "-o", path, "--coverage", "0.9")
    out = tmp_path / "r.parquet"
    run_ok("evaluate", profiled["grasps"], "-H", "bf", "-H", path, *FRAMES[frame], "-o", out)
    label = load_heuristic(path).label
    t = learned.training
    assert len(t.ids) == TRAINED[frame]
    s = _stats(out, label, t.ids)
    assert s["n_grasps"] == TRAINED[frame]
    assert learned.in_sample.equal_pct == pytest.approx(s["equal_pct"], rel=1e-12)
    assert learned.in_sample.mean_error_pct == pytest.approx(s["mean_error_pct"], rel=1e-12, abs=1e-12)
    r = pq.read_table(out)
    r = r.filter(pc.is_in(r["grasp_id"], pa.array(t.ids)))
    combos = {h: sum(r.filter(pc.equal(r["heuristic"], h))["n_combinations"].to_pylist()) for h in ("bf", label)}
    assert learned.in_sample.combination_ratio == pytest.approx(combos[label] / combos["bf"], rel=1e-12)


@pytest.mark.parametrize("frame", FRAMES)
def test_held_out_figures_are_the_evaluation_of_each_folds_family(profiled, frame: str, tmp_path: Path) -> None:
    """Each fold's family (learned on the other folds), written as a file and evaluated on the
    held-out grasps by the core, gives the fold's % equal, mean % error and combinations."""
    learned = learn(profiled[frame], 0.9, folds=5, seed=0)
    grasps = pq.read_table(profiled["grasps"])
    bf = _bf(profiled[frame])
    n = TRAINED[frame]
    assert [f.grasps for f in learned.folds] == [len(f) for f in folds_of(n, 5, 0)] == {124: [25, 25, 25, 25, 24], 129: [26, 26, 26, 26, 25]}[n]
    from pgr_cli.learn_choice import choose

    t = learned.training
    every = np.arange(n)
    for k, test in enumerate(folds_of(n, 5, 0)):
        family = choose(t, np.setdiff1d(every, test), 0.9).patterns
        ids = [t.ids[i] for i in test]
        sub = tmp_path / f"fold{k}.parquet"
        pq.write_table(grasps.filter(pc.is_in(grasps["grasp_id"], pa.array(ids))), sub)
        out = tmp_path / f"fold{k}_r.parquet"
        run_ok("evaluate", sub, "-H", _family_file(tmp_path / f"fold{k}.yaml", family), *FRAMES[frame], "-o", out)
        h = pq.read_table(out)
        b = bf.filter(pc.is_in(bf["grasp_id"], pa.array(ids)))
        order = [h["grasp_id"].to_pylist().index(g) for g in b["grasp_id"].to_pylist()]
        hp = h["pgr"].to_numpy()[order]
        f = learned.folds[k]
        assert f.equal_pct == pytest.approx(100 * equal_pgr(hp, b["pgr"].to_numpy()).mean(), rel=1e-12)
        assert f.mean_error_pct == pytest.approx(percent_error(hp, b["pgr"].to_numpy()).mean(), rel=1e-12, abs=1e-12)
        assert f.combination_ratio == pytest.approx(sum(h["n_combinations"].to_pylist()) / sum(b["n_combinations"].to_pylist()), rel=1e-12)


def test_default_frame_cross_validation_meets_the_issue(profiled, snapshot) -> None:
    """Issue 11, must-show 2: 5-fold CV in the default frame, >= 90 % equal to BF, <= 5 % mean
    error, <= 40 % of BF's combinations (the issue's bounds); the figures themselves (91.9 %,
    1.30 %, 26.9 %, quoted in docs/guides/learn.md) are the program's own output: a snapshot."""
    m = mean_figures(learn(profiled["none"], 0.9, folds=5, seed=0).folds)
    assert m["grasps"] == TRAINED["none"]
    assert m["equal_pct"] >= 90 and m["mean_error_pct"] <= 5 and m["combination_pct"] <= 40, m
    snapshot("default_frame_cv_means", {k: m[k] for k in ("equal_pct", "mean_error_pct", "combination_pct")})


def test_the_seeds_derivation_holds_out_as_well_as_h4(profiled) -> None:
    """Issue 11, must-show 1: with --compat syngrasp at 90 % the family contains H4's two
    patterns and its held-out % equal is at least H4's over the same folds."""
    learned = learn(profiled["syngrasp"], 0.9, folds=5, seed=0)
    assert set(H4) <= {(a, b) for (a, b, _), _ in learned.chosen}
    t = learned.training
    n = TRAINED["syngrasp"]
    h4 = [held_out(t, test, H4) for test in folds_of(n, 5, 0)]
    assert mean_figures(learned.folds)["equal_pct"] >= mean_figures(h4)["equal_pct"]
    # and H4's figures from the profile are pgr compare's of the real h4 rows
    assert held_out(t, np.arange(n), H4).equal_pct == pytest.approx(_stats(profiled["syngrasp"], "h4", t.ids)["equal_pct"], rel=1e-12)


@pytest.mark.parametrize("frame", FRAMES)
def test_the_curve_lies_above_every_fixed_heuristic(profiled, frame: str) -> None:
    """At the cost of each of H1..H4 (its combinations as a fraction of BF's, from its own rows)
    the curve covers at least its % equal. H1 is reached by the anytime points (the learned
    family under evaluate --budget): no whole pattern family is as cheap as H1's set."""
    learned = learn(profiled[frame], 0.9, folds=0)
    points = fixed_points(pq.read_table(profiled[frame]), learned.training)
    assert set(points) == {"h1", "h2", "h3", "h4"}
    for h, (cost, equal) in points.items():
        assert 100 * coverage_at(learned.curve, cost) >= equal - 1e-9, (h, cost, equal, learned.curve)
    costs = [c for c, _ in learned.curve]
    assert costs == sorted(costs) and [v for _, v in learned.curve] == sorted(v for _, v in learned.curve)
    if frame == "none":  # without the anytime points it would not be: no whole family is as cheap (docs/guides/learn.md)
        assert not choose(learned.training, np.arange(TRAINED[frame]), budget=points["h1"][0]).patterns


@pytest.mark.parametrize("frame, cut", [("none", "10"), ("none", "2%"), ("syngrasp", "7")])
def test_the_anytime_points_are_the_evaluation_of_the_written_file(profiled, frame: str, cut: str, tmp_path: Path) -> None:
    """budgeted() against pgr evaluate --budget of the file pgr learn writes: the same
    combinations per grasp, and every grasp it counts covered has BF's PGR (its coverage is a
    lower bound of the real % equal)."""
    h = tmp_path / "h.yaml"
    run_ok("learn", profiled[frame], "-o", h, "--coverage", "0.9", "--folds", "0")
    out = tmp_path / "cut.parquet"
    run_ok("evaluate", profiled["grasps"], "-H", h, "--budget", cut, *FRAMES[frame], "-o", out)
    learned = learn(profiled[frame], 0.9, folds=0)
    t = learned.training
    family = [(a, b) for (a, b, _), _ in learned.chosen]
    assert family == [(a, b) for a, b, _ in load_heuristic(h).patterns]
    cut_arg = {"combinations": int(cut)} if not cut.endswith("%") else {"fraction": float(cut[:-1]) / 100}
    spent, covered = budgeted(t, np.arange(TRAINED[frame]), family, **cut_arg)
    rows = {r["grasp_id"]: r for r in pq.read_table(out).to_pylist()}
    got = np.array([rows[g]["n_combinations"] for g in t.ids])
    assert np.array_equal(got, spent) and not all(r["exhaustive"] for r in rows.values())
    pgr = np.array([rows[g]["pgr"] for g in t.ids])
    equal = equal_pgr(pgr, t.pgr)
    assert covered.any() and np.all(equal[covered]), np.flatnonzero(covered & ~equal)
    assert covered.sum() >= 0.8 * equal.sum()  # the bound is close: ties are rare


@pytest.mark.parametrize("budget", [0.03, 0.1, 0.25])
def test_learn_within_a_budget(profiled, budget: float, tmp_path: Path) -> None:
    learned = learn(profiled["none"], budget=budget, folds=0)
    assert 0 < learned.in_sample.combination_ratio <= budget
    # the most coverage within the budget: no single further pattern of the optima fits in it and adds coverage
    t = learned.training
    family = [(a, b) for (a, b, _), _ in learned.chosen]
    base = held_out(t, np.arange(TRAINED["none"]), family)
    for key in {k for o in t.optima for k in o} - set(family):
        more = held_out(t, np.arange(TRAINED["none"]), family + [key])
        assert more.combination_ratio > budget or more.covered_pct <= base.covered_pct, key
    path = tmp_path / "b.yaml"
    run_ok("learn", profiled["none"], "-o", path, "--budget", str(budget))
    assert yaml.safe_load(path.read_text())["coverage"]["budget"] == budget


def test_the_learn_report_and_file(profiled, tmp_path: Path) -> None:
    path = tmp_path / "h.yaml"
    out = run_ok("learn", profiled["none"], "-o", path, "--coverage", "0.9", "--folds", "4", "--seed", "7", "--plots", tmp_path / "figs")
    assert "4-fold cross-validation" in out and "mean" in out
    doc = yaml.safe_load(path.read_text())
    cv = doc["cross_validation"]
    assert (cv["folds"], cv["seed"], len(cv["held_out"]), cv["mean"]["grasps"]) == (4, 7, 4, TRAINED["none"])
    assert (tmp_path / "figs" / "coverage_vs_cost.png").stat().st_size > 10_000
    load_heuristic(path)  # the file it writes is one it reads


# --- evaluate --budget ------------------------------------------------------------------------


def test_a_bf_budget_is_an_anytime_estimate(profiled, tmp_path: Path) -> None:
    """--budget N: the first N combinations; PGR grows with N and is BF's at 100 %."""
    full = _bf(profiled["none"])
    last = None
    for budget in ("10", "100", "1000", "1.0"):
        out = tmp_path / f"b{budget}.parquet"
        run_ok("evaluate", profiled["grasps"], "-H", "bf", "--budget", budget, "-o", out)
        t = pq.read_table(out)
        nc = np.array(t["n_contacts"].to_pylist())
        n = 3**nc if budget == "1.0" else np.minimum(int(budget), 3**nc)
        assert t["n_combinations"].to_pylist() == n.tolist()
        assert t["exhaustive"].to_pylist() == (n == 3**nc).tolist()
        pgr = t["pgr"].to_numpy()
        assert np.all(pgr <= full["pgr"].to_numpy())
        if last is not None:
            assert np.all(pgr >= last)
        last = pgr
    assert last.tolist() == full["pgr"].to_pylist() and pq.read_table(tmp_path / "b1.0.parquet")["best_states"] == full["best_states"]


def test_a_learned_budget_follows_the_files_order(profiled, tmp_path: Path) -> None:
    """--budget F with a learned file: its first patterns first; 5 % of BF's combinations
    already reach BF on the grasps whose optimum is in the most frequent pattern."""
    h = _family_file(tmp_path / "h.yaml", [(3, 0), (2, 2), (2, 3)])
    out = tmp_path / "r.parquet"
    run_ok("evaluate", profiled["grasps"], "-H", h, "--budget", "5%", "-o", out)
    t = pq.read_table(out).to_pylist()
    bf = _bf(profiled["none"]).to_pylist()
    for r, b in zip(t, bf):
        nc = r["n_contacts"]
        family = sum(pattern_count(k, nc) for k in [(3, 0), (2, 2), (2, 3)])
        assert r["n_combinations"] == min(family, max(1, math.floor(0.05 * 3**nc)))
        assert r["exhaustive"] == (r["n_combinations"] == family)
        if r["n_combinations"] >= pattern_count((3, 0), nc) and b["best_states"].count("1") == 3 and "2" not in b["best_states"]:
            assert r["pgr"] == b["pgr"]


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--budget", "0"], "--budget"),
        (["--budget", "-5"], "--budget"),
        (["--budget", "1.5"], "--budget"),
        (["--budget", "0%"], "--budget"),
        (["--budget", "lots"], "--budget"),
        (["--budget", "2.5e1"], "--budget"),
        (["-H", "h4", "--pattern-profile"], "add the heuristic bf"),
        (["-H", "bf", "--pattern-profile", "--budget", "10"], "--budget"),
    ],
)
def test_evaluate_refuses_a_bad_budget(profiled, tmp_path: Path, pgr, args: list[str], needle: str) -> None:
    out = tmp_path / "r.parquet"
    code, _, err = pgr("evaluate", profiled["grasps"], *args, "-o", out)
    assert_one_error_line(code, err, needle)
    assert not out.exists()


def _edited(tmp_path: Path, source: Path, edit) -> Path:
    path = tmp_path / "edited.parquet"
    pq.write_table(edit(pq.read_table(source)), path)
    return path


@pytest.mark.parametrize(
    "case, needle",
    [
        ("budget0", "--budget"),
        ("budget2", "--budget"),
        ("folds1", "--folds"),
        ("folds999", "--folds"),
        ("folds-3", "--folds"),
        ("seed", "--seed"),
        ("budget_rows", "--budget"),
        ("short_profile", "pattern_pgr"),
    ],
)
def test_learn_refuses(profiled, tmp_path: Path, pgr, case: str, needle: str) -> None:
    src, args = profiled["none"], []
    if case.startswith("budget") and case != "budget_rows":
        args = ["--budget", "0" if case == "budget0" else "2"]
    elif case.startswith("folds"):
        args = ["--folds", case[5:]]
    elif case == "seed":
        args = ["--seed", "-1"]
    elif case == "budget_rows":
        src = _edited(tmp_path, src, lambda t: t.set_column(t.column_names.index("exhaustive"), "exhaustive", pa.array([False] * t.num_rows)))
    else:

        def cut(t: pa.Table) -> pa.Table:
            col = t["pattern_pgr"].to_pylist()
            col = [None if v is None else v[:-1] for v in col]
            return t.set_column(t.column_names.index("pattern_pgr"), "pattern_pgr", pa.array(col, pa.list_(pa.float64())))

        src = _edited(tmp_path, src, cut)
    output = tmp_path / "h.yaml"
    code, _, err = pgr("learn", src, "-o", output, *args)
    assert_one_error_line(code, err, needle)
    assert not output.exists()


def test_two_heuristic_files_in_one_run(profiled, tmp_path: Path) -> None:
    """Each file's rows are its own evaluation (as in a run of that file alone), labelled by
    its name and hash, in the order of -H."""
    a = _family_file(tmp_path / "a.yaml", [(3, 0)])
    b = _family_file(tmp_path / "b.yaml", [(2, 2), (2, 3)])
    both = tmp_path / "both.parquet"
    run_ok("evaluate", profiled["grasps"], "-H", a, "-H", "h4", "-H", b, "-o", both)
    t = pq.read_table(both)
    labels = [load_heuristic(p).label for p in (a, b)]
    assert t["heuristic"].to_pylist()[:3] == [labels[0], "h4", labels[1]]
    for path, label in zip((a, b), labels):
        alone = tmp_path / "alone.parquet"
        run_ok("evaluate", profiled["grasps"], "-H", path, "-o", alone)
        mine = t.filter(pc.equal(t["heuristic"], label))
        ref = pq.read_table(alone)
        for col in ("pgr", "best_states", "n_combinations", "heuristic"):
            assert mine[col].to_pylist() == ref[col].to_pylist(), (label, col)
    assert labels[0] != labels[1]
