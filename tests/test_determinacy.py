"""When a combination's quality is numerically determined (docs/method.md §3, §4a).

A combination of rank 6 whose scaled A = Gc Kc Gcᵀ has its smallest eigenvalue λ at most
``DETERMINED_TOL`` (1e-8) is not determined: its quality amplifies rounding ~ε/λ, so a grasp
moved by a metre changes it (and can change the arg-max). It counts as inadmissible, in
``n_undetermined``. These tests measure λ with numpy (an implementation of the scaled
eigenvalue independent of the core's inverse iteration) and check that:

* the core counts as undetermined exactly the combinations numpy puts in (1e-12, 1e-8] on the
  132 reference grasps (6 in the default frame, 42 in SynGrasp's), and every reference arg-max
  lies far above the bound (so no reference value depends on the rule);
* the example grasp whose optimum used to be amplified rounding (gripper3 closing on the
  upright cylinder, SynGrasp's procedure) is now translation invariant;
* executed grasps of URDF hands (Allegro, gripper3) give the same PGR, arg-max and counts after
  a translation and rotation of the whole grasp, at the measured agreement;
* ``pgr learn`` leaves out the grasps whose PGR is below the feasibility floor.
"""

from __future__ import annotations

import csv
import itertools
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml
from scipy.spatial.transform import Rotation

from pgr_cli import _core
from pgr_cli.api import evaluate
from pgr_cli.config import load_grasp_config
from pgr_cli.grasping import grasp_table
from pgr_cli.schema import row_to_grasp

REPO = Path(__file__).resolve().parents[1]

RANK_TOL, DETERMINED_TOL = 1e-12, 1e-8  # rust/src/quasistatic/range.rs
FLOOR = _core.defaults()["syngrasp_feasible_floor"]
# Moved grasps agree with the originals to 5.7e-11 relative (measured: 60 executed Allegro grasps,
# the gripper3 examples, BF and H4, three rigid motions up to 2 m); 1e-9 keeps a margin and fails
# at a 0.5 % difference.
MOVED_REL = 1e-9


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def scaled_lambda_min(row: dict, compat: bool) -> tuple[np.ndarray, np.ndarray]:
    """Every BF combination of a grasp row (odometer order, states 0/1/2 for 1/2/3) and the
    smallest eigenvalue of the unit-diagonal scaling of its A (0 for fewer than 6 components or
    a row of A that is rounding noise, as the core's structural check)."""
    p, n, o = np.array(row["points"]), np.array(row["normals"]), np.array(row["center"])
    nc = len(p)
    kc = np.array(row["kc"]) if row.get("kc") is not None else np.ones(nc)
    share = np.zeros((nc, 2, 6, 6))
    for i in range(nc):
        g = np.vstack([np.eye(3), _skew(p[i] - o)])
        share[i, 0] = kc[i] * g @ g.T
        d = g @ (np.array([0.0, 0.0, 1.0]) if compat else n[i])
        share[i, 1] = kc[i] * np.outer(d, d)
    combos = np.array(list(itertools.product(range(3), repeat=nc)))
    a = np.zeros((len(combos), 6, 6))
    for i in range(nc):
        kept = combos[:, i] < 2
        a[kept] += share[i, combos[kept, i]]
    m = ((combos == 0) * 3 + (combos == 1)).sum(axis=1)
    d = np.einsum("kii->ki", a)
    noise = (d <= 1e-24 * d.max(axis=1, keepdims=True)).any(axis=1)
    root = np.sqrt(np.where(d > 0, d, 1.0))
    lam = np.linalg.eigvalsh(a / root[:, :, None] / root[:, None, :])[:, 0]
    lam[noise | (m < 6)] = 0.0
    return combos, lam


def _index(states: str) -> int:
    return int("".join(str(int(c) - 1) for c in states), 3)


@pytest.mark.parametrize("compat", [False, True], ids=["default", "syngrasp"])
def test_the_core_leaves_out_the_combinations_numpy_finds_undetermined(vizzy_table: pa.Table, compat: bool) -> None:
    rows = vizzy_table.to_pylist()
    results = evaluate(vizzy_table, heuristic="bf", compat=compat).to_pylist()
    total = 0
    for row, r in zip(rows, results):
        _, lam = scaled_lambda_min(row, compat)
        # within 1 % of a bound the core's estimate (three steps of inverse iteration, which can
        # only overestimate λ) may decide the other way (the data has two such at 0.34 %)
        at_bound = (np.abs(lam / RANK_TOL - 1) < 0.01) | (np.abs(lam / DETERMINED_TOL - 1) < 0.01)
        inside = (lam > RANK_TOL) & (lam <= DETERMINED_TOL) & ~at_bound
        above = (lam > DETERMINED_TOL) & ~at_bound
        assert 0 <= r["n_undetermined"] - int(inside.sum()) <= int(at_bound.sum()), row["grasp_id"]
        assert 0 <= r["n_admissible"] - int(above.sum()) <= int(at_bound.sum()), row["grasp_id"]
        assert r["n_undetermined"] + r["n_admissible"] == int((inside | above | (at_bound & (lam > RANK_TOL))).sum()), row["grasp_id"]
        total += r["n_undetermined"]
    assert total == (42 if compat else 6)


def test_every_reference_arg_max_is_far_above_the_determinacy_bound(vizzy_table: pa.Table, data_dir: Path) -> None:
    """The reference arg-maxima (reference_visible.csv, SynGrasp's frame) and the program's
    default-frame BF arg-maxima of the 132 grasps have λ ≥ 0.02 and ≥ 1e-4: the bound 1e-8
    cannot move a reference value."""
    by_id = {r["grasp_id"]: r for r in vizzy_table.to_pylist()}
    with open(data_dir / "reference_visible.csv", newline="") as f:
        reference = list(csv.DictReader(f))
    lams = []
    for ref in reference:
        row = by_id[ref["grasp"]]
        _, lam = scaled_lambda_min(row, compat=True)
        for h in ("bf", "h2", "h3", "h4"):
            states = ref[f"{h}_states"]
            if ref[f"{h}_stale"] == "1" or float(ref[h]) == 0.0 or len(states) != len(row["points"]):
                continue
            lams.append(lam[_index(states)])
    assert len(lams) > 200 and min(lams) > 0.02, (len(lams), min(lams))
    default = evaluate(vizzy_table, heuristic="bf").to_pylist()
    worst = min(scaled_lambda_min(by_id[r["grasp_id"]], compat=False)[1][_index(r["best_states"])] for r in default if r["best_states"])
    assert worst > 1e-4, worst


def _moved(table: pa.Table, rotation: np.ndarray, offset: np.ndarray) -> pa.Table:
    """The grasps of ``table`` moved rigidly: x -> R x + offset (points, centre), R on normals,
    Jacobian blocks and the wrench."""
    rows = table.to_pylist()
    for r in rows:
        nc = len(r["points"])
        r["points"] = (np.array(r["points"]) @ rotation.T + offset).tolist()
        r["normals"] = (np.array(r["normals"]) @ rotation.T).tolist()
        r["center"] = (rotation @ np.array(r["center"]) + offset).tolist()
        j = np.array(r["jacobian"])
        r["jacobian"] = np.vstack([rotation @ j[3 * i : 3 * i + 3] for i in range(nc)]).tolist()
        if r["wrench"] is not None:
            w = np.array(r["wrench"])
            r["wrench"] = np.concatenate([rotation @ w[:3], rotation @ w[3:]]).tolist()
    return pa.Table.from_pylist(rows, schema=table.schema)


MOTIONS = [
    (np.eye(3), np.array([1000.0, -700.0, 300.0])),
    (Rotation.from_euler("xyz", [30, -50, 70], degrees=True).as_matrix(), np.zeros(3)),
    (Rotation.from_euler("zyx", [123, 17, -81], degrees=True).as_matrix(), np.array([-2000.0, 500.0, 1000.0])),
]


def assert_invariant(table: pa.Table, compat: bool = False, motions=MOTIONS) -> int:
    """BF and H4 of the grasps and of their moved copies: the same PGR (MOVED_REL), counts and
    arg-max, or an arg-max that ties with it (the same quality to MOVED_REL: a symmetric grasp,
    where rounding picks one of two equal optima). Returns the number of rows compared."""
    before = evaluate(table, heuristic=["bf", "h4"], compat=compat).to_pylist()
    compared = 0
    for rotation, offset in motions:
        moved = _moved(table, rotation, offset)
        grasps = {r["grasp_id"]: row_to_grasp(r) for r in moved.to_pylist()}
        for a, b in zip(before, evaluate(moved, heuristic=["bf", "h4"], compat=compat).to_pylist()):
            where = (a["grasp_id"], a["heuristic"], offset.tolist())
            assert (a["n_admissible"], a["n_undetermined"]) == (b["n_admissible"], b["n_undetermined"]), where
            assert abs(a["pgr"] - b["pgr"]) <= MOVED_REL * abs(a["pgr"]), (where, a["pgr"], b["pgr"])
            if a["best_states"] != b["best_states"]:
                tied = _core.combination_quality(grasps[a["grasp_id"]], a["best_states"], compat=compat)
                assert tied is not None and abs(tied - b["pgr"]) <= MOVED_REL * b["pgr"], (where, a["best_states"], b["best_states"])
            compared += 1
    return compared


def _executed(tmp_path: Path, config: str, hand_files: dict[str, str]) -> pa.Table:
    """The grasps of a ``pgr grasp`` config (written with its hand files into ``tmp_path``)."""
    for name, text in hand_files.items():
        (tmp_path / name).write_text(text)
    cfg = tmp_path / "grasps.yaml"
    cfg.write_text(config)
    return grasp_table(*load_grasp_config(cfg))


def test_the_cylinder_grasp_of_the_reference_procedure_is_translation_invariant(tmp_path: Path) -> None:
    """gripper3 closed by SynGrasp's procedure on the upright cylinder of grasps/urdf_example.yaml:
    three contacts at one height, whose combinations with a sliding contact have λ ~ 1e-11. They
    used to be scored (PGR 44.2943 at '211', 44.2952 at '112' a metre away); they are now
    undetermined, and the PGR is that of '111' wherever the grasp is."""
    shutil.copy(REPO / "grasps" / "hands" / "gripper3.urdf", tmp_path)
    hand = (REPO / "grasps" / "hands" / "gripper3.yaml").read_text().replace("closing: {palm: true}", "closing: {palm: true, detection: reference}")
    table = _executed(
        tmp_path,
        "hand: gripper3.yaml\nobject: {type: cylinder, radius: 22, height: 80}\nposes:\n  - {id: cylinder, center: [0, 0, 45]}\n",
        {"gripper3.yaml": hand},
    )
    row = table.to_pylist()[0]
    combos, lam = scaled_lambda_min(row, compat=False)
    undetermined = {"".join(str(s + 1) for s in c) for c, v in zip(combos, lam) if RANK_TOL < v <= DETERMINED_TOL}
    assert undetermined == {"211", "121", "112"}
    r = evaluate(table, heuristic="bf").to_pylist()[0]
    assert (r["best_states"], r["n_undetermined"], r["n_admissible"]) == ("111", 3, 1)
    for offset in ([1000.0, 0.0, 0.0], [0.0, -1000.0, 1000.0], [3000.0, 2000.0, -1000.0]):
        m = evaluate(_moved(table, np.eye(3), np.array(offset)), heuristic="bf").to_pylist()[0]
        assert m["best_states"] == "111" and abs(m["pgr"] - r["pgr"]) <= MOVED_REL * r["pgr"], (offset, m["pgr"], r["pgr"])
    assert assert_invariant(table) == 6


ALLEGRO_POSES = [
    f"  - {{id: p{k}, center: [{x}, 0, {z}], object: {obj}}}\n"
    for k, (x, z, obj) in enumerate(
        (x, z, obj)
        for x in (50, 62, 74)
        for z in (50, 70)
        for obj in (
            "{type: sphere, radius: 35}",
            "{type: sphere, radius: 40}",
            "{type: cylinder, radius: 30, height: 140, rpy_deg: [90, 0, 0]}",
            "{type: cube, dims: [50, 50, 50]}",
        )
    )
]


def test_executed_grasps_of_urdf_hands_are_invariant_under_rigid_motions(tmp_path: Path) -> None:
    """The Allegro hand of example-robot-data on spheres, cylinders and cubes (24 poses) and the
    shipped gripper3 examples (surface detection): BF and H4 under three rigid motions."""
    from test_closing import HANDS

    urdf, extra, _ = HANDS["allegro"]
    allegro = _executed(tmp_path, "hand: allegro.yaml\nposes:\n" + "".join(ALLEGRO_POSES), {"allegro.yaml": f"name: allegro\nurdf: {urdf}\n{extra}"})
    assert allegro.num_rows == 24
    assert assert_invariant(allegro) == 3 * 2 * 24
    shutil.copy(REPO / "grasps" / "hands" / "gripper3.urdf", tmp_path)
    shutil.copy(REPO / "grasps" / "hands" / "gripper3.yaml", tmp_path)
    example = (REPO / "grasps" / "urdf_example.yaml").read_text().replace("hands/gripper3.yaml", "gripper3.yaml")
    gripper = _executed(tmp_path, example, {})
    assert assert_invariant(gripper) == 3 * 2 * gripper.num_rows
    # translations keep SynGrasp's frame too (its world z is not rotated)
    assert assert_invariant(gripper, compat=True, motions=MOTIONS[:1]) == 2 * gripper.num_rows


def test_learn_leaves_out_the_grasps_below_the_feasibility_floor(tmp_path: Path, pgr) -> None:
    """BF rows whose PGR is below 2k²/3 (no combination keeps every constraint) are not optima
    to learn from; they are counted apart from the PGR-0 rows."""
    assert FLOOR == pytest.approx(2 * 1e-3**2 / 3, rel=1e-15)
    table = _executed(tmp_path, "hand: allegro.yaml\nposes:\n" + "".join(ALLEGRO_POSES), {"allegro.yaml": _allegro_hand()})
    grasps = tmp_path / "grasps.parquet"
    pq.write_table(table, grasps)
    code, _, err = pgr("evaluate", grasps, "-H", "bf", "--pattern-profile", "-o", tmp_path / "bf.parquet")
    assert code == 0, err
    bf = pq.read_table(tmp_path / "bf.parquet").to_pylist()
    below = [r for r in bf if 0 < r["pgr"] < FLOOR]
    zero = [r for r in bf if r["pgr"] == 0]
    assert below and len(below) + len(zero) < len(bf), (len(below), len(zero))
    assert max(r["pgr"] for r in below) < 1e-9 < 1 < min(r["pgr"] for r in bf if r["pgr"] >= FLOOR)  # a wide gap
    code, out, err = pgr("learn", tmp_path / "bf.parquet", "-o", tmp_path / "h.yaml", "--folds", "0")
    assert code == 0, err
    assert f"learned from {len(bf) - len(below) - len(zero)} bf optima" in out
    assert f"({len(zero)} grasps with PGR 0 and {len(below)} below the feasibility floor 6.7e-07 left out: no combination holds their object)" in out
    training = yaml.safe_load((tmp_path / "h.yaml").read_text())["training"]
    assert (training["grasps"], training["skipped_pgr0"], training["skipped_infeasible"]) == (len(bf) - len(below) - len(zero), len(zero), len(below))
    # every row below the floor: nothing to learn from, one line
    pq.write_table(pa.Table.from_pylist(below, schema=pq.read_schema(tmp_path / "bf.parquet")), tmp_path / "below.parquet")
    code, out, err = pgr("learn", tmp_path / "below.parquet", "-o", tmp_path / "none.yaml")
    assert code == 2 and "none of the" in err and "holds its object" in err and not (tmp_path / "none.yaml").exists()


def _allegro_hand() -> str:
    from test_closing import HANDS

    urdf, extra, _ = HANDS["allegro"]
    return f"name: allegro\nurdf: {urdf}\n{extra}"
