"""URDF hands: the core's forward kinematics against an independent URDF library
(yourdfpy), the Jacobian against finite differences of the core's own points, S from mimic
chains against the hand-computed products, and the shipped hand through ``pgr grasp`` and
``pgr evaluate``."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yourdfpy  # noqa: E402  (the test extra installs it)
from conftest import REPO
from urdf_trees import hand_file, random_tree

from pgr_cli import _core
from pgr_cli.handfile import load_hand

GRIPPER = REPO / "grasps" / "hands" / "gripper3.yaml"
GRIPPER_URDF = REPO / "grasps" / "hands" / "gripper3.urdf"
FK_TOL_M = 1e-9  # the bound; measured: at most 1.7e-16 m (rotations 1e-15) over 100 poses of 10 trees


def _reference(urdf_text: str, tmp_path: Path):
    path = tmp_path / "reference.urdf"
    path.write_text(urdf_text)
    return yourdfpy.URDF.load(str(path), load_meshes=False, build_collision_scene_graph=False)


def _without_mimic(text: str) -> str:
    return re.sub(r"\s*<mimic [^>]*/>", "", text)


def _max_frame_error(info: dict, ref, q_ref: dict[str, float]) -> tuple[float, float]:
    """(largest position difference in m, largest rotation entry difference) over every link."""
    ref.update_cfg(q_ref)
    pos = rot = 0.0
    for name, frame in zip(info["links"], info["link_frames"]):
        want = ref.get_transform(name, "palm")
        pos = max(pos, float(np.abs(frame[:3, 3] / 1000.0 - want[:3, 3]).max()))
        rot = max(rot, float(np.abs(frame[:3, :3] - want[:3, :3]).max()))
    return pos, rot


def _motor_values(info: dict, rng: np.random.Generator) -> np.ndarray:
    """Random values of the motors (= the joints of a hand without mimic), within the limits
    (continuous joints ±π), in hand units (rad, mm)."""
    lo = np.maximum(info["lower"], -np.pi)
    hi = np.minimum(info["upper"], np.pi)
    return rng.uniform(lo, hi)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fk_of_a_random_tree_equals_yourdfpy(tmp_path: Path, seed: int) -> None:
    """30 movable joints (revolute, continuous, prismatic, skew axes, fixed joints between,
    branches) at random joint values: every link frame as yourdfpy's within 1e-9 m."""
    rng = np.random.default_rng(seed)
    text = random_tree(rng, 30)
    hand = load_hand(hand_file(tmp_path, text))
    ref = _reference(text, tmp_path)
    info0 = _core.hand_info(hand.core())
    assert len(info0["joints"]) == 30 and info0["motors"] == info0["joints"]
    kinds = dict(zip(info0["joints"], info0["joint_kinds"]))
    assert set(kinds.values()) == {"revolute", "continuous", "prismatic"}
    for _ in range(5):
        q = _motor_values(info0, rng)
        info = _core.hand_info(hand.core(), q)
        q_ref = {n: v / 1000.0 if kinds[n] == "prismatic" else v for n, v in zip(info["joints"], q)}
        pos, rot = _max_frame_error(info, ref, q_ref)
        assert pos < FK_TOL_M, f"position error {pos:.2e} m"
        assert rot < 1e-12, f"rotation error {rot:.2e}"


def _normalised_axes(text: str) -> str:
    """The URDF with every axis scaled to length 1 (the URDF spec's reading of an axis)."""

    def unit(m: re.Match) -> str:
        v = np.array([float(x) for x in m.group(1).split()])
        return '<axis xyz="{}"/>'.format(" ".join(f"{x:.17g}" for x in v / np.linalg.norm(v)))

    return re.sub(r'<axis xyz="([^"]+)"/>', unit, text)


@pytest.mark.parametrize("seed", [3, 4])
def test_fk_of_a_random_mimic_tree_with_non_unit_axes_equals_yourdfpy(tmp_path: Path, seed: int) -> None:
    """Random trees where two movable joints of every three mimic the one before (chains of
    mimics, multipliers ±1.5, offsets), axes of random length: every link frame is yourdfpy's, at joint
    values resolved here from the URDF's mimic tags (q = multiplier q_leader + offset, in URDF
    units, leaders first), on the URDF without mimic tags and with unit axes."""
    rng = np.random.default_rng(seed)
    text = random_tree(rng, 24, mimic=True, unit_axes=False)
    assert re.search(r'<axis xyz="([^"]+)"', text) and any(
        abs(np.linalg.norm([float(x) for x in a.split()]) - 1) > 0.1 for a in re.findall(r'<axis xyz="([^"]+)"', text)
    )
    hand = load_hand(hand_file(tmp_path, text))
    ref = _reference(_normalised_axes(_without_mimic(text)), tmp_path)
    mimics = {}
    for joint in text.split("<joint ")[1:]:
        tag = re.search(r'<mimic joint="(\w+)" multiplier="([^"]+)" offset="([^"]+)"/>', joint)
        if tag:
            mimics[re.match(r'name="(\w+)"', joint).group(1)] = (tag.group(1), float(tag.group(2)), float(tag.group(3)))
    info0 = _core.hand_info(hand.core())
    kinds = dict(zip(info0["joints"], info0["joint_kinds"]))
    assert len(mimics) == 16 and len(info0["motors"]) == 24 - len(mimics)
    assert any(leader in mimics for leader, _, _ in mimics.values()), "a mimic of a mimic"
    at = [info0["joints"].index(n) for n in info0["motors"]]
    limits = {"lower": np.asarray(info0["lower"])[at], "upper": np.asarray(info0["upper"])[at]}
    for _ in range(4):
        m = _motor_values(limits, rng)
        info = _core.hand_info(hand.core(), m)
        q = {n: v / 1000.0 if kinds[n] == "prismatic" else v for n, v in zip(info0["motors"], m)}
        for j in info0["joints"]:  # a leader comes before its mimics in the file
            if j in mimics:
                leader, a, b = mimics[j]
                q[j] = a * q[leader] + b
        pos, rot = _max_frame_error(info, ref, q)
        assert pos < FK_TOL_M and rot < 1e-12, (pos, rot)


def test_fk_of_the_shipped_hand_equals_yourdfpy_and_mimic_is_composition(tmp_path: Path) -> None:
    """gripper3 at random motors: its link frames are yourdfpy's frames of the same URDF without
    mimic tags at the joint values q = offset + S m (yourdfpy does not resolve a mimic of a
    mimic); and S holds the products of the multipliers."""
    hand = load_hand(GRIPPER)
    info0 = _core.hand_info(hand.core())
    s = np.asarray(info0["synergy"])
    want = np.zeros((9, 3))
    for f in range(3):
        want[3 * f : 3 * f + 3, f] = [1.0, 0.8, 0.8 * 0.6]
    np.testing.assert_array_equal(s, want)
    assert info0["mimic"][1] == ("f1_j1", 0.8, 0.0) and info0["mimic"][2] == ("f1_j2", 0.6, 0.0)
    ref = _reference(_without_mimic(GRIPPER_URDF.read_text()), tmp_path)
    rng = np.random.default_rng(7)
    for _ in range(5):
        m = rng.uniform(-0.3, 1.6, 3)
        info = _core.hand_info(hand.core(), m)
        np.testing.assert_allclose(info["joint_angles"], s @ m, rtol=0, atol=1e-15)
        pos, rot = _max_frame_error(info, ref, dict(zip(info["joints"], info["joint_angles"])))
        assert pos < FK_TOL_M and rot < 1e-12, (pos, rot)
        tips = np.array([o[-1] for o in info["origins"]])
        frames = dict(zip(info["links"], info["link_frames"]))
        np.testing.assert_allclose(tips, [frames[t][:3, 3] for t in info["tips"]], rtol=0, atol=1e-12)


CHAIN = """<robot name="chain">
  <link name="palm"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="palm"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0.02 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j1" multiplier="0.7" offset="-0.25"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.03 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/><mimic joint="j2" multiplier="0.7" offset="-0.25"/></joint>
  <joint name="j4" type="continuous"><parent link="c"/><child link="d"/><origin xyz="0.03 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="d"/><child link="tip"/><origin xyz="0.01 0 0"/></joint>
</robot>
"""


def test_mimic_chains_with_offsets_and_units(tmp_path: Path) -> None:
    """A mimic of a mimic with offsets, q3 = a3 (a2 q1 + b2) + b3, gives S = [1, a2, a2 a3]; the
    prismatic j2 (mm) mimicking the revolute j1 (rad) scales by 1000, j3 mimicking j2 by 1/1000."""
    hand = load_hand(hand_file(tmp_path, CHAIN))
    info = _core.hand_info(hand.core(), [0.4, -1.0])
    assert info["motors"] == ["j1", "j4"] and info["joint_kinds"] == ["revolute", "prismatic", "revolute", "continuous"]
    a2, b2 = 0.7 * 1000.0, -0.25 * 1000.0
    a3, b3 = 0.7 / 1000.0, -0.25
    s = np.asarray(info["synergy"])
    np.testing.assert_allclose(s, [[1, 0], [a2, 0], [a2 * a3, 0], [0, 1]], rtol=1e-15)
    q = info["joint_angles"]
    np.testing.assert_allclose(q, [0.4, a2 * 0.4 + b2, a3 * (a2 * 0.4 + b2) + b3, -1.0], rtol=1e-15)
    assert info["mimic"] == [None, ("j1", a2, b2), ("j2", a3, b3), None]
    np.testing.assert_array_equal(info["lower"], [-2, -1000, -2, -np.inf])


def test_jacobian_equals_finite_differences(tmp_path: Path) -> None:
    """J of contacts on every link of every finger of a random tree (motors = joints) equals the
    central differences of the core's contact points (1e-6 relative to the largest entry);
    a palm contact's rows are zero."""
    rng = np.random.default_rng(11)
    hand = load_hand(hand_file(tmp_path, random_tree(rng, 12)))
    info = _core.hand_info(hand.core())
    contacts = [(f + 1, link + 1, 0.3) for f, js in enumerate(info["finger_joints"]) for link in range(len(js))] + [(1, 0, 0.5)]
    m = _motor_values(info, rng) * 0.5
    g = [{"contacts": np.array(contacts, dtype=np.float64), "center": np.array([1e4, 0.0, 0.0])}]
    run = _core.contact_grasps(hand.core(), m, g)[0]
    jac = np.asarray(run["jacobian"])
    assert jac.shape == (3 * len(contacts), len(info["joints"]))
    h = 1e-5
    fd = np.zeros_like(jac)
    for k in range(len(m)):
        e = np.zeros(len(m))
        e[k] = h
        plus = np.asarray(_core.contact_grasps(hand.core(), m + e, g)[0]["points"]).ravel()
        minus = np.asarray(_core.contact_grasps(hand.core(), m - e, g)[0]["points"]).ravel()
        fd[:, k] = (plus - minus) / (2 * h)
    err = np.abs(fd - jac).max() / np.abs(jac).max()
    assert err < 1e-6, err
    assert not jac[-3:].any()


# Reference values of the shipped URDF examples (BF, syngrasp index, default frame), measured
# on this build; REFERENCE_REL allows for another platform's rounding, far below the 0.5 % a
# wrong program would show.
REFERENCE_REL = 1e-6
URDF_EXAMPLE_PGR = {
    "cube-centre": 0.6221380184197614,
    "cube-off": 2.9795791347099922,
    "cube-yaw20": 0.7520013274624044,
    "cylinder": 18.26706440641696,
    "cylinder-off": 16.83522248635542,
}
URDF_CUBE_PGR = {
    (-4.0, -4.0): 4.961343417982341e-10,
    (0.0, -4.0): 0.35307204703685496,
    (4.0, -4.0): 2.268676483929819,
    (-4.0, 0.0): 4.96134342152898e-10,
    (0.0, 0.0): 0.6221380184197614,
    (4.0, 0.0): 4.06896585421984,
    (-4.0, 4.0): 4.961343418306001e-10,
    (0.0, 4.0): 0.35307204704684636,
    (4.0, 4.0): 2.2686764838758817,
}


def test_shipped_hand_grasps_a_cube_and_a_cylinder_and_evaluate_scores_them(tmp_path: Path, pgr) -> None:
    """``pgr grasp grasps/urdf_example.yaml``: every pose touches the object with all three
    fingers; ``pgr evaluate`` gives every grasp its reference BF PGR (URDF_EXAMPLE_PGR), which
    H4 finds too."""
    out, res = tmp_path / "g.parquet", tmp_path / "r.parquet"
    code, _, err = pgr("grasp", REPO / "grasps" / "urdf_example.yaml", "-o", out)
    assert code == 0, err
    rows = pq.read_table(out).to_pylist()
    assert [r["grasp_id"] for r in rows] == ["cube-centre", "cube-off", "cube-yaw20", "cylinder", "cylinder-off"]
    for r in rows:
        fingers = {f for f, link in zip(r["finger"], r["link"]) if link > 0}
        assert fingers == {1, 2, 3}, r["grasp_id"]
        assert np.asarray(r["synergy"]).shape == (9, 3) and len(r["jacobian"][0]) == 9
        # surface detection: the objects stand 2.2 mm or more above the palm segments (from the
        # palm origin to the finger bases, 5 mm up): no palm contact
        assert 0 not in r["link"], r["grasp_id"]
    code, _, err = pgr("evaluate", out, "-H", "bf", "-H", "h4", "-o", res)
    assert code == 0, err
    table = pq.read_table(res).to_pylist()
    bf = {r["grasp_id"]: r["pgr"] for r in table if r["heuristic"] == "bf"}
    assert bf == pytest.approx(URDF_EXAMPLE_PGR, rel=REFERENCE_REL, abs=0), bf
    assert [r["pgr"] for r in table if r["heuristic"] == "h4"] == pytest.approx(list(bf.values()), rel=1e-12)


def test_posegrid_on_the_urdf_hand_with_plots(tmp_path: Path, pgr) -> None:
    """``pgr posegrid grasps/urdf_cube.yaml --plots``: every cell of the 3 x 3 grid grasped and
    scored, each PGR its reference (URDF_CUBE_PGR); the centre cell is the grasp file's
    cube-centre pose scored by ``pgr grasp`` and ``pgr evaluate`` (another path), and the grid is
    mirror-symmetric in y as the gripper is; the variation found, and the figures written."""
    out, figs = tmp_path / "grid.parquet", tmp_path / "figs"
    code, stdout, err = pgr("posegrid", REPO / "grasps" / "urdf_cube.yaml", "-o", out, "--plots", figs)
    assert code == 0, err
    grid = pq.read_table(out).to_pylist()
    assert len(grid) == 9 and all(c["n_contacts"] >= 3 for c in grid)
    pgr_at = {(c["x_mm"], c["y_mm"]): c["pgr"] for c in grid}
    assert pgr_at == pytest.approx(URDF_CUBE_PGR, rel=REFERENCE_REL, abs=1e-15), pgr_at
    assert pgr_at[(0.0, 0.0)] == pytest.approx(URDF_EXAMPLE_PGR["cube-centre"], rel=1e-12)
    for x in (-4.0, 0.0, 4.0):
        assert pgr_at[(x, 4.0)] == pytest.approx(pgr_at[(x, -4.0)], rel=1e-9), x
    assert any(c["pgr_pose_var"] > 0 for c in grid)
    assert sorted(p.name for p in figs.iterdir()) == ["grasp3d.png", "pgr.png", "pgr_pose_var.png", "pos_var.png", "rot_var.png"]
    assert "best by PGRPoseVar" in stdout


def test_hand_show_prints_the_chains_s_and_tips_and_draws_the_hand(tmp_path: Path, pgr) -> None:
    code, out, err = pgr("hand", "show", GRIPPER, "--motors", "1,0.5,0", "--plot", tmp_path / "hand.png")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("hand gripper3 (URDF ") and "3 fingers, 9 joints, 3 motors" in lines[0]
    assert "motors: f1_j1 = 1, f2_j1 = 0.5, f3_j1 = 0" in lines
    assert "finger 2 f2_tip: f2_j1 -> f2_j2 (mimics f2_j1 x0.8 +0) -> f2_j3 (mimics f2_j2 x0.6 +0)" in lines
    row = next(line for line in lines if line.startswith("f2_j3 "))
    assert row.split() == ["f2_j3", "revolute", "-0.3", "1.6", "0.24", "0", "0.48", "0"]
    info = _core.hand_info(load_hand(GRIPPER).core(), [1.0, 0.5, 0.0])
    tip = info["origins"][0][-1]
    assert f"tip of finger 1 f1_tip: ({tip[0]:.3f}, {tip[1]:.3f}, {tip[2]:.3f}) mm" in lines
    assert (tmp_path / "hand.png").stat().st_size > 10_000
    assert not any(line.startswith("origins from the hand file") for line in lines)
    code, out, err = pgr("hand", "show", REPO / "grasps" / "hands" / "vizzy.yaml")
    assert code == 0 and "hand vizzy (DH chains): 4 fingers, 13 joints, 3 motors" in out, err
    code, out, err = pgr("hand", "show", VIZZY_URDF)
    assert code == 0, err
    assert "origins from the hand file (verbatim, replacing the URDF's xyz/rpy): thumb_mount, index_mount, middle_mount, ring_mount" in out.splitlines()


def test_synergies_fixed_joints_and_base(tmp_path: Path) -> None:
    """``synergies`` weigh the leaders (one motor closes all three fingers); ``fixed`` holds a
    leader (its mimic joints follow, S rows zero); ``base`` poses the palm in the world."""
    urdf = GRIPPER_URDF.read_text()
    syn = load_hand(hand_file(tmp_path, urdf, "syn", "synergies: {close: {f1_j1: 1, f2_j1: 1, f3_j1: 0.5}}\n"))
    info = _core.hand_info(syn.core(), [0.5])
    assert info["motors"] == ["close"] and syn.motor_names() == ["close"]
    np.testing.assert_allclose(np.asarray(info["synergy"])[:, 0], [1, 0.8, 0.48, 1, 0.8, 0.48, 0.5, 0.4, 0.24], rtol=1e-15)
    fixed = load_hand(hand_file(tmp_path, urdf, "fixed", "motors: [f1_j1, f2_j1]\nfixed: {f3_j1: 0.3}\n"))
    info = _core.hand_info(fixed.core(), [0.1, 0.2])
    np.testing.assert_allclose(info["joint_angles"][6:], [0.3, 0.24, 0.144], rtol=1e-15)
    assert not np.asarray(info["synergy"])[6:].any()
    moved = load_hand(hand_file(tmp_path, urdf, "moved", "base: [[0, -1, 0, 10], [1, 0, 0, 20], [0, 0, 1, 30]]\n"))
    a, b = (_core.hand_info(h.core(), [0.3, 0.2, 0.1]) for h in (load_hand(GRIPPER), moved))
    rot = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    for o, p in zip(a["origins"], b["origins"]):
        np.testing.assert_allclose(np.asarray(o) @ rot.T + [10, 20, 30], p, atol=1e-12)
    assert moved.core()["palm_origin"] == [10.0, 20.0, 30.0]


VIZZY_DH = REPO / "grasps" / "hands" / "vizzy.yaml"
VIZZY_URDF = REPO / "grasps" / "hands" / "vizzy_urdf.yaml"
# Vizzy as URDF (vizzy.urdf + its coupling tables + SPEC §7's base matrices under `origins`)
# against the DH file: the same model, posed through the tree path instead of the DH chains (the
# same transforms multiplied in another order). Measured: forward kinematics 5.7e-14 mm over 2000
# random motor triples; over the 60 executed reference cube grasps, points 1.4e-13 mm, J
# 1.5e-13 (mm), α 6.9e-15, normals equal; BF PGR of the 28 visible grid cells 4.1e-11 relative.
# Without `origins` (the URDF's rigid mounts, the nearest rotations) FK differs by 3.7e-3 mm.
VIZZY_FK_MM, VIZZY_POINT_MM, VIZZY_ALPHA, VIZZY_PGR_REL = 1e-13, 5e-13, 1e-13, 1e-9


def _fk_difference(a, b, n: int, seed: int = 5) -> float:
    """Largest forward-kinematics difference (mm) of hands a and b at n random motor triples;
    their q and S are equal bit for bit."""
    rng, worst = np.random.default_rng(seed), 0.0
    for _ in range(n):
        m = rng.uniform(0, 3.14, 3)
        ia, ib = _core.hand_info(a.core(), m), _core.hand_info(b.core(), m)
        np.testing.assert_array_equal(ia["joint_angles"], ib["joint_angles"])
        np.testing.assert_array_equal(ia["synergy"], ib["synergy"])
        for oa, ob in zip(ia["origins"], ib["origins"]):
            worst = max(worst, float(np.abs(np.asarray(oa) - ob).max()))
    return worst


def test_vizzy_as_urdf_is_the_dh_files_model(tmp_path: Path) -> None:
    """vizzy_urdf.yaml's `origins` are the DH file's base matrices verbatim; with them its q and
    S equal the DH file's and FK agrees to VIZZY_FK_MM, with the wrist as joint 0 of 13; without
    them (vizzy.urdf's rigid mounts alone) FK is 3.7e-3 mm off."""
    a, b = load_hand(VIZZY_DH), load_hand(VIZZY_URDF)
    assert b.origins is not None and sorted(b.origins) == sorted(f"{f.name}_mount" for f in a.fingers or ())
    for f in a.fingers or ():
        assert b.origins[f"{f.name}_mount"] == f.base
    assert _fk_difference(a, b, 200) < VIZZY_FK_MM
    info = _core.hand_info(b.core())
    assert info["joints"][0] == "wrist" and len(info["joints"]) == 13
    # per finger 4 points compared: its 3 joints' origins and the tip (the DH file's last row, the URDF's fixed tip joint)
    for oa, ob in zip(_core.hand_info(a.core())["origins"], info["origins"]):
        assert len(oa) == len(ob) == 4
    text = VIZZY_URDF.read_text()
    rigid = re.sub(r"\norigins:\n(?:[ #].*\n)+", "\n", text)
    (tmp_path / "vizzy.urdf").write_text((REPO / "grasps" / "hands" / "vizzy.urdf").read_text())
    (tmp_path / "rigid.yaml").write_text(rigid)
    c = load_hand(tmp_path / "rigid.yaml")
    assert c.origins is None
    assert 3e-3 < _fk_difference(a, c, 20) < 5e-3


def test_vizzy_as_urdf_on_the_reference_cube_grasps_and_grid(data_dir: Path) -> None:
    """The 60 reference cube grasps executed with both files: in all 60 the same final motors
    and the same contact labels (in order, and the reference's set), points and the Jacobian
    (wrist column included) within VIZZY_POINT_MM, α within VIZZY_ALPHA, equal normals; BF PGR
    (compat) of the 28 visible grid cells within VIZZY_PGR_REL relative."""
    import csv

    import scipy.io

    files = sorted((data_dir / "grasps").glob("Cube*.mat"))
    objects, ref_labels = [], []
    for path in files:
        d = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
        objects.append({"type": "cube", "dims": np.atleast_1d(d["obj"].dim).astype(float).tolist(), "matrix": np.asarray(d["obj"].Htr, dtype=float)})
        ref_labels.append({(int(r[3]), int(r[4])) for r in np.atleast_2d(np.asarray(d["hand"].cp, dtype=float).T)})
    a, b = load_hand(VIZZY_DH), load_hand(VIZZY_URDF)
    ra = _core.execute_grasps(a.core(), objects, a.closing_core())
    rb = _core.execute_grasps(b.core(), objects, b.closing_core())
    assert len(ra) == len(rb) == 60
    assert all({(int(f), int(l)) for f, l in zip(r["finger"], r["link"])} == want for r, want in zip(rb, ref_labels))
    assert [i for i, (x, y) in enumerate(zip(ra, rb)) if not np.array_equal(x["motors"], y["motors"])] == []
    for x, y in zip(ra, rb):
        assert x["finger"].tolist() == y["finger"].tolist() and x["link"].tolist() == y["link"].tolist()
        np.testing.assert_array_equal(x["normals"], y["normals"])
        np.testing.assert_allclose(y["alpha"], x["alpha"], rtol=0, atol=VIZZY_ALPHA)
        for k in ("points", "jacobian"):
            np.testing.assert_allclose(y[k], x[k], rtol=0, atol=VIZZY_POINT_MM, err_msg=k)
    with open(data_dir / "posegrid_reference_visible.csv") as f:
        centers = np.array([(float(r["x_mm"]), float(r["y_mm"]), 30.5) for r in csv.DictReader(f)])
    cube = {"type": "cube", "dims": [60.0, 60.0, 60.0]}
    pa_, pb_ = (np.asarray(_core.posegrid(h.core(), cube, centers, h.closing_core(), {"psi": 1e9}, "bf", compat=True)["pgr"]) for h in (a, b))
    assert len(pa_) == 28 and np.all(pa_ > 0)
    assert np.all(np.abs(pa_ - pb_) <= VIZZY_PGR_REL * pa_), np.max(np.abs(pa_ - pb_) / pa_)


def test_link_radius_grows_the_object_for_contact_detection(tmp_path: Path) -> None:
    """``link_radius: r``. Reference detection: a link touches where its axis enters the object
    grown by r, so an executed contact on a cube face lies 2.5 + r mm off the cube (SPEC §8's
    inflation plus r). Surface detection (the default): the contact lies on the cube's face and
    the link's axis r (+ the tolerance) off it. Either way the fingers stop earlier with a
    radius; per tip, a radius applies to that finger only."""
    urdf = GRIPPER_URDF.read_text()
    cube = {"type": "cube", "dims": [50.0, 50.0, 50.0], "center": [0.0, 0.0, 30.0]}

    def run(extra: str) -> dict:
        hand = load_hand(hand_file(tmp_path, urdf, f"r{len(extra)}", extra))
        return _core.execute_grasps(hand.core(), [cube], hand.closing_core())[0]

    def offsets(r: dict) -> list[float]:
        local = np.asarray(r["points"]) - [0.0, 0.0, 30.0]
        return [float(np.max(np.abs(p) - 25.0)) for p, link in zip(local, r["link"]) if link > 0]

    for ref in ("closing: {detection: reference}\n", ""):
        thin, thick = run(ref), run(ref + "link_radius: 4\n")
        assert len(offsets(thin)) == len(offsets(thick)) == 3
        if ref:
            np.testing.assert_allclose(offsets(thin), 2.5, atol=1e-9)
            np.testing.assert_allclose(offsets(thick), 6.5, atol=1e-9)
        else:  # on the face; the contact's label (its point on the link axis) r + tol off it
            np.testing.assert_allclose(offsets(thin), 0.0, atol=1e-9)
            np.testing.assert_allclose(offsets(thick), 0.0, atol=1e-9)
            hand = load_hand(hand_file(tmp_path, urdf, "axis", "link_radius: 4\n"))
            labels = {"contacts": np.c_[thick["finger"], thick["link"], thick["alpha"]].astype(float), "center": np.array([0.0, 0.0, 30.0])}
            on_axis = _core.contact_grasps(hand.core(), thick["motors"], [labels])[0]
            gaps = np.linalg.norm(np.asarray(on_axis["points"]) - np.asarray(thick["points"]), axis=1)
            np.testing.assert_allclose(gaps, 4.0 + 1e-3, atol=1e-7)
        assert np.all(np.asarray(thick["motors"]) < np.asarray(thin["motors"]))
        one = run(ref + "link_radius: {f2_tip: 4}\n")
        assert one["motors"][1] == thick["motors"][1] and one["motors"][0] == thin["motors"][0]


def test_contacts_by_link_name_and_a_point_in_its_frame(tmp_path: Path) -> None:
    """A contact given as (link, point in the link's frame): at the distal link's tip it is the
    label (finger 1, link 3, α 1) exactly (same point, Jacobian, label); on a random tree, points
    off the link axes in every link of the fingers have J equal to central differences."""
    g3 = load_hand(GRIPPER).core()
    m = np.array([0.6, 0.3, 0.9])
    by_link = {"contacts": np.zeros((1, 3)), "link_points": [(0, "f1_distal", [0.0, 0.0, 25.0])], "center": np.array([0.0, 0.0, 60.0])}
    by_label = {"contacts": np.array([[1.0, 3.0, 1.0]]), "center": np.array([0.0, 0.0, 60.0])}
    a, b = _core.contact_grasps(g3, m, [by_link, by_label])
    np.testing.assert_allclose(a["points"], b["points"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a["jacobian"], b["jacobian"], rtol=0, atol=1e-12)
    assert (a["finger"].tolist(), a["link"].tolist(), a["alpha"].tolist()) == ([1], [3], [1.0])
    rng = np.random.default_rng(4)
    hand = load_hand(hand_file(tmp_path, random_tree(rng, 12)))
    info = _core.hand_info(hand.core())
    links = sorted({n for names in info["finger_links"] for n in names})
    g = [{"contacts": np.zeros((len(links), 3)), "link_points": [(i, n, [3.0, -2.0, 5.0]) for i, n in enumerate(links)], "center": np.array([1e4, 0.0, 0.0])}]
    m = _motor_values(info, rng) * 0.5
    jac = np.asarray(_core.contact_grasps(hand.core(), m, g)[0]["jacobian"])
    h, fd = 1e-5, np.zeros_like(jac)
    for k in range(len(m)):
        e = np.eye(len(m))[k] * h
        fd[:, k] = (np.ravel(_core.contact_grasps(hand.core(), m + e, g)[0]["points"]) - np.ravel(_core.contact_grasps(hand.core(), m - e, g)[0]["points"])) / (
            2 * h
        )
    assert np.abs(fd - jac).max() / np.abs(jac).max() < 1e-6
    with pytest.raises(_core.InputError, match="link 'nowhere'"):
        _core.contact_grasps(g3, m[:3], [{"contacts": np.zeros((1, 3)), "link_points": [(0, "nowhere", [0.0, 0.0, 0.0])]}])
    with pytest.raises(_core.InputError, match="needs a URDF hand"):
        _core.contact_grasps(load_hand(VIZZY_DH).core(), np.zeros(3), [{"contacts": np.zeros((1, 3)), "link_points": [(0, "palm", [0.0, 0.0, 0.0])]}])


def test_contact_grasps_posed_by_joint_values(tmp_path: Path, pgr) -> None:
    """``joints: {leader: value}`` poses a URDF hand whose motors are its leader joints: the same
    rows as ``motors`` with those values (unlisted leaders at 0)."""
    body = "contact_grasps:\n  - id: t\n    contacts: [[1, 3, 1.0], [f2_distal, 0, 0, 25], [3, 2, 0.5]]\n"
    rows = []
    for name, pose in (("m", "motors: [0.6, 0, 0.4]\n"), ("j", "joints: {f3_j1: 0.4, f1_j1: 0.6}\n")):
        cfg = tmp_path / f"{name}.yaml"
        cfg.write_text(f"hand: {GRIPPER}\n{pose}{body}")
        code, _, err = pgr("grasp", cfg, "-o", tmp_path / f"{name}.parquet")
        assert code == 0, err
        rows.append(pq.read_table(tmp_path / f"{name}.parquet").to_pylist()[0])
    for key in ("points", "jacobian", "synergy", "finger", "link", "alpha", "link_name"):
        assert rows[0][key] == rows[1][key], key
