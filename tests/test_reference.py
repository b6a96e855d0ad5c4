"""Reproduction of the reference results (SPEC §3-§6) from the SynGrasp data in
``../shared/data/syngrasp-vizzy`` (``PGR_REFERENCE_DATA``).

Every check here regenerates its numbers from the data files: the grasps are imported from the
``.mat`` files (Jacobian recomputed by the SPEC §2 rule) and evaluated by the Rust core.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import pgr_cli
from pgr_cli import _core
from pgr_cli.compare import compare
from pgr_cli.schema import row_to_grasp
from pgr_cli.syngrasp import import_syngrasp

HEURISTICS = ["bf", "h1", "h2", "h3", "h4"]
N_GRASPS = 132


@pytest.fixture(scope="session")
def vizzy_table(data_dir: Path, tmp_path_factory) -> pa.Table:
    out = tmp_path_factory.mktemp("vizzy") / "vizzy.parquet"
    assert import_syngrasp([data_dir / "grasps"], out) == N_GRASPS
    return pq.read_table(out)


@pytest.fixture(scope="session")
def compat_results(vizzy_table: pa.Table) -> dict[tuple[str, str], dict]:
    table = pgr_cli.evaluate(vizzy_table, heuristic=HEURISTICS, compat=True)
    return {(r["grasp_id"], r["heuristic"]): r for r in table.to_pylist()}


@pytest.fixture(scope="session")
def grasp_dicts(vizzy_table: pa.Table) -> dict[str, dict]:
    return {r["grasp_id"]: row_to_grasp(r) for r in vizzy_table.to_pylist()}


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def close(ours: float, ref: float, rel: float = 0.01) -> bool:
    return abs(ours - ref) <= rel * abs(ref) or (ours < 1e-3 and ref < 1e-3)


def test_reference_table_is_reproduced(compat_results, data_file):
    """BF, H2, H3, H4 of every non-stale visible reference value within 1 %, same arg-max."""
    rows = read_csv(data_file("reference_visible.csv"))
    checked, mismatches = 0, []
    for row in rows:
        for h in ["bf", "h2", "h3", "h4"]:
            if row[f"{h}_stale"] == "1":
                continue
            ours = compat_results[(row["grasp"], h)]
            ref, ref_states = float(row[h]), row[f"{h}_states"]
            checked += 1
            ok = close(ours["pgr"], ref)
            if ok and ref > 1e-3:
                ok = ours["best_states"] == ref_states
            if not ok:
                mismatches.append((row["grasp"], h, ours["pgr"], ours["best_states"], ref, ref_states))
    expected = sum(row[f"{h}_stale"] != "1" for row in rows for h in ["bf", "h2", "h3", "h4"])
    assert checked == expected and checked > 200
    assert mismatches == []


def test_section_6_statistics(compat_results):
    """SPEC §6: on the files as they are, H2 78.5 / 6.1, H3 50.8 / 9.8, H4 5.1 / 91.7
    (mean % error vs BF / % of grasps equal to BF), regenerated through ``pgr compare``."""
    results = pa.Table.from_pylist(list(compat_results.values()))
    table = compare(results, baseline="bf").to_pylist()
    overall = {r["heuristic"]: r for r in table if r["n_contacts"] is None}
    assert all(overall[h]["n_grasps"] == N_GRASPS for h in HEURISTICS)
    expected = {"h2": (78.5, 6.1), "h3": (50.8, 9.8), "h4": (5.1, 91.7)}
    for h, (err, equal) in expected.items():
        assert overall[h]["mean_error_pct"] == pytest.approx(err, abs=0.1), h
        # one grasp is 0.76 % of 132
        assert overall[h]["equal_pct"] == pytest.approx(equal, abs=0.4), h


def test_heuristics_never_beat_bf(compat_results):
    grasps = {g for g, _ in compat_results}
    assert len(grasps) == N_GRASPS
    for g in grasps:
        bf = compat_results[(g, "bf")]["pgr"]
        for h in HEURISTICS[1:]:
            assert compat_results[(g, h)]["pgr"] <= bf, (g, h)


def test_counts_follow_the_spec_formulas(compat_results):
    for (g, h), r in compat_results.items():
        nc = r["n_contacts"]
        if h == "h1":
            assert r["n_combinations"] == 3 ** round(math.log(r["n_combinations"], 3))
            assert r["n_combinations"] <= 3**nc
        else:
            assert r["n_combinations"] == _core.count_combinations(h, nc), (g, h)
        assert 0 <= r["n_admissible"] <= r["n_combinations"]
        assert r["n_failed"] == 0


@pytest.mark.parametrize("name", ["4cp01", "Sph1_11", "CubePos2_1"])
def test_bf_is_the_maximum_over_single_combinations(name, grasp_dicts, compat_results):
    g = grasp_dicts[name]
    nc = len(g["points"])
    best, best_states = -1.0, ""
    for states in _core.list_combinations("bf", nc):
        q = _core.combination_quality(g, states, compat=True)
        if q is not None and q > best:
            best, best_states = q, states
    r = compat_results[(name, "bf")]
    assert r["pgr"] == best and r["best_states"] == best_states


def test_combination_vectors(grasp_dicts, data_file):
    """Every BF combination of the debugging table: admissibility and quality of
    syngrasp_compat, syngrasp_normal (SynGrasp index) and margin_normal (SPEC §4b)."""
    rows = read_csv(data_file("combination_vectors.csv"))
    assert len(rows) > 800
    bad = []
    for row in rows:
        g = grasp_dicts[row["grasp"]]
        for column, objective, compat in [
            ("syngrasp_compat", "syngrasp", True),
            ("syngrasp_normal", "syngrasp", False),
            ("margin_normal", "margin", False),
        ]:
            ours = _core.combination_quality(g, row["states"], objective=objective, compat=compat)
            ref = row[column]
            if ref == "" or ours is None:
                if (ref == "") != (ours is None):
                    bad.append((row["grasp"], row["states"], column, ours, ref))
                continue
            ref = float(ref)
            tol = 1e-6 * max(abs(ref), 1e-3) if objective == "margin" else 1e-6 * ref
            if abs(ours - ref) > max(tol, 1e-7 * abs(ref)) and abs(ours - ref) > 2e-8 * abs(ref) + 1e-6:
                bad.append((row["grasp"], row["states"], column, ours, ref))
    assert bad == []


def test_newton_and_clarabel_minimise_the_same_index(vizzy_table: pa.Table):
    """``--solver clarabel`` (the conic form of the SynGrasp minimum) agrees with Newton."""
    sample = vizzy_table.slice(0, 40)
    newton = pgr_cli.evaluate(sample, heuristic=["h4"], compat=True).to_pylist()
    conic = pgr_cli.evaluate(sample, heuristic=["h4"], compat=True, solver="clarabel").to_pylist()
    for a, b in zip(newton, conic):
        assert a["grasp_id"] == b["grasp_id"]
        assert b["pgr"] == pytest.approx(a["pgr"], rel=1e-6, abs=1e-9)
        if a["pgr"] > 1e-3:
            assert a["best_states"] == b["best_states"]


# --- an independent margin SOCP (numpy + the clarabel Python package) -------------------------


def _skew(d):
    return np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])


def _independent_forces(g: dict, states: str):
    """SPEC §3 written out densely: Gc, Jc, the quasistatic maps and an SVD basis of P."""
    cols, rows, kept = [], [], []
    for i, s in enumerate(states):
        gi = np.vstack([np.eye(3), _skew(g["points"][i] - g["center"])])
        ji = g["jacobian"][3 * i : 3 * i + 3]
        if s == "1":
            cols += list(gi.T)
            rows += list(ji)
            kept.append((i, 1))
        elif s == "2":
            n = g["normals"][i]
            cols.append(gi @ n)
            rows.append(n @ ji)
            kept.append((i, 2))
    if len(cols) < 6:
        return None
    gc, jc = np.array(cols).T, np.array(rows)
    m = gc.shape[1]
    if np.linalg.matrix_rank(gc) < 6:
        return None
    gk = gc.T @ np.linalg.inv(gc @ gc.T)
    kq, s_ = np.eye(jc.shape[1]), g["synergy"]
    pq = (np.eye(m) - gk @ gc) @ jc
    uq = jc.T @ pq
    x = np.linalg.solve(uq + kq, kq)
    z = s_.T @ uq @ x @ s_
    y = np.linalg.solve(z + np.eye(s_.shape[1]), np.eye(s_.shape[1]))
    p = pq @ x @ s_ @ y
    u, sv, _ = np.linalg.svd(p, full_matrices=False)
    r = int(np.sum(sv > 1e-9 * np.linalg.norm(jc @ x @ s_ @ y)))
    return kept, u[:, :r]


def _independent_margin(g: dict, states: str, mu: float, fmin: float, fmax: float) -> float | None:
    import clarabel
    from scipy import sparse

    forces = _independent_forces(g, states)
    if forces is None:
        return None
    kept, e = forces
    r = e.shape[1]
    n = r + 1
    a_rows, b, cones = [], [], []
    # variables (y, t); each row is b - a·x in the cone
    lin, socs = [], []
    row = 0
    for i, s in kept:
        nrm = g["normals"][i]
        if s == 1:
            block = e[row : row + 3]
            lin.append((np.append(-(nrm @ block), 1.0), -fmin))
            t1 = np.cross(nrm, [1.0, 0.0, 0.0] if abs(nrm[0]) < 0.9 else [0.0, 1.0, 0.0])
            t1 /= np.linalg.norm(t1)
            t2 = np.cross(nrm, t1)
            socs.append([(np.append(np.zeros(r), 1.0), fmax)] + [(np.append(-block[k], 0.0), 0.0) for k in range(3)])
            c = math.sqrt(1 + mu * mu)
            socs.append(
                [(np.append(-mu * (nrm @ block), c), 0.0), (np.append(-(t1 @ block), 0.0), 0.0), (np.append(-(t2 @ block), 0.0), 0.0)]
            )
            row += 3
        else:
            er = e[row]
            lin.append((np.append(-er, 1.0), -fmin))
            lin.append((np.append(er, 1.0), fmax))
            row += 1
    for a, bb in lin:
        a_rows.append(a)
        b.append(bb)
    cones.append(clarabel.NonnegativeConeT(len(lin)))
    for soc in socs:
        for a, bb in soc:
            a_rows.append(a)
            b.append(bb)
        cones.append(clarabel.SecondOrderConeT(len(soc)))
    q = np.zeros(n)
    q[-1] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(
        sparse.csc_matrix((n, n)), q, sparse.csc_matrix(np.array(a_rows)), np.array(b), cones, settings
    )
    sol = solver.solve()
    assert str(sol.status) in ("Solved", "SolverStatus.Solved"), sol.status
    return sol.x[-1]


@pytest.mark.parametrize("name", ["4cp01", "CubePos2_1", "7cp02"])
def test_margin_agrees_with_an_independent_socp(name, grasp_dicts):
    g = grasp_dicts[name]
    nc = len(g["points"])
    combos = _core.list_combinations("bf", nc)
    checked = 0
    for states in combos[:: max(1, len(combos) // 40)]:
        ref = _independent_margin(g, states, 0.8, 1.0, 30.0)
        ours = _core.combination_quality(g, states, objective="margin")
        assert (ref is None) == (ours is None), states
        if ref is not None:
            assert ours == pytest.approx(ref, abs=1e-6, rel=1e-6), states
            checked += 1
    assert checked >= 5


def test_margin_pgr_scales_with_the_force_bounds(grasp_dicts):
    """Multiplying fmin and fmax by s multiplies the margin index by s (SPEC §4b is
    positively homogeneous in (fmin, fmax, t))."""
    g = dict(grasp_dicts["7cp02"])
    base = _core.combination_quality(g, "1212233", objective="margin")
    g.update(fmin=3.0, fmax=90.0)
    assert _core.combination_quality(g, "1212233", objective="margin") == pytest.approx(3 * base, rel=1e-6)
