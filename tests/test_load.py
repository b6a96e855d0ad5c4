"""The load on the object: an external wrench w (N, N·mm about the object
centre, world frame) or the weight of a mass; SPEC §3 step 6: the reachable forces are
λ = λ0 + E y with λ0 = −Kc Gcᵀ A⁻¹ w, which balances the load, Gc λ0 = −w."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import HELD, assert_one_error_line, held_grasp_row, run_pgr, write_grasps

from pgr_cli import _core, vocabulary
from pgr_cli.schema import GRASP_SCHEMA, row_to_grasp

REPO = Path(__file__).resolve().parents[1]
G = np.array(vocabulary.DEFAULT_GRAVITY)


def _skew(d: np.ndarray) -> np.ndarray:
    return np.array([[0, -d[2], d[1]], [d[2], 0, -d[0]], [-d[1], d[0], 0]])


def _gc(grasp: dict, states: str, compat: bool) -> np.ndarray:
    """Gc (6 x m) of a combination, built from the SPEC §3 definitions."""
    cols = []
    for i, s in enumerate(states):
        gi = np.vstack([np.eye(3), _skew(grasp["points"][i] - grasp["center"])])
        if s == "1":
            cols.append(gi)
        elif s == "2":
            v = np.array([0.0, 0.0, 1.0]) if compat else grasp["normals"][i]
            cols.append((gi @ v)[:, None])
    return np.hstack(cols)


def _grasp(example: str, wrench: np.ndarray | None = None) -> dict:
    g = row_to_grasp(held_grasp_row("g", example))
    if wrench is not None:
        g["wrench"] = np.asarray(wrench, dtype=float)
    return g


@pytest.mark.parametrize("compat", [False, True])
def test_lambda0_balances_the_load(compat: bool) -> None:
    """Gc λ0 = −w to 1e-9 (relative to |w|) for random admissible combinations and wrenches."""
    rng = np.random.default_rng(7)
    checked = 0
    for example in HELD:
        nc = len(_grasp(example)["points"])
        for states in rng.choice(_core.list_combinations("bf", nc), 25, replace=False):
            w = np.r_[rng.normal(0, 5, 3), rng.normal(0, 300, 3)]
            g = _grasp(example, w)
            basis = _core.combination_basis(g, states, compat=compat)
            if basis is None:
                continue
            lam0, _ = basis
            np.testing.assert_allclose(_gc(g, states, compat) @ lam0, -w, atol=1e-9 * np.linalg.norm(w))
            checked += 1
    assert checked >= 40


def test_lambda0_against_an_independent_formula(data_file) -> None:
    """On the 132 Vizzy grasps (all-state-1 combination, a weight with a moment): the core's λ0
    equals numpy's −Kc Gcᵀ A⁻¹ w to 1e-9 relative; every grasp whose Gc has rank 6 is compared."""
    from pgr_cli.syngrasp import find_mat_files, mat_to_row

    w = np.r_[0.3 * G, [120.0, -80.0, 40.0]]
    compared = full_rank = 0
    for path in find_mat_files([data_file("grasps")]):
        g = row_to_grasp(mat_to_row(path))
        g["wrench"] = w
        nc = len(g["points"])
        gc = _gc(g, "1" * nc, False)
        kc = np.repeat(g.get("kc", np.ones(nc)), 3)
        a = gc @ np.diag(kc) @ gc.T
        if np.linalg.matrix_rank(gc) < 6:
            assert _core.combination_basis(g, "1" * nc) is None
            continue
        full_rank += 1
        lam0, _ = _core.combination_basis(g, "1" * nc)
        ours = -np.diag(kc) @ gc.T @ np.linalg.solve(a, w)
        np.testing.assert_allclose(lam0, ours, rtol=1e-9, atol=1e-9 * np.abs(ours).max())
        compared += 1
    assert compared == full_rank and compared >= 100


def _pgr(path: Path, *options: object) -> list[float]:
    out = path.with_name(path.stem + "_r.parquet")
    proc = run_pgr("evaluate", path, "-o", out, "-H", "bf", *options)
    assert proc.returncode == 0, proc.stderr
    return pq.read_table(out)["pgr"].to_pylist()


def test_a_zero_load_changes_nothing(tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [held_grasp_row(e, e) for e in HELD])
    assert _pgr(grasps) == _pgr(grasps, "--wrench", "0,0,0,0,0,0") == _pgr(grasps, "--mass", 0)


def test_mass_wrench_option_and_column_agree(tmp_path: Path) -> None:
    """``--mass m`` = ``--wrench`` (m g, 0) = the rows' own ``wrench`` column, bit for bit; a
    load changes PGR (it reaches the computation)."""
    m = 0.35
    w = np.r_[m * G, 0, 0, 0]
    plain = write_grasps(tmp_path / "p.parquet", [held_grasp_row(e, e) for e in HELD])
    loaded = write_grasps(tmp_path / "l.parquet", [held_grasp_row(e, e, wrench=w.tolist()) for e in HELD])
    by_mass = _pgr(plain, "--mass", m)
    assert by_mass == _pgr(plain, "--wrench", ",".join(repr(float(v)) for v in w)) == _pgr(loaded)
    assert by_mass != _pgr(plain)
    assert _core.weight_wrench(m) == pytest.approx(w.tolist(), rel=0, abs=0)
    heavier = _pgr(plain, "--mass", 2.0, "--gravity", "0,0,-9.81")
    assert heavier != by_mass


def _about_z(grasp: dict, angle: float) -> tuple[dict, np.ndarray]:
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    g = dict(grasp)
    nc, nq = len(grasp["points"]), grasp["jacobian"].shape[1]
    g["points"] = np.ascontiguousarray(grasp["points"] @ rot.T)
    g["normals"] = np.ascontiguousarray(grasp["normals"] @ rot.T)
    g["center"] = rot @ grasp["center"]
    g["jacobian"] = np.ascontiguousarray(np.einsum("ab,ibq->iaq", rot, grasp["jacobian"].reshape(nc, 3, nq)).reshape(3 * nc, nq))
    w = grasp["wrench"]
    g["wrench"] = np.r_[rot @ w[:3], rot @ w[3:]]
    return g, rot


@pytest.mark.parametrize("angle", [0.3, -1.2, 2.5])
def test_rotating_grasp_and_load_together_leaves_pgr(angle: float) -> None:
    """A rotation about world z of the whole grasp and of its wrench leaves PGR unchanged (both
    objectives; up to rounding)."""
    for example in HELD[:3]:
        g = _grasp(example, np.r_[0.2 * G, 50.0, -30.0, 10.0])
        moved, _ = _about_z(g, angle)
        for objective in vocabulary.OBJECTIVES:
            a, b = (_core.evaluate([x], ["bf"], objective=objective) for x in (g, moved))
            assert b["pgr"][0] == pytest.approx(a["pgr"][0], rel=1e-9, abs=1e-9), (example, objective)


def test_executed_grasps_carry_the_weight(tmp_path: Path) -> None:
    """``mass_kg`` (and a centre-of-mass offset, object frame) in a grasp config: each written
    row's wrench is (m g, R r × m g), and evaluating it equals ``--mass`` on the unloaded rows
    when the offset is 0."""
    base = (REPO / "grasps" / "example.yaml").read_text().replace("hands/vizzy.yaml", str(REPO / "grasps" / "hands" / "vizzy.yaml"))
    plain_cfg, loaded_cfg, offset_cfg = tmp_path / "a.yaml", tmp_path / "b.yaml", tmp_path / "c.yaml"
    plain_cfg.write_text(base)
    loaded_cfg.write_text(base + "mass_kg: 0.4\n")
    offset_cfg.write_text(base + "mass_kg: 0.4\ncom_offset_mm: [5, 0, 0]\n")
    for cfg in (plain_cfg, loaded_cfg, offset_cfg):
        proc = run_pgr("grasp", cfg, "-o", cfg.with_suffix(".parquet"))
        assert proc.returncode == 0, proc.stderr
    plain, loaded, offset = (pq.read_table(c.with_suffix(".parquet")) for c in (plain_cfg, loaded_cfg, offset_cfg))
    assert plain["wrench"].null_count == plain.num_rows
    f = 0.4 * G
    for row in loaded["wrench"].to_pylist():
        assert row == pytest.approx(list(f) + [0, 0, 0], abs=1e-12)
    # the yawed cubes: the offset turns with the object
    for pose, row in zip(pq.read_table(offset_cfg.with_suffix(".parquet"))["grasp_id"].to_pylist(), offset["wrench"].to_pylist()):
        yaw = {"cube-yaw5": 5.0, "cube-yaw10": 10.0}.get(pose, 0.0)
        r = 5.0 * np.array([math.cos(math.radians(yaw)), math.sin(math.radians(yaw)), 0.0])
        assert row == pytest.approx(list(f) + list(np.cross(r, f)), abs=1e-9), pose
    assert _pgr(loaded_cfg.with_suffix(".parquet")) == _pgr(plain_cfg.with_suffix(".parquet"), "--mass", 0.4)


def test_a_weighed_pose_grid_cell_is_the_loaded_grasp(tmp_path: Path) -> None:
    """``mass_kg`` in a posegrid config: the cell's PGR is that of its executed grasp with the
    weight (the same grasp ``pgr grasp`` writes with that mass)."""
    vizzy = str(REPO / "grasps" / "hands" / "vizzy.yaml")
    grid = tmp_path / "grid.yaml"
    grid.write_text(
        f"hand: {vizzy}\nobject: {{type: cube, dims: [60, 60, 60]}}\ngrid: {{x: {{start: 71, stop: 71, step: 1}}, "
        "y: {start: -5, stop: -5, step: 1}, z: 30.5}\ncompat: syngrasp\nmass_kg: 0.5\nvariation: {kmax: 1}\n"
    )
    pose = tmp_path / "pose.yaml"
    pose.write_text(f"hand: {vizzy}\nobject: {{type: cube, dims: [60, 60, 60]}}\nmass_kg: 0.5\nposes:\n  - {{id: c, center: [71, -5, 30.5]}}\n")
    assert run_pgr("posegrid", grid, "-o", tmp_path / "g.parquet").returncode == 0
    assert run_pgr("grasp", pose, "-o", tmp_path / "p.parquet").returncode == 0
    cell = pq.read_table(tmp_path / "g.parquet")["pgr"][0].as_py()
    assert cell == _pgr(tmp_path / "p.parquet", "--compat", "syngrasp")[0]
    unloaded = _core.evaluate([row_to_grasp(pq.read_table(tmp_path / "p.parquet").drop_columns(["wrench"]).to_pylist()[0])], ["bf"], compat=True)
    assert cell != unloaded["pgr"][0]


@pytest.mark.parametrize(
    "args, needles",
    [
        (("--wrench", "1,2,3"), ("--wrench", "six finite numbers")),
        (("--wrench", "1,2,3,4,5,nan"), ("--wrench", "six finite numbers")),
        (("--wrench", "1,2,x,4,5,6"), ("--wrench", "comma-separated numbers")),
        (("--mass", "-1"), ("--mass", "-1 (a mass is finite and >= 0)")),
        (("--mass", "inf"), ("--mass", "inf (a mass is finite and >= 0)")),
        (("--mass", "1", "--wrench", "0,0,0,0,0,0"), ("--wrench", "not both")),
        (("--mass", "1", "--gravity", "0,-9.81"), ("--gravity", "three numbers")),
        (("--mass", "1", "--gravity", "0,0,inf"), ("--gravity", "three finite components")),
    ],
)
def test_bad_loads_are_one_line(tmp_path: Path, args: tuple[str, ...], needles: tuple[str, ...]) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [held_grasp_row("g")])
    out = tmp_path / "r.parquet"
    proc = run_pgr("evaluate", grasps, "-o", out, *args)
    assert_one_error_line(proc.returncode, proc.stderr, *needles)
    assert not out.exists()


@pytest.mark.parametrize(
    "line, key", [("mass_kg: -0.5\n", "mass_kg"), ("mass_kg: 1\ngravity: [0, .nan, 1]\n", "gravity"), ("mass_kg: 1\ncom_offset_mm: [1, 2]\n", "com_offset_mm")]
)
def test_bad_weights_in_configs_are_one_line(tmp_path: Path, line: str, key: str) -> None:
    base = (REPO / "grasps" / "example.yaml").read_text().replace("hands/vizzy.yaml", str(REPO / "grasps" / "hands" / "vizzy.yaml"))
    cfg = tmp_path / "g.yaml"
    cfg.write_text(base + line)
    out = tmp_path / "g.parquet"
    proc = run_pgr("grasp", cfg, "-o", out)
    assert_one_error_line(proc.returncode, proc.stderr, "g.yaml", key)
    assert not out.exists()


def test_the_wrench_column_of_a_grasp_file() -> None:
    assert GRASP_SCHEMA.field("wrench").type == pa.list_(pa.float64())


# --- the largest mass a grasp holds (--max-mass) and the load curve ---------------------------


@pytest.fixture(scope="module")
def examples_max_mass(tmp_path_factory) -> tuple[Path, list[dict]]:
    d = tmp_path_factory.mktemp("maxmass")
    out = d / "mm.parquet"
    proc = run_pgr("evaluate", REPO / "grasps" / "example.parquet", "-H", "h2", "-H", "h3", "--max-mass", "-o", out)
    assert proc.returncode == 0, proc.stderr
    return d, pq.read_table(out).to_pylist()


def _margins_loaded(tmp_path: Path, masses: dict[str, float], heuristic: str) -> dict[str, float]:
    """The margin PGR of each example grasp loaded, through its own ``wrench`` column, with the
    weight of ``masses[grasp_id]`` (an independent path: no --max-mass, no --mass)."""
    t = pq.read_table(REPO / "grasps" / "example.parquet")
    assert t["wrench"].null_count == t.num_rows  # the examples carry no load of their own
    wrench = [[*(masses[g] * G).tolist(), 0.0, 0.0, 0.0] for g in t["grasp_id"].to_pylist()]
    src = tmp_path / "loaded.parquet"
    pq.write_table(t.set_column(t.column_names.index("wrench"), "wrench", pa.array(wrench, pa.list_(pa.float64()))), src)
    out = tmp_path / "loaded_r.parquet"
    proc = run_pgr("evaluate", src, "-H", heuristic, "--objective", "margin", "-o", out)
    assert proc.returncode == 0, proc.stderr
    return {r["grasp_id"]: r["pgr"] for r in pq.read_table(out).to_pylist()}


def test_just_below_the_max_mass_the_margin_holds_and_1g_above_it_fails(examples_max_mass, tmp_path: Path) -> None:
    """The constraints can be met (margin >= 0) at max_mass_kg and no longer 1 g above it."""
    _, rows = examples_max_mass
    for h in ("h2", "h3"):
        mine = {r["grasp_id"]: r["max_mass_kg"] for r in rows if r["heuristic"] == h}
        assert all(0.0 <= kg < 5.0 for kg in mine.values()) and sum(kg > 0.1 for kg in mine.values()) >= 3, mine
        at = _margins_loaded(tmp_path, mine, h)
        above = _margins_loaded(tmp_path, {g: kg + 0.001 for g, kg in mine.items()}, h)
        for gid in mine:
            assert at[gid] >= 0.0 and not above[gid] >= 0.0, (h, gid, mine[gid], at[gid], above[gid])


def test_max_mass_leaves_the_pgr_alone_and_a_superset_holds_at_least_as_much(examples_max_mass) -> None:
    _, rows = examples_max_mass
    plain = pq.read_table(REPO / "grasps" / "example.parquet")
    import pgr_cli

    ref = pgr_cli.evaluate(plain, heuristic=["h2", "h3"]).to_pylist()
    assert [r["pgr"] for r in rows] == [r["pgr"] for r in ref]
    assert all(r["max_mass_kg"] is None for r in ref)
    for h2, h3 in zip(rows[::2], rows[1::2]):
        assert h3["max_mass_kg"] >= h2["max_mass_kg"] - 0.001  # h2's set is part of h3's


def test_a_grasp_that_holds_the_cap_is_reported_at_it(tmp_path: Path) -> None:
    out = tmp_path / "cap.parquet"
    proc = run_pgr("evaluate", REPO / "grasps" / "example.parquet", "-H", "h3", "--max-mass", "--max-mass-cap", "0.05", "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert {r["max_mass_kg"] for r in pq.read_table(out).to_pylist()} == {0.05}


def test_the_load_curve_crosses_zero_at_the_max_mass(examples_max_mass, tmp_path: Path) -> None:
    from pgr_cli.api import Settings
    from pgr_cli.loadcurve import load_curve

    _, rows = examples_max_mass
    settings = Settings(heuristics=["h3"], objective="margin", max_mass=True)
    curve = load_curve(REPO / "grasps" / "example.parquet", ["cube-83-5", "cube50"], settings, to=1.2, points=25)
    want = {r["grasp_id"]: r["max_mass_kg"] for r in rows if r["heuristic"] == "h3"}
    for gid, pgr in curve.pgr.items():
        assert curve.max_mass[gid] == want[gid]
        assert np.all(pgr[curve.masses <= want[gid]] >= 0) and np.all(pgr[curve.masses > want[gid] + 0.001] < 0)
    png = tmp_path / "curve.png"
    proc = run_pgr("load-curve", REPO / "grasps" / "example.parquet", "-g", "cube50", "-H", "h3", "-o", png)
    assert proc.returncode == 0, proc.stderr
    assert png.stat().st_size > 10_000 and "cube50: holds" in proc.stdout


@pytest.mark.parametrize(
    "args, needle",
    [
        (("--max-mass", "--mass", "0.2"), "--mass"),
        (("--max-mass", "--gravity", "0,0,0"), "--gravity"),
        (("--max-mass", "--max-mass-cap", "0"), "--max-mass-cap"),
        (("--max-mass", "--max-mass-cap", "nan"), "--max-mass-cap"),
    ],
)
def test_bad_max_mass_options_are_one_line(tmp_path: Path, args: tuple[str, ...], needle: str) -> None:
    out = tmp_path / "r.parquet"
    proc = run_pgr("evaluate", REPO / "grasps" / "example.parquet", *args, "-o", out)
    assert_one_error_line(proc.returncode, proc.stderr, needle)
    assert not out.exists()


@pytest.mark.parametrize(
    "args, needle", [(("-g", "nosuch"), "nosuch"), (("-g", "cube50", "--points", "1"), "--points"), (("-g", "cube50", "--to", "-1"), "--to")]
)
def test_bad_load_curves_are_one_line(tmp_path: Path, args: tuple[str, ...], needle: str) -> None:
    out = tmp_path / "c.png"
    proc = run_pgr("load-curve", REPO / "grasps" / "example.parquet", *args, "-o", out)
    assert_one_error_line(proc.returncode, proc.stderr, needle)
    assert not out.exists()


@pytest.mark.parametrize("chosen", ["bad", "good"])
def test_load_curve_checks_the_whole_file_and_names_the_row_in_it(tmp_path: Path, chosen: str) -> None:
    """A bad row is refused as evaluate refuses it, named by the file and its row in the file,
    whether or not it is one of the grasps plotted."""
    grasps = write_grasps(tmp_path / "g.parquet", [held_grasp_row("good"), held_grasp_row("other", "cube50"), held_grasp_row("bad", mu=math.nan)])
    before = grasps.read_bytes()
    out = tmp_path / "c.png"
    proc = run_pgr("load-curve", grasps, "-g", chosen, "-H", "h4", "--points", "2", "-o", out)
    line = assert_one_error_line(proc.returncode, proc.stderr, f"{grasps}: row 2 (grasp 'bad'): field 'mu': ")
    assert "<table>" not in line
    assert proc.stdout == "" and not out.exists() and grasps.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.parquet"]


def test_load_curve_refusals_of_the_core_name_the_row_in_the_file() -> None:
    """What the core refuses for a plotted grasp (here h2 with kg above its contacts) names its
    row in the file, not in the plotted subset."""
    from pgr_cli.api import Settings
    from pgr_cli.errors import InputError
    from pgr_cli.loadcurve import load_curve

    with pytest.raises(InputError) as e:
        load_curve(REPO / "grasps" / "example.parquet", ["cube-80-25"], Settings(heuristics=["h2"], kg=6, max_mass=True), points=2)
    assert str(e.value).startswith(f"{REPO / 'grasps' / 'example.parquet'}: row 2 (grasp 'cube-80-25'): field 'kg': "), str(e.value)


def test_each_point_of_the_load_curve_is_evaluate_at_its_mass(tmp_path: Path) -> None:
    """Every point of ``load_curve`` is the PGR ``pgr evaluate --mass m`` gives at that mass (the
    unloaded point: ``evaluate`` without a mass), bit for bit (the same core evaluation of the
    same rows; measured agreement: exact), so a curve drawn at masses 1 % off fails (the PGR
    of these grasps moves by far more than the tolerance, 1e-12 relative, per 1 % of mass)."""
    from pgr_cli.api import Settings
    from pgr_cli.loadcurve import load_curve

    ids = ["cube-83-5", "cube50"]
    curve = load_curve(REPO / "grasps" / "example.parquet", ids, Settings(heuristics=["h3"], compat=True), to=1.5, points=3)
    assert curve.masses.tolist() == [0.0, 0.75, 1.5]
    for k, m in enumerate(curve.masses):
        out = tmp_path / f"m{k}.parquet"
        proc = run_pgr(
            "evaluate", REPO / "grasps" / "example.parquet", "-H", "h3", "--compat", "syngrasp", *(("--mass", repr(float(m))) if m > 0 else ()), "-o", out
        )
        assert proc.returncode == 0, proc.stderr
        want = {r["grasp_id"]: r["pgr"] for r in pq.read_table(out).to_pylist()}
        for gid in ids:
            assert curve.pgr[gid][k] == pytest.approx(want[gid], rel=1e-12, abs=0), (gid, m)
    for gid in ids:  # the load matters: a 1 % heavier object moves the PGR past the tolerance
        assert abs(curve.pgr[gid][2] / curve.pgr[gid][0] - 1) > 1e-3, gid
