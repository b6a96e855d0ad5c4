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
import pyarrow.csv as pa_csv
import pytest
from helpers import spec_count

import pgr_cli
from pgr_cli import _core
from pgr_cli.compare import compare
from pgr_cli.schema import row_to_grasp

HEURISTICS = ["bf", "h1", "h2", "h3", "h4"]
N_GRASPS = 132  # the vizzy_table fixture (conftest.py) holds them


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


# reference_visible.csv gives PGR rounded to 6 decimals: |error| <= 5e-7, i.e. <= 1e-5 relative
# for every value >= 0.05 (the smallest non-zero value is 0.036942; the worst measured
# agreement is 7.8e-6 there, from the rounding). A reference 0 is any value below 5e-7.
REF_REL = 1e-5
REF_ZERO = 5e-7


def agrees(ours: float, ref: float, rel: float = REF_REL, zero: float = REF_ZERO) -> bool:
    """``ours`` equals a rounded reference value: ``rel`` relative, or below ``zero`` where the
    reference is 0."""
    return abs(ours) < zero if ref == 0 else abs(ours - ref) <= rel * abs(ref)


def _non_stale_cells(path: Path) -> set[tuple[str, str]]:
    """(grasp, method) of every non-stale value, read by a different parser (pyarrow.csv)."""
    table = pa_csv.read_csv(path).to_pylist()
    return {(r["grasp"], h) for r in table for h in ("bf", "h2", "h3", "h4") if r[f"{h}_stale"] != 1}


def test_reference_table_is_reproduced(compat_results, data_file):
    """Every non-stale value of reference_visible.csv (BF, H2, H3, H4 over the visible grasps;
    SPEC §6) at REF_REL, and its arg-max states; exactly the ``*_stale`` values are left out."""
    path = data_file("reference_visible.csv")
    compared, mismatches = set(), []
    for row in read_csv(path):
        for h in ["bf", "h2", "h3", "h4"]:
            if row[f"{h}_stale"] == "1":
                continue
            ours = compat_results[(row["grasp"], h)]
            ref, ref_states = float(row[h]), row[f"{h}_states"]
            compared.add((row["grasp"], h))
            if not agrees(ours["pgr"], ref) or ours["best_states"] != ref_states:
                mismatches.append((row["grasp"], h, ours["pgr"], ours["best_states"], ref, ref_states))
    assert mismatches == []
    assert compared == _non_stale_cells(path)
    assert len(compared) == 255  # the figure of docs/guides/paper.md: 66 visible grasps x 4 methods, 9 of them stale


# SPEC §6 (and docs/method.md §6): on the files as they are, (mean % error vs BF, % equal to BF)
SECTION_6 = {"h2": (78.5, 6.1), "h3": (50.8, 9.8), "h4": (5.1, 91.7)}


def test_section_6_statistics(compat_results):
    """SPEC §6: on the files as they are, H2 78.5 / 6.1, H3 50.8 / 9.8, H4 5.1 / 91.7
    (mean % error vs BF / % of grasps equal to BF), regenerated through ``pgr compare``; the
    SPEC rounds to 1 decimal (one grasp is 0.76 % of 132, so the equal counts are exact)."""
    results = pa.Table.from_pylist(list(compat_results.values()))
    table = compare(results, baseline="bf").to_pylist()
    overall = {r["heuristic"]: r for r in table if r["n_contacts"] is None}
    assert all(overall[h]["n_grasps"] == N_GRASPS for h in HEURISTICS)
    for h, (err, equal) in SECTION_6.items():
        assert overall[h]["mean_error_pct"] == pytest.approx(err, abs=0.05), h
        assert overall[h]["equal_pct"] == pytest.approx(equal, abs=0.05), h


def test_heuristics_never_beat_bf(compat_results):
    grasps = {g for g, _ in compat_results}
    assert len(grasps) == N_GRASPS
    for g in grasps:
        bf = compat_results[(g, "bf")]["pgr"]
        for h in HEURISTICS[1:]:
            assert compat_results[(g, h)]["pgr"] <= bf, (g, h)


def test_counts_follow_the_spec_formulas(compat_results):
    """n_combinations = the closed forms of SPEC §5 (3^nc, C(nc,3), C(nc,3)·2^(nc−3),
    C(nc,2)·(C(nc−2,2)+C(nc−2,3))); h1 = 3^free with free <= nc."""
    assert {h for _, h in compat_results} == set(HEURISTICS)
    for (g, h), r in compat_results.items():
        nc, n = r["n_contacts"], r["n_combinations"]
        if h == "h1":
            assert n in {3**free for free in range(nc + 1)}, (g, n)
        else:
            assert n == spec_count(h, nc), (g, h, n)
        assert 0 <= r["n_admissible"] <= n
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


# combination_vectors.csv (SPEC §6, an independent implementation with a precise minimiser)
# prints 9 significant digits (<= 5e-9 relative). Measured worst relative agreement over all 486
# admissible values of each column: syngrasp_compat 9.6e-8, syngrasp_normal 1.3e-8 (both at
# values ~1e-12, where the minimum sits on the barrier's quadratic branch; 4.0e-9 for every value
# >= 1e-9), margin_normal 1.21e-8. The margin column is itself good to about 1.4e-8: at
# CubePos2_1 131313 it prints -0.110867132, while Clarabel at tolerances 1e-12 gives
# -0.1108671304335 and the program's settings (tolerances 1e-8, no equilibration)
# -0.1108671306586 (2.2e-10 from it); with Clarabel's default equilibration the program agreed
# with the table to 4.1e-9 only by being 1.5e-9 off the same way. No value is 0, so no absolute
# floor.
VECTOR_REL = {"syngrasp_compat": 2e-7, "syngrasp_normal": 5e-8, "margin_normal": 2e-8}


def test_combination_vectors(grasp_dicts, data_file):
    """Every BF combination of the debugging table: admissibility and quality of
    syngrasp_compat, syngrasp_normal (SynGrasp index) and margin_normal (SPEC §4b), every
    admissible value compared relatively."""
    path = data_file("combination_vectors.csv")
    rows = read_csv(path)
    bad, compared = [], {c: 0 for c in VECTOR_REL}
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
            compared[column] += 1
            if not abs(ours - float(ref)) <= VECTOR_REL[column] * abs(float(ref)):
                bad.append((row["grasp"], row["states"], column, ours, ref))
    assert bad == []
    table = pa_csv.read_csv(path)
    assert table.num_rows == sum(3 ** len(grasp_dicts[g]["points"]) for g in ("4cp01", "Sph1_11", "CubePos2_1"))  # every BF combination
    assert compared == {c: table.num_rows - table[c].null_count for c in VECTOR_REL}


def test_newton_and_clarabel_minimise_the_same_index(vizzy_table: pa.Table):
    """``--solver clarabel`` (the conic form of the SynGrasp minimum) agrees with Newton."""
    sample = vizzy_table.slice(0, 40)
    newton = pgr_cli.evaluate(sample, heuristic=["h4"], compat=True).to_pylist()
    conic = pgr_cli.evaluate(sample, heuristic=["h4"], compat=True, solver="clarabel").to_pylist()
    for a, b in zip(newton, conic):
        assert a["grasp_id"] == b["grasp_id"]
        assert b["pgr"] == pytest.approx(a["pgr"], rel=1e-8, abs=1e-12)  # measured: 1.8e-9 relative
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
            socs.append([(np.append(-mu * (nrm @ block), c), 0.0), (np.append(-(t1 @ block), 0.0), 0.0), (np.append(-(t2 @ block), 0.0), 0.0)])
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
    solver = clarabel.DefaultSolver(sparse.csc_matrix((n, n)), q, sparse.csc_matrix(np.array(a_rows)), np.array(b), cones, settings)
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
            assert ours == pytest.approx(ref, rel=1e-7), states  # measured: 1.4e-8 (two Clarabel solves)
            checked += 1
    assert checked >= 5


def test_margin_pgr_scales_with_the_force_bounds(grasp_dicts):
    """Multiplying fmin and fmax by s multiplies the margin index by s (SPEC §4b is
    positively homogeneous in (fmin, fmax, t))."""
    g = dict(grasp_dicts["7cp02"])
    base = _core.combination_quality(g, "1212233", objective="margin")
    g.update(fmin=3.0, fmax=90.0)
    assert _core.combination_quality(g, "1212233", objective="margin") == pytest.approx(3 * base, rel=1e-9)  # measured 2.8e-11
