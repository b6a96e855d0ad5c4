"""MJCF hands: the core's contact points and J·S against MuJoCo itself (``mj_kinematics``,
``mj_jac``) on the Shadow and Adroit hands that ``gymnasium-robotics`` ships (the Shadow hand's
distal joints coupled by fixed tendons), gripper3 written as URDF and as MJCF giving the same
grasps, PGR and ``pgr hand show``, a real MJCF hand closing on objects through ``pgr grasp``,
``pgr evaluate`` and ``pgr posegrid``, and bad input refused in one line."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import REPO
from test_hostile_yaml import refused
from test_urdf import REFERENCE_REL

from pgr_cli import _core
from pgr_cli.handfile import load_hand

mujoco = pytest.importorskip("mujoco")  # the test extra installs it, and gymnasium-robotics
_GR = importlib.util.find_spec("gymnasium_robotics")  # its model files only: not imported
if _GR is None or _GR.origin is None:
    pytest.skip("gymnasium-robotics is not installed", allow_module_level=True)

ASSETS = Path(_GR.origin).parent / "envs" / "assets"
SHADOW = ASSETS / "hand" / "reach.xml"
ADROIT = ASSETS / "adroit_hand" / "adroit_relocate.xml"
HANDS = {"shadow": (SHADOW, "robot0:palm"), "adroit": (ADROIT, "palm")}
GRIPPER = REPO / "grasps" / "hands" / "gripper3.yaml"
GRIPPER_MJCF = REPO / "grasps" / "hands" / "gripper3_mjcf.yaml"
TOL_MM = 1e-9  # contact points (mm) and J·S (mm per motor unit) against MuJoCo's


# a small hand of what the real ones lack: hinges off the body origin and with a reference, a
# hinge and a slide in one body driven by one tendon, degrees (MuJoCo's default), a mesh and a
# visual-only geom
MESH_HAND = """<mujoco>
  <asset><mesh name="wedge" vertex="0 0 0  0.02 0 0  0 0.01 0  0 0 0.03  0.02 0.01 0.03" scale="1 1 0.5"/></asset>
  <worldbody><body name="palm"><geom type="box" size="0.04 0.04 0.005"/>
    <body name="f" pos="0.01 0 0.01" euler="20 10 -30"><joint name="j1" axis="0 -1 0" range="-0.3 1.6" pos="0 0 0.004"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.04" size="0.006"/>
      <geom type="mesh" mesh="wedge" pos="0.003 0 0.02" euler="0 30 0"/>
      <body name="f2" pos="0 0 0.04"><joint name="j2" axis="1 0 0" range="-0.3 1.6" ref="0.2"/><joint name="s" type="slide" axis="0 0 1" range="-0.01 0.01"/>
        <geom type="cylinder" size="0.005 0.01" pos="0 0 0.012" euler="0 90 0"/><geom type="sphere" size="0.007" pos="0 0 0.025"/>
        <geom type="box" size="0.003 0.004 0.005" pos="0.002 0 0.03" contype="0" conaffinity="0"/>
        <body name="tip" pos="0 0 0.03"/></body></body></body></worldbody>
  <tendon><fixed name="t"><joint joint="j2" coef="0.01"/><joint joint="s" coef="0.5"/></fixed></tendon>
  <actuator><motor name="a1" joint="j1"/><motor name="at" tendon="t"/></actuator>
</mujoco>"""


def _model(tmp_path: Path, name: str) -> tuple[Path, str]:
    if name == "mesh":
        (tmp_path / "mesh.xml").write_text(MESH_HAND)
        return tmp_path / "mesh.xml", "palm"
    return HANDS[name]


def _hand(tmp_path: Path, name: str, extra: str = "") -> Path:
    xml, palm = _model(tmp_path, name)
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"name: {name}\nmjcf: {xml}\npalm: '{palm}'\n{extra}")
    return path


def _mujoco_s(model, data, joints: list[str], motors: list[str]) -> np.ndarray:
    """S from MuJoCo: each actuator moves its joint (or its tendon's joints by the moment arms
    data.actuator_moment, as the tendon's force reaches them); a joint held to another by an
    active joint equality or a narrow coupling tendon moves as MuJoCo's constraint says."""
    idx = {n: k for k, n in enumerate(joints)}
    dof = {n: model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in joints}
    moment = np.zeros((model.nu, model.nv))
    mujoco.mju_sparse2dense(moment, data.actuator_moment, data.moment_rownnz, data.moment_rowadr, data.moment_colind)
    s = np.zeros((len(joints), len(motors)))
    for i, m in enumerate(motors):
        u = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, m)
        for n in joints:
            w = moment[u, dof[n]]  # a tendon's: m per rad (a hinge) or per m (a slide); S takes mm
            hinge = model.jnt_type[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)] == mujoco.mjtJoint.mjJNT_HINGE
            s[idx[n], i] = w * 1000.0 if model.actuator_trntype[u] == mujoco.mjtTrn.mjTRN_TENDON and hinge else w
    # followers: equalities (d q1 / d q2 = polycoef[1]) and coupling tendons (ten_J · dq = 0)
    follow = []
    for e in range(model.neq):
        if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and model.eq_active0[e]:
            a, b = (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, k) for k in (model.eq_obj1id[e], model.eq_obj2id[e]))
            if a in idx:
                follow.append((a, [(b, model.eq_data[e][1])]))
    actuated = {n for n in joints if np.any(s[idx[n]])}
    ten_j = np.zeros((model.ntendon, model.nv))
    mujoco.mju_sparse2dense(ten_j, data.ten_J, model.ten_J_rownnz, model.ten_J_rowadr, model.ten_J_colind)
    for t in range(model.ntendon):
        if model.tendon_limited[t] and np.ptp(model.tendon_range[t]) <= 0.002:
            row = ten_j[t]
            on = [n for n in joints if row[dof[n]] != 0]
            free = [n for n in on if n not in actuated]
            if (
                len(on) == 2
                and len(free) == 1
                and not any(model.actuator_trnid[u, 0] == t for u in range(model.nu) if model.actuator_trntype[u] == mujoco.mjtTrn.mjTRN_TENDON)
            ):
                (lead,) = [n for n in on if n != free[0]]
                follow.append((free[0], [(lead, -row[dof[lead]] / row[dof[free[0]]])]))
    for _ in range(len(follow)):  # chains of followers: leaders first
        for a, leads in follow:
            s[idx[a]] = sum(r * s[idx[b]] for b, r in leads)
    return s


def _set_qpos(model, data, info: dict, q: np.ndarray) -> None:
    """MuJoCo's qpos of the core's joint values (mm of a slide joint: m); qpos0 elsewhere."""
    data.qpos[:] = model.qpos0
    for n, kind, v in zip(info["joints"], info["joint_kinds"], q):
        data.qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]] = v / 1000.0 if kind == "prismatic" else v


def _posture(core: dict, info: dict, rng: np.random.Generator) -> np.ndarray:
    """Random motor values with every joint, followers too, within its range: a motor that is
    its joint's value spans the joint's range, another (a tendon's) ± the narrowest of its
    joints' ranges over their weights."""
    s, lo, hi = np.asarray(info["synergy"]), np.asarray(info["lower"]), np.asarray(info["upper"])
    leader = np.array([x is None for x in info["mimic"]])
    span = []
    for i in range(s.shape[1]):
        unit = np.flatnonzero((s[:, i] == 1) & leader & (np.count_nonzero(s, axis=1) == 1))
        on = np.flatnonzero(s[:, i])
        if len(on) == 1 and len(unit) == 1:
            span.append((lo[unit[0]], hi[unit[0]]))
        else:
            w = np.min((hi[on] - lo[on]) / np.abs(s[on, i]))
            span.append((-w, w))
    a, b = np.array(span).T
    for _ in range(200):
        m = rng.uniform(a, b)
        if _core.hand_info(core, m)["within_limits"]:
            return m
    raise AssertionError("no posture within the ranges")


@pytest.mark.parametrize("name", ["shadow", "adroit", "mesh"])
def test_contact_points_and_j_s_equal_mujocos(tmp_path: Path, name: str) -> None:
    """At five random postures within the ranges, points [BODY, x, y, z] on every body below
    the palm: the core's points (palm frame, mm) and J·S are MuJoCo's within 1e-9 mm."""
    hand = load_hand(_hand(tmp_path, name))
    core = hand.core()
    info = _core.hand_info(core)
    model = mujoco.MjModel.from_xml_path(str(_model(tmp_path, name)[0]))
    data = mujoco.MjData(model)
    palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, _model(tmp_path, name)[1])
    bodies = [b for b in info["links"][1:] if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) >= 0]  # not the links BODY/JOINT
    offset = np.array([3.0, -2.0, 11.0])
    g = {"contacts": np.zeros((len(bodies), 3)), "link_points": [(i, b, list(offset)) for i, b in enumerate(bodies)], "center": np.array([0.0, 0.0, 1e4])}
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(5):
        m = _posture(core, info, rng)
        q = np.asarray(_core.hand_info(core, m)["joint_angles"])
        got = _core.contact_grasps(core, m, [g])[0]
        _set_qpos(model, data, info, q)
        mujoco.mj_forward(model, data)
        rp, xp = data.xmat[palm].reshape(3, 3), data.xpos[palm]
        s_mj = _mujoco_s(model, data, info["joints"], info["motors"])
        dofs = [model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in info["joints"]]
        unit = np.array([1.0 if k == "prismatic" else 1000.0 for k in info["joint_kinds"]])  # mm per mm or per rad
        jac = np.zeros((3 * len(bodies), len(dofs)))
        pts = np.zeros((len(bodies), 3))
        for i, b in enumerate(bodies):
            k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b)
            world = data.xpos[k] + data.xmat[k].reshape(3, 3) @ (offset / 1000.0)
            pts[i] = rp.T @ (world - xp) * 1000.0
            jp = np.zeros((3, model.nv))
            mujoco.mj_jac(model, data, jp, None, world, k)
            jac[3 * i : 3 * i + 3] = rp.T @ jp[:, dofs] * unit
        js, js_mj = np.asarray(got["jacobian"]) @ np.asarray(got["synergy"]), jac @ s_mj
        np.testing.assert_allclose(np.asarray(got["synergy"]), s_mj, rtol=0, atol=1e-12)
        worst = max(worst, float(np.abs(np.asarray(got["points"]) - pts).max()), float(np.abs(js - js_mj).max()))
    print(f"{name}: largest difference to MuJoCo {worst:.1e} mm")
    assert worst < TOL_MM, worst


def test_shadow_distal_joints_follow_their_coupling_tendons(tmp_path: Path) -> None:
    """The Shadow hand's T_??J1c tendons (length held within ±1 mm) tie each distal joint J0 to
    J1: J0 mimics J1 by the ratio of the coefficients; the tendon's length stays zero."""
    info = _core.hand_info(load_hand(_hand(tmp_path, "shadow")).core())
    mimic = dict(zip(info["joints"], info["mimic"]))
    for f in ("FF", "MF", "RF", "LF"):
        leader, ratio, off = mimic[f"robot0:{f}J0"]
        assert leader == f"robot0:{f}J1" and ratio == pytest.approx(0.00805 / 0.00705, rel=1e-12) and off == 0.0
    assert mimic["robot0:THJ0"] is None and len(info["motors"]) == 18


PINNED = """<mujoco><compiler angle="radian"/>
  <worldbody><body name="palm">
    <body name="a"><joint name="a1" axis="0 -1 0" range="0 1.2" ref="0.1"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="a2" pos="0 0 0.04"><joint name="a2" axis="0 -1 0" range="-1.5 1.5"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <body name="a3" pos="0 0 0.03"><joint name="a3" axis="0 -1 0" range="-1.5 1.5"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
          <body name="a_tip" pos="0 0 0.02"/></body></body></body>
    <body name="b" pos="0.05 0 0"><joint name="b1" axis="0 1 0" range="0 1.2"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="b2" pos="0 0 0.04"><joint name="b2" axis="0 1 0" range="-1.5 1.5"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <body name="b_tip" pos="0 0 0.03"/></body></body>
  </body></worldbody>
  <tendon>
    <fixed name="a23"><joint joint="a2" coef="0.5"/><joint joint="a3" coef="-1"/></fixed>
    <fixed name="a12"><joint joint="a1" coef="0.5"/><joint joint="a2" coef="0.5"/></fixed>
    <fixed name="b12"><joint joint="b1" coef="1"/><joint joint="b2" coef="1.5"/></fixed>
  </tendon>
  <equality>
    <tendon name="a23_cpl" tendon1="a23"/>
    <tendon name="a12_cpl" tendon1="a12" polycoef="0.02 0 0 0 0"/>
    <tendon name="b12_cpl" tendon1="b12"/>
  </equality>
  <actuator><position name="ma" joint="a1"/><position name="mb" joint="b1"/></actuator>
</mujoco>"""


def test_tendons_held_at_their_length_couple_their_joints(tmp_path: Path) -> None:
    """A fixed tendon of two joints held at its length by a tendon equality (the couplings of the
    Robotiq and Jaco grippers of robosuite) makes the joint that is not driven follow the other,
    in chains resolved in order whatever the file's order (a3 follows a2, which follows a1). At
    random postures MuJoCo's own residuals of the equalities are zero (1e-12)."""
    (tmp_path / "pinned.xml").write_text(PINNED)
    (tmp_path / "pinned.yaml").write_text(f"name: pinned\nmjcf: {tmp_path / 'pinned.xml'}\npalm: palm\n")
    core = load_hand(tmp_path / "pinned.yaml").core()
    info = _core.hand_info(core)
    mimic = dict(zip(info["joints"], info["mimic"]))
    assert [mimic[j] is None for j in ("a1", "b1")] == [True, True]
    assert mimic["a2"][0] == "a1" and mimic["a3"][0] == "a2" and mimic["b2"][0] == "b1"
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "pinned.xml"))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(4)
    for _ in range(5):
        m = rng.uniform([0.0, 0.0], [1.2, 1.2])
        _set_qpos(model, data, info, np.asarray(_core.hand_info(core, m)["joint_angles"]))
        mujoco.mj_forward(model, data)
        rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert rows.sum() == 3 and np.abs(data.efc_pos[rows]).max() < 1e-12, data.efc_pos[rows]


def test_gripper3_as_urdf_and_as_mjcf_is_one_hand(tmp_path: Path, pgr) -> None:
    """grasps/hands/gripper3.xml is gripper3.urdf written the MuJoCo way: the same grasps of
    urdf_example.yaml, the same PGR, the same ``pgr hand show`` (but for the file it names)."""
    shows = []
    for hand in (GRIPPER, GRIPPER_MJCF):
        code, out, err = pgr("hand", "show", hand, "--motors", "1,0.5,0.2")
        assert code == 0, err
        shows.append(out.splitlines())
    assert shows[0][0].replace("(URDF ", "(MJCF ").replace("gripper3.urdf", "gripper3.xml") == shows[1][0]
    assert shows[0][1:] == shows[1][1:]
    rows, scores = [], []
    for k, hand in enumerate((GRIPPER, GRIPPER_MJCF)):
        cfg = tmp_path / f"c{k}.yaml"
        cfg.write_text((REPO / "grasps" / "urdf_example.yaml").read_text().replace("hand: hands/gripper3.yaml", f"hand: {hand}"))
        out, res = tmp_path / f"g{k}.parquet", tmp_path / f"r{k}.parquet"
        code, _, err = pgr("grasp", cfg, "-o", out)
        assert code == 0, err
        code, _, err = pgr("evaluate", out, "-H", "bf", "-o", res)
        assert code == 0, err
        rows.append(pq.read_table(out).to_pylist())
        scores.append([r["pgr"] for r in pq.read_table(res).to_pylist()])
    for a, b in zip(*rows):
        assert (a["grasp_id"], a["finger"], a["link"]) == (b["grasp_id"], b["finger"], b["link"])
        # the link frames agree within 1.5e-14 mm (the mounts' rotations: URDF rpy, MuJoCo euler):
        # the closing's contacts within 1e-8 mm
        np.testing.assert_allclose(a["motors"], b["motors"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(a["points"], b["points"], rtol=0, atol=1e-8)
        np.testing.assert_allclose(a["jacobian"], b["jacobian"], rtol=0, atol=1e-8)
        np.testing.assert_allclose(a["synergy"], b["synergy"], rtol=0, atol=1e-12)
    assert scores[1] == pytest.approx(scores[0], rel=REFERENCE_REL)  # PGR's tolerance against the URDF hand's references


SHADOW_CLOSING = """link_geometry: collision
fixed: {robot0:FFJ3: 0, robot0:MFJ3: 0, robot0:RFJ3: 0, robot0:LFJ4: 0, robot0:LFJ3: 0, robot0:THJ4: 1.0, robot0:THJ2: 0, robot0:THJ1: 0}
synergies:
  index: {robot0:FFJ2: 1, robot0:FFJ1: 1}
  middle: {robot0:MFJ2: 1, robot0:MFJ1: 1}
  ring: {robot0:RFJ2: 1, robot0:RFJ1: 1, robot0:LFJ2: 1, robot0:LFJ1: 1}
  thumb: {robot0:THJ3: 1, robot0:THJ0: -0.5}
"""


def test_the_shadow_hand_closes_on_objects_is_evaluated_and_runs_a_posegrid(tmp_path: Path, pgr) -> None:
    """The Shadow hand (four synergies, its collision capsules and boxes as link geometry)
    closes on a sphere and a cylinder with the index, a middle or ring finger and the thumb;
    ``pgr evaluate`` scores the grasps with BF and a learned heuristic (never above BF), and a
    three-cell posegrid grasps and scores every cell."""
    _hand(tmp_path, "shadow", SHADOW_CLOSING)
    (tmp_path / "learned.yaml").write_text("patterns:\n  - {state1: 2, state2: 2, rest: detached}\n  - {state1: 2, state2: 3, rest: detached}\n")
    (tmp_path / "g.yaml").write_text(
        "hand: shadow.yaml\nobject: {type: sphere, radius: 30}\nposes:\n  - {id: sphere, center: [10, -45, 120]}\n"
        "  - {id: sphere-low, center: [10, -40, 110]}\n  - {id: cylinder, center: [10, -45, 120], "
        "object: {type: cylinder, radius: 25, height: 120, rpy_deg: [0, 90, 0]}}\n"
    )
    code, _, err = pgr("grasp", tmp_path / "g.yaml", "-o", tmp_path / "g.parquet")
    assert code == 0, err
    rows = pq.read_table(tmp_path / "g.parquet").to_pylist()
    for r in rows:
        fingers = {f for f, link in zip(r["finger"], r["link"]) if link > 0}
        assert 1 in fingers and 5 in fingers and len(fingers) >= 3, (r["grasp_id"], fingers)
        assert np.asarray(r["synergy"]).shape == (22, 4)
    code, _, err = pgr("evaluate", tmp_path / "g.parquet", "-H", "bf", "-H", tmp_path / "learned.yaml", "-o", tmp_path / "r.parquet")
    assert code == 0, err
    table = pq.read_table(tmp_path / "r.parquet").to_pylist()
    bf = {r["grasp_id"]: r["pgr"] for r in table if r["heuristic"] == "bf"}
    learned = {r["grasp_id"]: r["pgr"] for r in table if r["heuristic"] != "bf"}
    assert set(bf) == set(learned) == {"sphere", "sphere-low", "cylinder"} and bf["sphere-low"] > 0.1
    assert all(learned[g] <= bf[g] * (1 + 1e-9) for g in bf)
    (tmp_path / "pg.yaml").write_text(
        "hand: shadow.yaml\nobject: {type: sphere, radius: 30}\ngrid:\n  x: {start: 6, stop: 14, step: 4}\n"
        "  y: {start: -45, stop: -45, step: 1}\n  z: 120\ngrasp_type: power\n"
        "variation: {method: per_side, pos_step_mm: 2, rot_step_deg: 2, kmax: 2, psi: 3}\nheuristic: bf\n"
    )
    code, _, err = pgr("posegrid", tmp_path / "pg.yaml", "-o", tmp_path / "pg.parquet")
    assert code == 0, err
    grid = pq.read_table(tmp_path / "pg.parquet").to_pylist()
    assert len(grid) == 3 and all(c["n_contacts"] >= 3 for c in grid) and max(c["pgr"] for c in grid) > 0.1


def test_hand_show_on_an_mjcf_hand_draws_it(tmp_path: Path, pgr) -> None:
    code, out, err = pgr("hand", "show", _hand(tmp_path, "shadow", SHADOW_CLOSING), "--motors", "0.5,0.5,0.5,0.5", "--plot", tmp_path / "h.png")
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("hand shadow (MJCF ") and "5 fingers, 22 joints, 4 motors" in lines[0]
    assert "finger 1 robot0:ffdistal (collision 3 capsules): robot0:FFJ3 -> robot0:FFJ2 -> robot0:FFJ1 -> robot0:FFJ0 (mimics robot0:FFJ1 x1.14184 +0)" in lines
    assert (tmp_path / "h.png").stat().st_size > 10_000


CFG = "hand: hand.yaml\nobject: {type: cube, dims: [50, 50, 50]}\nposes:\n  - {id: a, center: [0, 0, 30]}\n"
ARM = """<mujoco>
  <worldbody><body name="arm">{arm}<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
    <body name="palm"><body name="f"><joint name="f_j1" axis="0 -1 0" range="-0.3 1.6"/>{inside}<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <body name="f2" pos="0 0 0.05"><joint name="f_j2" axis="0 -1 0" range="-0.3 1.6"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <body name="tip" pos="0 0 0.03"/></body></body></body></body></worldbody>{rest}
</mujoco>"""
ARM_J = '<joint name="arm_j" axis="0 0 1"/>'
BAD = [
    ("MuJoCo refuses", "<mujoco><worldbody><bogus/></worldbody></mujoco>", "palm: palm", ("model.xml", "MuJoCo refuses the model", "bogus")),
    ("palm not in the model", ARM.format(arm="", inside="", rest=""), "palm: hand", ("hand.yaml", "'palm'", "body 'hand' is not in the model")),
    (
        "tendon outside the palm",
        ARM.format(
            arm=ARM_J,
            inside="",
            rest='<tendon><fixed name="t"><joint joint="arm_j" coef="1"/><joint joint="f_j1" coef="1"/>'
            '</fixed></tendon><actuator><motor name="m" tendon="t"/></actuator>',
        ),
        "palm: palm",
        ("model.xml", "tendon 't'", "joint 'arm_j'", "outside the palm 'palm''s subtree"),
    ),
    (
        "free joint in the hand",
        ARM.format(arm="", inside="", rest="").replace(
            "<worldbody>", '<worldbody><body name="loose"><freejoint name="fj"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>'
        ),
        "palm: world",
        ("model.xml", "joint 'fj'", "a free joint inside the hand"),
    ),
    (
        "ball joint in the hand",
        ARM.format(arm="", inside="", rest="").replace('<joint name="f_j2" axis="0 -1 0" range="-0.3 1.6"/>', '<joint name="b" type="ball"/>'),
        "palm: palm",
        ("model.xml", "joint 'b'", "a ball joint inside the hand"),
    ),
    (
        "non-linear polycoef",
        ARM.format(arm="", inside="", rest='<equality><joint name="eq" joint1="f_j2" joint2="f_j1" polycoef="0 1 0.5 0 0"/></equality>'),
        "palm: palm",
        ("model.xml", "equality 'eq'", "not linear"),
    ),
    (
        "tendon equality",
        ARM.format(
            arm="",
            inside="",
            rest='<tendon><fixed name="t"><joint joint="f_j1" coef="1"/></fixed><fixed name="t2">'
            '<joint joint="f_j2" coef="1"/></fixed></tendon><equality><tendon name="te" tendon1="t" tendon2="t2"/></equality>',
        ),
        "palm: palm",
        ("model.xml", "equality 'te'", "a tendon equality inside the hand"),
    ),
    ("a URDF as mjcf", (REPO / "grasps" / "hands" / "gripper3.urdf").read_text(), "palm: palm", ("hand.yaml", "'mjcf'", "is a URDF", "give it as 'urdf:'")),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_mjcf_input_is_one_line(tmp_path: Path, case) -> None:
    _, xml, keys, needles = case
    (tmp_path / "model.xml").write_text(xml)
    refused(tmp_path, "grasp", CFG, f"name: h\nmjcf: model.xml\n{keys}\n", needles=needles)


@pytest.mark.parametrize(
    "text, needles",
    [
        ((REPO / "grasps" / "hands" / "gripper3.xml").read_text(), ("'urdf'", "is an MJCF model", "give it as 'mjcf:'")),
        ('<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:macro name="m"/></robot>', ("'urdf'", "unexpanded xacro", "expand it first")),
    ],
)
def test_an_mjcf_or_xacro_given_as_urdf_is_named(tmp_path: Path, text: str, needles) -> None:
    (tmp_path / "model.urdf").write_text(text)
    refused(tmp_path, "grasp", CFG, "name: h\nurdf: model.urdf\npalm: palm\n", needles=needles)


def test_without_mujoco_the_error_names_the_extra(tmp_path: Path, pgr, monkeypatch) -> None:
    monkeypatch.setitem(__import__("sys").modules, "mujoco", None)
    code, out, err = pgr("hand", "show", GRIPPER_MJCF)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "gripper3.xml" in err and "pip install 'pgr[mujoco]'" in err


def _mujoco_shapes(model, data, palm: int, bodies: set[int]) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray | None]]:
    """MuJoCo's collision geoms of `bodies` in the palm frame: (kind, sizes in mm as the core
    gives them, 4x4 pose in mm, a mesh's vertices in the palm frame)."""
    rp, xp = data.xmat[palm].reshape(3, 3), data.xpos[palm]
    G = mujoco.mjtGeom
    kinds = {
        int(G.mjGEOM_BOX): "box",
        int(G.mjGEOM_CAPSULE): "capsule",
        int(G.mjGEOM_CYLINDER): "cylinder",
        int(G.mjGEOM_SPHERE): "sphere",
        int(G.mjGEOM_MESH): "hull",
    }
    out = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] not in bodies or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        kind = kinds[int(model.geom_type[g])]
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rp.T @ data.geom_xmat[g].reshape(3, 3), rp.T @ (data.geom_xpos[g] - xp) * 1000.0
        size = {
            "box": model.geom_size[g],
            "capsule": model.geom_size[g][:2],
            "cylinder": model.geom_size[g][:2],
            "sphere": model.geom_size[g][:1],
            "hull": np.zeros(0),
        }[kind] * 1000.0
        verts = None
        if kind == "hull":
            m = model.geom_dataid[g]
            v = model.mesh_vert[model.mesh_vertadr[m] : model.mesh_vertadr[m] + model.mesh_vertnum[m]].astype(np.float64) * 1000.0
            verts = v @ pose[:3, :3].T + pose[:3, 3]
        out.append((kind, size, pose, verts))
    return out


@pytest.mark.parametrize("name", ["shadow", "mesh"])
def test_collision_shapes_are_mujocos_geoms(tmp_path: Path, name: str) -> None:
    """``link_geometry: collision``: every shape of every finger link is a collision geom of
    MuJoCo's at the same posture (its kind, size and pose within 1e-9 mm; a mesh's hull
    vertices among the compiled mesh's), and every collision geom of a body with a joint is one;
    visual-only geoms are left out."""
    hand = load_hand(_hand(tmp_path, name, "link_geometry: collision\n"))
    core, info = hand.core(), _core.hand_info(hand.core())
    model = mujoco.MjModel.from_xml_path(str(_model(tmp_path, name)[0]))
    data = mujoco.MjData(model)
    palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, _model(tmp_path, name)[1])
    m = _posture(core, info, np.random.default_rng(3))
    q = np.asarray(_core.hand_info(core, m)["joint_angles"])
    _set_qpos(model, data, info, q)
    mujoco.mj_kinematics(model, data)
    moving = {int(model.jnt_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]) for n in info["joints"]}
    want = _mujoco_shapes(model, data, palm, moving)
    got = _core.hand_info(core, m)["link_shapes"]
    matched = set()
    for _, _, kind, sizes, pose, hull in got:
        pose = np.asarray(pose)
        for k, (wk, wsize, wpose, wverts) in enumerate(want):
            if wk != kind or not np.allclose(sizes, wsize, rtol=0, atol=1e-12):
                continue
            if kind == "hull":
                world = np.asarray(hull) @ pose[:3, :3].T + pose[:3, 3]
                ok = all(np.min(np.linalg.norm(wverts - p, axis=1)) < 1e-9 for p in world)
            else:
                axes = slice(0, 3) if kind == "box" else slice(2, 3)  # a capsule or cylinder: its axis z
                ok = np.abs(pose[:3, 3] - wpose[:3, 3]).max() < 1e-9 and np.abs(np.abs(pose[:3, axes]) - np.abs(wpose[:3, axes])).max() < 1e-12
            if ok:
                matched.add(k)
                break
        else:
            raise AssertionError(f"{kind} {sizes} at {pose[:3, 3]} is no geom of MuJoCo's")
    assert matched == set(range(len(want))), (len(matched), len(want))


@pytest.mark.parametrize(
    "tree, needle",
    [
        ({"links": [("a", [("blob", [1.0], [0, 0, 0], [0, 0, 0], "")])], "joints": []}, "shape kind 'blob'"),
        ({"links": [("a", [("box", [1.0], [0, 0, 0], [0, 0, 0], "")])], "joints": []}, "a box takes 3 sizes, got 1"),
        ({"links": [("a", []), ("b", [])], "joints": [("j", "ball", "a", "b", [1, 0, 0], 0, 1, None)]}, "joint kind 'ball'"),
        ({"links": [("a", [])]}, "joints"),
        ("not a dict", "the tree is not a dict"),
    ],
)
def test_a_bad_tree_dict_is_an_input_error(tree, needle: str) -> None:
    """The core's conversion of a tree given link by link: a located InputError, no panic."""
    with pytest.raises(_core.InputError, match=needle):
        _core.hand_info({"tree": tree, "palm": "a"})
