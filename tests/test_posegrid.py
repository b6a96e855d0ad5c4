"""Grasp execution (SPEC §8) against the reference cube grasps, and the pose-variation grid
(SPEC §9) against the reference's visible cells and the seed's headline values."""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import scipy.io
from conftest import REPO

from pgr_cli import _core
from pgr_cli.config import load_hand

VIZZY = REPO / "grasps" / "hands" / "vizzy.yaml"
VIZZY_URDF = REPO / "grasps" / "hands" / "vizzy_urdf.yaml"
CUBE60 = REPO / "grasps" / "cube60.yaml"
CUBE = {"type": "cube", "dims": [60.0, 60.0, 60.0]}


@pytest.fixture(scope="module")
def hand(request):
    """The Vizzy hand: the DH file, or (parametrized by BOTH_FILES) a given hand file."""
    return load_hand(getattr(request, "param", VIZZY))


# The reference tests run through both files of the Vizzy hand: the DH file and the
# URDF plus its coupling tables and SPEC §7's base matrices (vizzy_urdf.yaml), at the same
# tolerances.
BOTH_FILES = pytest.mark.parametrize("hand", [VIZZY, VIZZY_URDF], ids=["dh", "urdf"], indirect=True)


def _load(path: Path):
    d = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    return d["hand"], d["obj"]


# Measured agreement with the 60 reference cube grasps: α 2.2e-5 (Cube4_7, thumb tip), points
# 5.3e-4 mm, normals 2e-16.
ALPHA_TOL, POINT_TOL_MM, NORMAL_TOL = 5e-5, 1e-3, 1e-12


@BOTH_FILES
def test_reexecution_reproduces_all_reference_cube_grasps(data_dir: Path, hand) -> None:
    """The 60 cube grasps (`Cube*.mat`, `CubePos*.mat`; not the top-level CubePos.mat) come
    from the reference closing procedure: same (finger, link) set, α, positions and normals
    within the tolerances above, rotated cubes included."""
    files = sorted((data_dir / "grasps").glob("Cube*.mat"))
    assert len(files) == 60
    objects, refs = [], []
    for path in files:
        h, o = _load(path)
        objects.append({"type": "cube", "dims": np.atleast_1d(o.dim).astype(float).tolist(), "matrix": np.asarray(o.Htr, dtype=float)})
        refs.append((np.atleast_2d(np.asarray(h.cp, dtype=float).T), np.asarray(o.normals, dtype=float).reshape(3, -1).T))
    runs = _core.execute_grasps(hand.core(), objects, hand.closing_core())
    bad = []
    for path, run, (ref, ref_normals) in zip(files, runs, refs):
        got = {(int(f), int(l)): (a, p, n) for f, l, a, p, n in zip(run["finger"], run["link"], run["alpha"], run["points"], run["normals"])}
        want = {(int(r[3]), int(r[4])): (r[5], r[:3], n) for r, n in zip(ref, ref_normals)}
        same = set(got) == set(want) and all(
            abs(got[k][0] - want[k][0]) <= ALPHA_TOL
            and np.max(np.abs(got[k][1] - want[k][1])) <= POINT_TOL_MM
            and np.max(np.abs(got[k][2] - want[k][2])) <= NORMAL_TOL
            for k in want
        )
        if not same:
            bad.append(path.name)
    assert not bad, f"{len(files) - len(bad)} of 60 reproduce; differ: {bad}"
    rotated = [o for o in objects if not np.allclose(o["matrix"][:3, :3], np.eye(3))]
    assert rotated, "the set includes rotated cubes"


def _visible(data_dir: Path) -> list[dict[str, str]]:
    with open(data_dir / "posegrid_reference_visible.csv") as f:
        return list(csv.DictReader(f))


def _pgr_only(hand, centers, heuristic="bf", compat=True):
    # psi beyond any PGR: every cell tolerates nothing, so only the cell's own grasp is scored
    return _core.posegrid(hand.core(), CUBE, np.asarray(centers, dtype=float), hand.closing_core(), {"psi": 1e9}, heuristic, compat=compat)


# posegrid_reference_visible.csv prints PGR to 4 decimals (<= 5e-5): <= 5e-6 relative at its
# smallest non-zero value (10.6882); measured worst 2.0e-6 at the 23 compared cells, and every
# reference 0 is below 1e-8 here.
GRID_REL, GRID_ZERO = 1e-5, 5e-5
# The five visible cells left out of the comparison, for one reason (checked by
# test_excluded_cells_have_the_thumb_on_a_side_face): the grasp that SPEC §8's closing executes
# there (the procedure that reproduces all 60 reference cube grasps) has its thumb tip on a side
# face of the cube (normal ±x or +y, not the bottom face's −z) and scores PGR ≈ 0, while the
# reference is higher. The reference's grasps at these cells are not in the data, so what the
# reference executed there cannot be checked.
EXCLUDED = {(83, -9), (68, -1), (74, -1), (77, -1), (80, -1)}


@BOTH_FILES
def test_posegrid_reference_visible_pgr(data_dir: Path, hand) -> None:
    """BF PGR (``--compat syngrasp``) of every visible reference cell but EXCLUDED."""
    rows = _visible(data_dir)
    assert len(rows) == 28
    grid = _pgr_only(hand, [(float(r["x_mm"]), float(r["y_mm"]), 30.5) for r in rows])
    differ = set()
    for r, p in zip(rows, grid["pgr"]):
        ref = float(r["pgr_bf"])
        if not (abs(p) < GRID_ZERO if ref == 0 else abs(p - ref) <= GRID_REL * ref):
            differ.add((int(r["x_mm"]), int(r["y_mm"])))
    assert differ == EXCLUDED


@BOTH_FILES
def test_excluded_cells_have_the_thumb_on_a_side_face(data_dir: Path, hand) -> None:
    """The reason EXCLUDED gives, at each of its cells: the executed thumb tip (finger 1, link 3)
    has a side-face normal (no z component), PGR is ~0, the reference above 10."""
    rows = {(int(r["x_mm"]), int(r["y_mm"])): float(r["pgr_bf"]) for r in _visible(data_dir)}
    cells = sorted(EXCLUDED)
    objects = []
    for x, y in cells:
        pose = np.eye(4)
        pose[:3, 3] = [x, y, 30.5]
        objects.append({**CUBE, "matrix": pose})
    runs = _core.execute_grasps(hand.core(), objects, hand.closing_core())
    grid = _pgr_only(hand, [(x, y, 30.5) for x, y in cells])
    for cell, run, pgr in zip(cells, runs, grid["pgr"]):
        thumb_tip = [n for f, l, n in zip(run["finger"], run["link"], run["normals"]) if (f, l) == (1, 3)]
        assert len(thumb_tip) == 1, cell
        assert abs(thumb_tip[0][2]) < 1e-12 and max(abs(thumb_tip[0][0]), abs(thumb_tip[0][1])) == pytest.approx(1.0), (cell, thumb_tip)
        assert pgr < 1e-6 and rows[cell] > 10, (cell, pgr, rows[cell])


@BOTH_FILES
def test_headline_cells(hand) -> None:
    """SPEC §9 (the paper, 2 decimals): PGR 49.56 at (83, −5), 40.22 at (71, −5)."""
    grid = _pgr_only(hand, [(83.0, -5.0, 30.5), (71.0, -5.0, 30.5)])
    np.testing.assert_allclose(grid["pgr"], [49.56, 40.22], rtol=0, atol=0.005)


# x/y intervals in mm (whole numbers: compared exactly), roll/pitch/yaw in rad (printed to 5
# decimals: within 5e-6; measured 3.7e-6); (reference column prefix + heuristic, tolerance)
WINDOW_COLUMNS = (
    ("pos_var_x_mm", "xpos_window_mm_", 0.0),
    ("pos_var_y_mm", "ypos_window_mm_", 0.0),
    ("roll_var_rad", "roll_window_rad_", 5e-6),
    ("pitch_var_rad", "pitch_window_rad_", 5e-6),
    ("yaw_var_rad", "yaw_window_rad_", 5e-6),
)


@pytest.mark.parametrize("heuristic", ["bf", "h2", "h3", "h4"])
def test_window_variant_against_reference(data_dir: Path, hand, heuristic: str, snapshot) -> None:
    """The window variant's intervals against posegrid_reference_visible.csv (SPEC §9). Where
    they differ is the program's own output, kept as a snapshot (cells and columns)."""
    rows = _visible(data_dir)
    centers = np.array([(float(r["x_mm"]), float(r["y_mm"]), 30.5) for r in rows])
    grid = _core.posegrid(hand.core(), CUBE, centers, hand.closing_core(), {"method": "window"}, heuristic, compat=True)
    differ = [
        [int(r["x_mm"]), int(r["y_mm"]), a] for i, r in enumerate(rows) for a, b, tol in WINDOW_COLUMNS if not abs(grid[a][i] - float(r[b + heuristic])) <= tol
    ]
    cells = len(rows) - len({(x, y) for x, y, _ in differ})
    snapshot(f"window_{heuristic}", {"agree": 5 * len(rows) - len(differ), "cells": cells, "differ": differ})


def _moved_hand(core: dict, rot: np.ndarray, t: np.ndarray) -> dict:
    h = dict(core)
    tr = np.eye(4)
    tr[:3, :3], tr[:3, 3] = rot, t
    h["fingers"] = [{**f, "base": tr @ f["base"]} for f in core["fingers"]]
    h["palm_origin"] = (rot @ np.asarray(core["palm_origin"], dtype=float) + t).tolist()
    return h


def _rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return (
        np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) @ np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    )


@pytest.mark.parametrize("cell", [(71.0, -5.0), (83.0, -5.0), (74.0, -25.0)])
def test_invariance_under_a_rigid_motion_of_hand_and_cube(hand, cell) -> None:
    """A grasp executed on a cube translated and rotated together with the hand base gives the
    same contacts and the same PGR (correct state-2 frame; the wrist column is a rigid motion)."""
    rot, t = _rpy(0.4, -0.3, 1.2), np.array([15.0, -40.0, 25.0])
    pose = np.eye(4)
    pose[:3, 3] = [cell[0], cell[1], 30.5]
    moved = np.eye(4)
    moved[:3, :3], moved[:3, 3] = rot, t
    runs = [
        _core.execute_grasps(hand.core(), [{**CUBE, "matrix": pose}], hand.closing_core())[0],
        _core.execute_grasps(_moved_hand(hand.core(), rot, t), [{**CUBE, "matrix": moved @ pose}], hand.closing_core())[0],
    ]
    a, b = runs
    assert list(zip(a["finger"], a["link"])) == list(zip(b["finger"], b["link"]))
    np.testing.assert_allclose(a["alpha"], b["alpha"], atol=1e-9)
    np.testing.assert_allclose(a["points"] @ rot.T + t, b["points"], atol=1e-8)
    grasps = [{k: r[k] for k in ("points", "normals", "center", "jacobian", "synergy")} | {"mu": 0.8, "fmin": 1.0, "fmax": 30.0} for r in runs]
    res = _core.evaluate(grasps, ["bf"])
    assert res["pgr"][0] > 1e-3
    np.testing.assert_allclose(res["pgr"][1], res["pgr"][0], rtol=1e-6)


def test_posegrid_cli_on_the_shipped_study(pgr, tmp_path: Path, snapshot) -> None:
    """`pgr posegrid grasps/cube60.yaml` (the seed's study, full grid) writes the GRID columns,
    finds the paper's best poses (SPEC §9, 2 decimals: (71, −5) by PGRPoseVar, PGR 40.22,
    18.97 mm, 0.30 rad; (83, −5) by PGR, 49.56, 6.7 mm), prints them (snapshot) and draws the
    plots."""
    out, figs = tmp_path / "grid.parquet", tmp_path / "figs"
    code, stdout, err = pgr("posegrid", CUBE60, "-o", out, "--plots", figs)
    assert code == 0, err
    grid = pq.read_table(out)
    assert grid.schema.names[:16] == [
        "x_mm",
        "y_mm",
        "z_mm",
        "n_contacts",
        "pgr",
        "best_states",
        "pos_var_x_mm",
        "pos_var_y_mm",
        "pos_var_z_mm",
        "pos_var_mm",
        "roll_var_rad",
        "pitch_var_rad",
        "yaw_var_rad",
        "rot_var_rad",
        "pgr_pose_var",
        "seconds",
    ]
    assert grid.num_rows == 7 * 8
    g = grid.to_pylist()
    best = {c: max(g, key=lambda r: r[c]) for c in ("pgr", "pgr_pose_var")}
    assert (best["pgr_pose_var"]["x_mm"], best["pgr_pose_var"]["y_mm"]) == (71, -5)
    assert [best["pgr_pose_var"][c] for c in ("pgr", "pos_var_mm", "rot_var_rad")] == pytest.approx([40.22, 18.97, 0.30], abs=0.005)
    assert (best["pgr"]["x_mm"], best["pgr"]["y_mm"]) == (83, -5)
    assert best["pgr"]["pgr"] == pytest.approx(49.56, abs=0.005) and best["pgr"]["pos_var_mm"] == pytest.approx(6.7, abs=0.05)
    snapshot("cube60_best_lines", re.findall(r"best by .*?PGRPoseVar [0-9.]+", " ".join(stdout.split())))
    for r in g:
        assert r["pgr_pose_var"] == pytest.approx(r["pgr"] * r["pos_var_mm"] * r["rot_var_rad"])
        assert r["pos_var_z_mm"] == 0.0  # power grasp
    assert sorted(p.name for p in figs.iterdir()) == sorted(["pgr_pose_var.png", "pgr.png", "pos_var.png", "rot_var.png", "grasp3d.png"])
    # --heuristic overrides the file
    code, _, err = pgr("posegrid", CUBE60, "-o", tmp_path / "h4.parquet", "--heuristic", "h4")
    assert code == 0, err
    h4 = pq.read_table(tmp_path / "h4.parquet")["pgr"].to_numpy()
    assert np.all(h4 <= grid["pgr"].to_numpy() * (1 + 1e-9))


def test_symmetric_variant_of_spec(hand, snapshot) -> None:
    """SPEC §9's symmetric count: every variation is an even multiple of its step, 2(k−1)·step
    with k <= kmax, or 2·kmax·step; the values at the headline cells are a snapshot."""
    steps = {"pos_var_x_mm": 3.0, "pos_var_y_mm": 3.0, "roll_var_rad": math.radians(1.6), "pitch_var_rad": math.radians(1.6), "yaw_var_rad": math.radians(1.6)}
    grid = _core.posegrid(
        hand.core(), CUBE, np.array([(71.0, -5.0, 30.5), (83.0, -5.0, 30.5)]), hand.closing_core(), {"method": "symmetric", "kmax": 10}, "bf", compat=True
    )
    for column, step in steps.items():
        multiples = np.asarray(grid[column]) / step
        assert np.allclose(multiples, np.round(multiples), atol=1e-9), column
        assert all(round(m) % 2 == 0 and 0 <= round(m) <= 20 for m in multiples), (column, multiples)
    np.testing.assert_allclose(grid["pgr_pose_var"], grid["pgr"] * grid["pos_var_mm"] * grid["rot_var_rad"])
    snapshot("symmetric_headline_cells", {c: list(grid[c]) for c in ("pos_var_x_mm", "pos_var_y_mm", "roll_var_rad", "pitch_var_rad", "yaw_var_rad")})


def test_corrected_ring_contact_labels(hand, snapshot) -> None:
    """At (77, 3) the reference quirk (ring finger tested at the hand's previous pose, SPEC §8)
    misses the ring-tip contact that ``reference_quirks: false`` finds: both label lists are the
    program's own output (no reference grasp at this cell)."""
    pose = np.eye(4)
    pose[:3, 3] = [77.0, 3.0, 30.5]
    labels = {}
    for quirk in (True, False):
        run = _core.execute_grasps(hand.core(), [{**CUBE, "matrix": pose}], hand.closing_core(quirk))[0]
        labels["quirk" if quirk else "corrected"] = [[int(f), int(l)] for f, l in zip(run["finger"], run["link"])]
    assert [4, 3] in labels["corrected"] and [4, 3] not in labels["quirk"]
    snapshot("ring_labels_77_3", labels)


def test_grasp_cli_matches_execution(pgr, tmp_path: Path) -> None:
    out = tmp_path / "g.parquet"
    code, _, err = pgr("grasp", REPO / "grasps" / "example.yaml", "-o", out)
    assert code == 0, err
    code, _, err = pgr("evaluate", out, "-H", "bf", "--compat", "syngrasp", "-o", tmp_path / "r.parquet")
    assert code == 0, err
    res = {r["grasp_id"]: r["pgr"] for r in pq.read_table(tmp_path / "r.parquet").to_pylist()}
    assert res["cube-83-5"] == pytest.approx(49.56, abs=0.005)  # SPEC §9
    assert res["cube-71-5"] == pytest.approx(40.22, abs=0.005)


@pytest.mark.parametrize(
    "text, line, key",
    [
        ("grid:\n  x: {start: 65, stop: 83, step: -3}\n", 5, "grid.x.step"),
        ("grid:\n  x: {start: 65, stop: 83, step: 3}\n  y: {start: 1, stop: 2, step: 1}\n  z: 1\nheuristic: h9\n", 8, "heuristic"),
        ("grid:\n  x: {start: 65, stop: 83, step: 3}\n  y: {start: 1, stop: 2, step: 1}\n  z: 1\nbogus: 1\n", 8, "bogus"),
        ("grid:\n  x: {start: 65, stop: 83, step: 0}\n  y: {start: 1, stop: 2, step: 1}\n  z: 1\n", 5, "grid.x.step"),
        ("grid:\n  x: {start: 83, stop: 65, step: 3}\n  y: {start: 1, stop: 2, step: 1}\n  z: 1\n", 5, "grid.x"),
        ("grid:\n  x: {start: 65, stop: 83, step: 3}\n  y: {start: 1, stop: 2, step: 1}\n  z: high\n", 7, "grid.z"),
        ("grid:\n  x: {start: 65, stop: 83, step: 3}\n  y: {start: 1, stop: 2, step: 1}\n  z: 1\nvariation: {kmax: 0}\n", 8, "variation.kmax"),
    ],
)
def test_bad_config_names_line_and_key(pgr, tmp_path: Path, text: str, line: int, key: str) -> None:
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(f"hand: {VIZZY}\nobject: {{type: cube, dims: [60, 60, 60]}}\nmu: 0.8\n" + text)
    out = tmp_path / "grid.parquet"
    code, _, err = pgr("posegrid", cfg, "-o", out)
    assert code == 2
    assert err.count("\n") == 1
    assert err.startswith(f"pgr: error: {cfg}: line {line}: key '{key}': "), err
    assert not out.exists()


def test_bad_hand_file_names_its_line(pgr, tmp_path: Path) -> None:
    hand_text = VIZZY.read_text().replace("motor: index\n", "motor: indx\n", 1)
    (tmp_path / "h.yaml").write_text(hand_text)
    cfg = tmp_path / "g.yaml"
    cfg.write_text("hand: h.yaml\nobject: {type: cube, dims: [60, 60, 60]}\nposes:\n  - {id: a, center: [71, -5, 30.5]}\n")
    code, _, err = pgr("grasp", cfg, "-o", tmp_path / "g.parquet")
    assert code == 2
    line = hand_text.splitlines().index("        motor: indx") + 1
    assert err.startswith(f"pgr: error: {tmp_path / 'h.yaml'}: line {line}: key 'fingers.1.joints.0.motor': unknown motor 'indx'"), err


def test_the_docs_document_the_grid_schema() -> None:
    from pgr_cli.schema import GRID_COLUMNS, columns_markdown

    assert columns_markdown(GRID_COLUMNS) in (REPO / "docs" / "reference" / "files.md").read_text()


def test_pose_without_contact_is_located(pgr, tmp_path: Path) -> None:
    """A pose that touches nothing is reported (one located line) and left out; the others are
    written. When every pose fails nothing is written and the run exits 2."""
    cfg = tmp_path / "g.yaml"
    cfg.write_text(
        f"hand: {VIZZY}\nobject: {{type: cube, dims: [60, 60, 60]}}\nposes:\n  - {{id: a, center: [71, -5, 30.5]}}\n  - {{id: far, center: [500, 0, 0]}}\n"
    )
    out = tmp_path / "g.parquet"
    code, _, err = pgr("grasp", cfg, "-o", out)
    assert code == 0, err
    assert f"{cfg}: line 5: key 'poses.1': pose 'far': no contact: the hand closed without touching the object (not written)" in err
    assert pq.read_table(out)["grasp_id"].to_pylist() == ["a"]
    cfg.write_text(f"hand: {VIZZY}\nobject: {{type: cube, dims: [60, 60, 60]}}\nposes:\n  - {{id: far, center: [500, 0, 0]}}\n")
    out.unlink()
    code, _, err = pgr("grasp", cfg, "-o", out)
    assert code == 2 and not out.exists()
    assert err == f"pgr: error: {cfg}: line 4: key 'poses.0': pose 'far': no contact: the hand closed without touching the object\n"


def test_posegrid_interrupt_from_progress(hand) -> None:
    calls = []

    def progress(done: int, total: int) -> None:
        calls.append(done)
        raise KeyboardInterrupt

    centers = np.array([(x, y, 30.5) for x in range(65, 84, 3) for y in range(-25, 4, 4)], dtype=float)
    with pytest.raises(KeyboardInterrupt):
        _core.posegrid(hand.core(), CUBE, centers, hand.closing_core(), {"kmax": 10}, "bf", compat=True, progress=progress)
    assert calls


@pytest.mark.parametrize(
    "body, line, key",
    [
        ("object: {type: cube, dims: [60, 60, 60]}\nposes: []\n", 3, "poses"),
        ("object: {type: cube, dims: [60, 60, 60]}\nposes:\n  - {id: a, center: [70, -5, x]}\n", 4, "poses.0.center.2"),
        ("object: {type: cube, dims: [60, 60, 60]}\nposes:\n  - {id: a, centre: [70, -5, 30]}\n", 4, "poses.0.center"),  # a typo: the required key is missing
        ("object: {type: cube, dims: [60, -60, 60]}\nposes:\n  - {id: a, center: [70, -5, 30]}\n", 2, "object"),
    ],
)
def test_bad_grasp_config_names_line_and_key(pgr, tmp_path: Path, body: str, line: int, key: str) -> None:
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(f"hand: {VIZZY}\n" + body)
    out = tmp_path / "g.parquet"
    code, _, err = pgr("grasp", cfg, "-o", out)
    assert code == 2 and not out.exists()
    assert err.count("\n") == 1
    assert err.startswith(f"pgr: error: {cfg}: line {line}: key '{key}': "), err
