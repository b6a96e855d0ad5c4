"""Closing real hands on objects by surface detection, checked by libraries that are not the
code under test: the hands' URDFs posed by yourdfpy at the grasp's written joint values, the
objects' surfaces by their signed distances (numpy for the analytic shapes, trimesh for meshes).

Hands: the Allegro hand, the Franka Panda gripper (prismatic, a mimic finger) and Romeo's left
hand (one motor, mimic chains, distal links given by ``tip``), copies from the
``example-robot-data`` package (``tests/data/example-robot-data/README.md``), and the project's
gripper3; objects: the analytic shapes, trimesh's meshes of them and two real objects' meshes
from ``robosuite`` (``tests/data/robosuite/README.md``). For every grasp: every contact on the object's surface, on its link's capsule within
the tolerance, its normal the surface's inward normal, no two contacts closer than the merge
distance, and no link deeper in the object than the tolerance.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import trimesh
import yourdfpy
from scipy.spatial.transform import Rotation

from pgr_cli import _core
from pgr_cli.config import load_grasp_config
from pgr_cli.grasping import grasp_table

REPO = Path(__file__).resolve().parents[1]
ERD = REPO / "tests" / "data" / "example-robot-data"
LEMON = REPO / "tests" / "data" / "robosuite" / "lemon.stl"  # real objects' meshes (robosuite, MIT)
MILK = REPO / "tests" / "data" / "robosuite" / "milk.stl"
TOL = _core.defaults()["closing"]["tolerance"]
MERGE = _core.defaults()["closing"]["merge_distance"]

HANDS = {
    "allegro": (
        ERD / "allegro_right_hand.urdf",
        """palm: palm_link
link_radius: 12
fixed: {joint_0.0: 0, joint_4.0: 0, joint_8.0: 0, joint_12.0: 1.3}
synergies:
  index: {joint_1.0: 1, joint_2.0: 1, joint_3.0: 1}
  middle: {joint_5.0: 1, joint_6.0: 1, joint_7.0: 1}
  ring: {joint_9.0: 1, joint_10.0: 1, joint_11.0: 1}
  thumb: {joint_13.0: 1, joint_14.0: 1, joint_15.0: 1}
""",
        [
            "{id: sphere, center: [62, 0, 60], object: {type: sphere, radius: 35}}",
            "{id: cylinder, center: [58, 0, 70], object: {type: cylinder, radius: 30, height: 140, rpy_deg: [90, 0, 0]}}",
            "{id: cube, center: [55, 0, 60], rpy_deg: [0, 0, 10], object: {type: cube, dims: [50, 50, 50]}}",
            "{id: mesh-sphere, center: [62, 0, 60], object: {type: mesh, file: sphere.ply}}",
            f"{{id: lemon, center: [62, 0, 60], rpy_deg: [0, 90, 0], object: {{type: mesh, file: {LEMON}, units: m, scale: 1.6}}}}",
            f"{{id: lemon-hull, center: [62, 0, 60], rpy_deg: [0, 90, 0], object: {{type: mesh, file: {LEMON}, units: m, scale: 1.6, convex_hull: true}}}}",
            "{id: capsule, center: [58, 0, 70], object: {type: capsule, radius: 28, length: 60, rpy_deg: [90, 0, 0]}}",
        ],
    ),
    "panda": (
        ERD / "panda.urdf",
        """palm: panda_hand
tip: {panda_leftfinger: [0, 0, 53], panda_rightfinger: [0, 0, 53]}
link_radius: 9
closing: {start: [40], palm: false}
""",
        [
            "{id: cube, center: [0, 0, 100], object: {type: cube, dims: [30, 30, 30]}}",
            "{id: sphere, center: [0, 3, 100], object: {type: sphere, radius: 15}}",
            "{id: cylinder, center: [0, 0, 100], rpy_deg: [0, 90, 0], object: {type: cylinder, radius: 12, height: 60}}",
            "{id: mesh-box, center: [0, 0, 100], rpy_deg: [0, 0, 30], object: {type: mesh, file: box.stl}}",
            f"{{id: milk, center: [0, 0, 105], rpy_deg: [0, 90, 0], object: {{type: mesh, file: {MILK}, units: m}}}}",
            "{id: capsule, center: [0, 0, 100], rpy_deg: [0, 90, 0], object: {type: capsule, radius: 14, length: 40}}",
        ],
    ),
    "romeo": (
        ERD / "romeo.urdf",
        """palm: l_wrist
tip: {LFinger13Link: [18.18, 0, 0], LFinger23Link: [18.18, 0, 0], LFinger33Link: [18.18, 0, 0], LThumb3Link: [18.18, 0, 0]}
link_radius: 3
closing: {start: [1]}
""",
        [
            "{id: sphere, center: [130, 0, -25], object: {type: sphere, radius: 15}}",
            "{id: cylinder, center: [130, 0, -22], object: {type: cylinder, radius: 12, height: 90, rpy_deg: [90, 0, 0]}}",
            "{id: cube, center: [128, 0, -25], object: {type: cube, dims: [24, 24, 24]}}",
            "{id: mesh-cylinder, center: [130, 0, -22], rpy_deg: [90, 0, 0], object: {type: mesh, file: cylinder.obj}}",
        ],
    ),
    "gripper3": (
        REPO / "grasps" / "hands" / "gripper3.urdf",
        "palm: palm\nlink_radius: 3\n",
        [
            "{id: cube, center: [0, 0, 30], object: {type: cube, dims: [50, 50, 50]}}",
            "{id: sphere, center: [2, 1, 40], object: {type: sphere, radius: 24}}",
            "{id: cylinder, center: [0, 0, 45], object: {type: cylinder, radius: 22, height: 80}}",
            "{id: mesh-box, center: [0, 0, 30], rpy_deg: [0, 0, 15], object: {type: mesh, file: box50.stl}}",
            f"{{id: lemon, center: [0, 0, 32], rpy_deg: [0, 90, 20], object: {{type: mesh, file: {LEMON}, units: m, scale: 1.2}}}}",
            "{id: capsule, center: [0, 0, 45], object: {type: capsule, radius: 22, length: 40}}",
        ],
    ),
}


def _meshes(tmp: Path) -> None:
    """The mesh objects of the configs, made by trimesh in three formats."""
    trimesh.creation.icosphere(subdivisions=4, radius=35.0).export(tmp / "sphere.ply")
    trimesh.creation.box(extents=(30.0, 30.0, 30.0)).export(tmp / "box.stl")
    trimesh.creation.box(extents=(50.0, 50.0, 50.0)).export(tmp / "box50.stl")
    trimesh.creation.cylinder(radius=12.0, height=90.0, sections=64).export(tmp / "cylinder.obj")


def _sdf(obj: dict, p: np.ndarray, mesh: trimesh.Trimesh | None) -> np.ndarray:
    """Signed distance (mm, negative inside) of world points ``p`` (n x 3) to the object."""
    rot = Rotation.from_euler("XYZ", obj.get("rpy_deg", [0.0, 0.0, 0.0]), degrees=True).as_matrix()
    local = (np.atleast_2d(p) - obj["center"]) @ rot  # R^T (p - c)
    kind = obj["type"]
    if kind == "mesh":
        return -trimesh.proximity.signed_distance(mesh, local)
    if kind == "sphere":
        return np.linalg.norm(local, axis=1) - obj["radius"]
    if kind == "capsule":
        axis = np.c_[np.zeros((len(local), 2)), np.clip(local[:, 2], -obj["length"] / 2, obj["length"] / 2)]
        return np.linalg.norm(local - axis, axis=1) - obj["radius"]
    if kind == "cube":
        q = np.abs(local) - np.asarray(obj["dims"]) / 2.0
    else:
        q = np.c_[np.hypot(local[:, 0], local[:, 1]) - obj["radius"], np.abs(local[:, 2]) - obj["height"] / 2.0]
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


def _segments(urdf: yourdfpy.URDF, palm: str, tips: list[str], tip_points: dict, joints: dict) -> list[list[tuple]]:
    """Per finger, its links' axis segments (mm, palm frame) at the joint values, by yourdfpy:
    from each movable joint's child frame to the next movable joint's origin, the last to the
    tip link's origin (or its tip point)."""
    urdf.update_cfg({j: joints[j] for j in urdf.actuated_joint_names if j in joints})
    frame = lambda link: urdf.get_transform(link, palm)  # noqa: E731
    by_child = {j.child: j for j in urdf.robot.joints}
    out = []
    for tip in tips:
        chain, link = [], tip
        while link != palm:
            chain.append(by_child[link])
            link = by_child[link].parent
        movable = [j for j in reversed(chain) if j.type != "fixed"]
        ends = [frame(j.parent) @ j.origin for j in movable[1:]]
        last = frame(tip) @ np.r_[np.asarray(tip_points.get(tip, (0.0, 0.0, 0.0))) / 1000.0, 1.0]
        ends = [e[:3, 3] for e in ends] + [last[:3]]
        out.append([(frame(j.child)[:3, 3] * 1000.0, e * 1000.0) for j, e in zip(movable, ends)])
    return out


def _closest_on_segment(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    d = b - a
    t = 0.0 if d @ d == 0 else float(np.clip((p - a) @ d / (d @ d), 0.0, 1.0))
    return a + t * d


def _case(tmp: Path, name: str) -> tuple[dict, list[dict], list[dict]]:
    urdf, extra, poses = HANDS[name]
    _meshes(tmp)
    (tmp / f"{name}.yaml").write_text(f"name: {name}\nurdf: {urdf}\n{extra}")
    cfg = tmp / f"{name}_grasps.yaml"
    cfg.write_text(f"hand: {name}.yaml\nposes:\n" + "".join(f"  - {p}\n" for p in poses))
    config, hand = load_grasp_config(cfg)
    rows = grasp_table(config, hand).to_pylist()
    objects = []
    for p in config.poses:
        o = p.object.model_dump()
        o["center"], o["rpy_deg"] = np.asarray(p.center), np.asarray(p.rpy(p.object))
        objects.append((o, p.object._mesh))
    return hand, rows, [o for o in objects]


@pytest.mark.parametrize("name", sorted(HANDS))
def test_closed_hands_touch_the_surface_once_per_region_and_never_sink_in(tmp_path: Path, name: str) -> None:
    hand, rows, objects = _case(tmp_path, name)
    assert [r["grasp_id"] for r in rows] == [p.split(",")[0].removeprefix("{id: ") for p in HANDS[name][2]], "every pose grasped"
    urdf = yourdfpy.URDF.load(str(HANDS[name][0]), load_meshes=False, build_collision_scene_graph=False)
    tips, radius = hand._info["tips"], hand._info["link_radius"]
    names = hand._info["joints"]
    for row, (obj, mesh_data) in zip(rows, objects):
        mesh = trimesh.Trimesh(mesh_data.vertices, mesh_data.faces) if mesh_data is not None else None
        where = f"{name} {row['grasp_id']}"
        points, normals = np.asarray(row["points"]), np.asarray(row["normals"])
        assert len(points) >= 1, where
        # on the surface, one per region
        np.testing.assert_allclose(_sdf(obj, points, mesh), 0.0, atol=1e-6, err_msg=where)
        gaps = np.linalg.norm(points[:, None] - points[None], axis=2) + np.eye(len(points)) * 1e9
        assert gaps.min() >= MERGE, where
        # the normal points into the object: stepping out along -n grows the distance one for one
        for p, n in zip(points, normals):
            eps, h = 1e-3, 1e-6
            q = p - eps * n
            grad = np.array([(_sdf(obj, q + h * e, mesh) - _sdf(obj, q - h * e, mesh))[0] / (2 * h) for e in np.eye(3)])
            assert abs(_sdf(obj, q, mesh)[0] - eps) < 1e-6 and np.linalg.norm(grad + n) < 1e-3, (where, p, n, grad)
        # the posture as written, posed by yourdfpy: contacts on their link's capsule, no link sunk in
        si = {n: v / 1000.0 if k == "prismatic" else v for n, k, v in zip(names, hand._info["joint_kinds"], row["joints"])}
        segs = _segments(urdf, hand.palm, tips, hand.tip or {}, si)
        for p, f, k in zip(points, row["finger"], row["link"]):
            if k == 0:
                continue
            a, b = segs[f - 1][k - 1]
            gap = np.linalg.norm(p - _closest_on_segment(a, b, p))
            assert radius[f - 1] - 1e-6 <= gap <= radius[f - 1] + TOL + 1e-6, (where, f, k, gap)
        for f, finger in enumerate(segs):
            for a, b in finger:
                along = a + np.linspace(0.0, 1.0, 200)[:, None] * (b - a)
                assert _sdf(obj, along, mesh).min() >= radius[f] - TOL - 1e-6, (where, f)


def test_the_posture_columns_re_pose_the_grasp(tmp_path: Path) -> None:
    """``motors`` and ``joints`` of a written grasp give back its contacts' labels' points."""
    hand, rows, _ = _case(tmp_path, "gripper3")
    for row in rows:
        labels = np.c_[row["finger"], row["link"], row["alpha"]].astype(float)
        again = _core.contact_grasps(hand.core(), np.asarray(row["motors"]), [{"contacts": labels, "center": np.asarray(row["center"])}])[0]
        np.testing.assert_allclose(_core.hand_info(hand.core(), np.asarray(row["motors"]))["joint_angles"], row["joints"], atol=0)
        # the labels lie on the link axes, r + tol from the surface points
        gaps = np.linalg.norm(np.asarray(again["points"]) - np.asarray(row["points"]), axis=1)
        np.testing.assert_allclose(gaps[np.asarray(row["link"]) > 0], 3.0 + TOL, atol=1e-6)


def test_a_mesh_of_a_shape_grasps_as_the_shape(tmp_path: Path) -> None:
    """The Vizzy hand by surface detection on the 60 mm cube and on its 12-triangle mesh, over
    the cube60 grid: the same labels, points within 1e-9 mm."""
    vizzy = (REPO / "grasps" / "hands" / "vizzy.yaml").read_text()
    (tmp_path / "hand.yaml").write_text(
        vizzy.replace("detection: reference", "detection: surface").replace("reference_quirks: true", "reference_quirks: false")
    )
    trimesh.creation.box(extents=(60.0, 60.0, 60.0)).export(tmp_path / "cube.stl")
    poses = [f"  - {{id: '{x},{y}', center: [{x}, {y}, 30.5]}}\n" for x in range(65, 84, 3) for y in range(-25, 4, 4)]
    rows = {}
    for kind, obj in (("cube", "{type: cube, dims: [60, 60, 60]}"), ("mesh", "{type: mesh, file: cube.stl}")):
        cfg = tmp_path / f"{kind}.yaml"
        cfg.write_text(f"hand: hand.yaml\nobject: {obj}\nposes:\n" + "".join(poses))
        rows[kind] = grasp_table(*load_grasp_config(cfg)).to_pylist()
    assert len(rows["cube"]) == len(rows["mesh"]) == 56
    for a, b in zip(rows["cube"], rows["mesh"]):
        assert (a["grasp_id"], a["finger"], a["link"]) == (b["grasp_id"], b["finger"], b["link"])
        np.testing.assert_allclose(a["points"], b["points"], atol=1e-9, rtol=0, err_msg=a["grasp_id"])
        np.testing.assert_allclose(a["normals"], b["normals"], atol=1e-9, rtol=0, err_msg=a["grasp_id"])


def _mesh_config(tmp: Path, mesh_line: str, hand: str = "") -> Path:
    (tmp / "g3.yaml").write_text(f"name: g3\nurdf: {REPO / 'grasps' / 'hands' / 'gripper3.urdf'}\npalm: palm\n{hand}")
    cfg = tmp / "grasps.yaml"
    cfg.write_text(f"hand: g3.yaml\nobject: {mesh_line}\nposes:\n  - {{id: a, center: [0, 0, 30]}}\n")
    return cfg


@pytest.mark.parametrize(
    ("content", "why"),
    [
        (b"", "the file holds no triangles"),
        (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n", None),
        (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex nan 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid x\n", "vertex 2 is not finite"),
        (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 2 0 0\nendloop\nendfacet\nendsolid x\n", "every triangle is degenerate"),
        (b"\x00\x01garbage that is no mesh", "the file holds no triangles"),
    ],
)
def test_bad_meshes_are_refused_in_one_line(tmp_path: Path, pgr, content: bytes, why: str | None) -> None:
    """Each problem of a mesh file: exit 2, one line naming the config key and the mesh file,
    nothing written. (One open triangle is a mesh, without an inside: it is accepted.)"""
    (tmp_path / "m.stl").write_bytes(content)
    cfg = _mesh_config(tmp_path, "{type: mesh, file: m.stl}")
    out = tmp_path / "out.parquet"
    code, _, err = pgr("grasp", cfg, "-o", out)
    if why is None:
        assert "not watertight" in err
        return
    assert code == 2 and not out.exists(), err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"pgr: error: {cfg}: line 2: key 'object.file': mesh file {tmp_path / 'm.stl'}: ") and why in err, err


def test_meshes_over_the_caps_and_missing_files_are_refused(tmp_path: Path, pgr, monkeypatch) -> None:
    out = tmp_path / "out.parquet"
    with open(tmp_path / "huge.stl", "wb") as f:  # a sparse file over the byte cap: never read
        f.truncate(300 * 2**20)
    code, _, err = pgr("grasp", _mesh_config(tmp_path, "{type: mesh, file: huge.stl}"), "-o", out)
    assert code == 2 and "over the mesh size cap" in err and not out.exists(), err
    code, _, err = pgr("grasp", _mesh_config(tmp_path, "{type: mesh, file: nowhere.stl}"), "-o", out)
    assert code == 2 and "nowhere.stl" in err and err.count("\n") == 1, err
    trimesh.creation.box(extents=(50.0, 50.0, 50.0)).export(tmp_path / "box.stl")
    import pgr_cli.mesh

    monkeypatch.setattr(pgr_cli.mesh, "MAX_MESH_TRIANGLES", 11)
    code, _, err = pgr("grasp", _mesh_config(tmp_path, "{type: mesh, file: box.stl}"), "-o", out)
    assert code == 2 and "12 triangles, over the cap of 11" in err, err
    monkeypatch.undo()
    # reference detection takes no mesh; a tip naming no tip link is refused at its key
    code, _, err = pgr("grasp", _mesh_config(tmp_path, "{type: mesh, file: box.stl}", "closing: {detection: reference}\n"), "-o", out)
    assert code == 2 and "needs surface detection" in err and err.count("\n") == 1, err
    code, _, err = pgr("grasp", _mesh_config(tmp_path, "{type: mesh, file: box.stl}", "tip: {nolink: [0, 0, 10]}\n"), "-o", out)
    assert code == 2 and "g3.yaml: line 4: key 'tip.nolink'" in err and "is not a tip link" in err, err
    assert not out.exists()
    code, _, err = pgr("grasp", _mesh_config(tmp_path, "{type: mesh, file: box.stl}"), "-o", out)
    assert code == 0 and out.exists(), err


def test_a_mesh_posegrid_with_noise_scores_as_the_shape(tmp_path: Path, pgr) -> None:
    """``pgr posegrid`` with pose noise on gripper3: a 50 mm cube and its 12-triangle mesh give
    the same grid (PGR, variations, noise statistics) to 1e-9; every cell's status is ok."""

    trimesh.creation.box(extents=(50.0, 50.0, 50.0)).export(tmp_path / "box50.stl")
    body = (
        "grid: {x: {start: -3, stop: 3, step: 3}, y: {start: 0, stop: 0, step: 1}, z: 30}\n"
        "variation: {method: per_side, pos_step_mm: 2, rot_step_deg: 2, kmax: 2, psi: 3}\n"
        "noise: {samples: 4, seed: 3}\nheuristic: h4\n"
    )
    grids = {}
    for kind, obj in (("cube", "{type: cube, dims: [50, 50, 50]}"), ("mesh", "{type: mesh, file: box50.stl}")):
        cfg = tmp_path / f"{kind}.yaml"
        cfg.write_text(f"hand: {REPO / 'grasps' / 'hands' / 'gripper3.yaml'}\nobject: {obj}\n{body}")
        out = tmp_path / f"{kind}.parquet"
        code, _, err = pgr("posegrid", cfg, "-o", out)
        assert code == 0, err
        grids[kind] = pq.read_table(out)
    a, b = grids["cube"], grids["mesh"]
    assert a.num_rows == 3 and a["status"].to_pylist() == b["status"].to_pylist() == ["ok"] * 3
    assert min(a["pgr"].to_pylist()) > 0
    for col in a.column_names:
        if col in ("seconds", "status", "best_states"):
            continue
        np.testing.assert_allclose(np.asarray(a[col].to_pylist(), dtype=float), np.asarray(b[col].to_pylist(), dtype=float), rtol=1e-9, atol=1e-9, err_msg=col)


def test_posegrid_plots_a_mesh_object(tmp_path: Path, pgr) -> None:
    """``pgr posegrid --plots`` draws the grasp of a mesh object (its triangles)."""
    trimesh.creation.icosphere(subdivisions=3, radius=24.0).export(tmp_path / "ball.ply")
    cfg = tmp_path / "grid.yaml"
    cfg.write_text(
        f"hand: {REPO / 'grasps' / 'hands' / 'gripper3.yaml'}\nobject: {{type: mesh, file: ball.ply}}\n"
        "grid: {x: {start: 0, stop: 2, step: 2}, y: {start: 0, stop: 0, step: 1}, z: 40}\n"
        "variation: {method: per_side, kmax: 1}\n"
    )
    code, _, err = pgr("posegrid", cfg, "-o", tmp_path / "g.parquet", "--plots", tmp_path / "figs")
    assert code == 0, err
    assert (tmp_path / "figs").is_dir() and any(p.name.endswith(".png") and "grasp" in p.name for p in (tmp_path / "figs").iterdir()), list(
        (tmp_path / "figs").iterdir()
    )


def test_a_density_gives_the_weight_of_its_volume(tmp_path: Path) -> None:
    """``density_kg_m3`` on the object: mass = density x volume (a 50 mm cube of water:
    0.125 kg), the same wrench as ``mass_kg: 0.125``, for the cube and its watertight mesh; the
    load acts at the mesh's centre of mass."""
    trimesh.creation.box(extents=(50.0, 50.0, 50.0)).export(tmp_path / "box50.stl")
    hand = REPO / "grasps" / "hands" / "gripper3.yaml"
    wrenches = {}
    for kind, obj, extra in (
        ("mass", "{type: cube, dims: [50, 50, 50]}", "mass_kg: 0.125\n"),
        ("cube", "{type: cube, dims: [50, 50, 50], density_kg_m3: 1000}", ""),
        ("mesh", "{type: mesh, file: box50.stl, density_kg_m3: 1000}", ""),
    ):
        cfg = tmp_path / f"{kind}.yaml"
        cfg.write_text(f"hand: {hand}\nobject: {obj}\n{extra}poses:\n  - {{id: a, center: [0, 0, 30], rpy_deg: [0, 0, 10]}}\n")
        config, h = load_grasp_config(cfg)
        assert config.mass() == pytest.approx(0.125, rel=1e-12)
        wrenches[kind] = np.asarray(grasp_table(config, h).to_pylist()[0]["wrench"])
    np.testing.assert_allclose(wrenches["cube"], wrenches["mass"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(wrenches["mesh"], wrenches["mass"], rtol=1e-9, atol=1e-9)
    assert abs(wrenches["mass"][2]) == pytest.approx(0.125 * 9.81, rel=1e-3)


def test_load_curve_of_a_mesh_grasp_is_the_shapes(tmp_path: Path, pgr) -> None:
    """``pgr load-curve`` on grasps of a 50 mm cube and of its mesh (water: 0.125 kg, the load at
    the centre of mass): the same mass held by each grasp, printed and plotted."""
    trimesh.creation.box(extents=(50.0, 50.0, 50.0)).export(tmp_path / "box50.stl")
    hand = REPO / "grasps" / "hands" / "gripper3.yaml"
    held = {}
    for kind, obj in (("cube", "{type: cube, dims: [50, 50, 50], density_kg_m3: 1000}"), ("mesh", "{type: mesh, file: box50.stl, density_kg_m3: 1000}")):
        cfg = tmp_path / f"{kind}.yaml"
        cfg.write_text(f"hand: {hand}\nobject: {obj}\nposes:\n  - {{id: a, center: [0, 0, 30], rpy_deg: [0, 0, 10]}}\n  - {{id: b, center: [3, 0, 30]}}\n")
        code, _, err = pgr("grasp", cfg, "-o", tmp_path / f"{kind}.parquet")
        assert code == 0, err
        code, out, err = pgr("load-curve", tmp_path / f"{kind}.parquet", "-g", "a", "-g", "b", "-o", tmp_path / f"{kind}.png")
        assert code == 0 and (tmp_path / f"{kind}.png").exists(), err
        held[kind] = [float(m) for m in re.findall(r"holds ([0-9.]+) kg", out)]
    assert len(held["cube"]) == 2 and max(held["cube"]) > 0.1, held
    np.testing.assert_allclose(held["mesh"], held["cube"], rtol=1e-3, atol=1e-3)


def test_a_start_below_a_lower_limit_is_brought_into_it(tmp_path: Path) -> None:
    """The Allegro hand with its 16 joints as motors from the zero posture: the thumb's
    joint_12.0 (lower limit 0.263 rad) starts at its limit instead of blocking every motor."""
    (tmp_path / "allegro.yaml").write_text(f"name: allegro\nurdf: {ERD / 'allegro_right_hand.urdf'}\npalm: palm_link\nlink_radius: 12\n")
    cfg = tmp_path / "g.yaml"
    cfg.write_text("hand: allegro.yaml\nobject: {type: sphere, radius: 35}\nposes:\n  - {id: a, center: [62, 0, 60]}\n")
    config, hand = load_grasp_config(cfg)
    row = grasp_table(config, hand).to_pylist()[0]
    names = hand.motor_names()
    assert 0.263 <= row["motors"][names.index("joint_12.0")] <= 1.396  # from its lower limit, within its range
    lower, upper = np.asarray(hand._info["lower"]), np.asarray(hand._info["upper"])
    assert np.all(np.asarray(row["joints"]) >= lower - 1e-12) and np.all(np.asarray(row["joints"]) <= upper + 1e-12)
    assert sum(m != 0.0 for m in row["motors"]) >= 4


def test_meshes_of_a_cylinder_converge_to_it(tmp_path: Path) -> None:
    """The Vizzy hand (surface detection) on a 60 x 60 mm cylinder and on meshes of it of 32,
    128 and 512 sections: the same labels, contact points closer with every refinement, within
    0.01 mm at 512 sections (benchmarks/closing.py tabulates the sphere and PGR too)."""
    vizzy = (REPO / "grasps" / "hands" / "vizzy.yaml").read_text()
    (tmp_path / "hand.yaml").write_text(
        vizzy.replace("detection: reference", "detection: surface").replace("reference_quirks: true", "reference_quirks: false")
    )
    poses = "".join(f"  - {{id: '{x},{y}', center: [{x}, {y}, 30.5]}}\n" for x in (68, 74) for y in (-9, -1))
    rows = {}
    for n in (0, 32, 128, 512):
        obj = "{type: cylinder, radius: 30, height: 60}"
        if n:
            trimesh.creation.cylinder(radius=30.0, height=60.0, sections=n).export(tmp_path / f"c{n}.stl")
            obj = f"{{type: mesh, file: c{n}.stl}}"
        cfg = tmp_path / f"c{n}.yaml"
        cfg.write_text(f"hand: hand.yaml\nobject: {obj}\nposes:\n{poses}")
        rows[n] = grasp_table(*load_grasp_config(cfg)).to_pylist()
    errors = []
    for n in (32, 128, 512):
        assert [(r["finger"], r["link"]) for r in rows[n]] == [(r["finger"], r["link"]) for r in rows[0]], n
        errors.append(max(float(np.abs(np.asarray(a["points"]) - np.asarray(b["points"])).max()) for a, b in zip(rows[0], rows[n])))
    assert errors[0] > errors[1] > errors[2] and errors[2] < 0.01, errors


def _posegrid(pgr, tmp: Path, config: str):
    """``pgr posegrid`` on a config's text: the GRID table and what it printed (exit 0)."""
    cfg = tmp / "grid.yaml"
    cfg.write_text(config)
    code, out, err = pgr("posegrid", cfg, "-o", tmp / "g.parquet")
    assert code == 0, err
    return pq.read_table(tmp / "g.parquet"), out


def test_a_grid_cell_overlapping_the_open_hand_is_scored_0_with_its_status(tmp_path: Path, pgr) -> None:

    grid, out = _posegrid(
        pgr,
        tmp_path,
        f"hand: {REPO / 'grasps' / 'hands' / 'gripper3.yaml'}\nobject: {{type: sphere, radius: 24}}\n"
        "grid: {x: {start: 0, stop: 25, step: 25}, y: {start: 0, stop: 0, step: 1}, z: 40}\n"
        "variation: {method: per_side, kmax: 1}\n",
    )
    status = grid["status"].to_pylist()
    assert status[0] == "ok" and status[1].startswith("overlap: the object overlaps the open hand at f1_"), status
    assert grid["pgr"].to_pylist()[1] == 0.0
    assert "1 of 2 cells gave no grasp (overlap): PGR 0, see the status column" in out


def test_a_config_chooses_surface_detection_for_a_reference_hand(tmp_path: Path, pgr) -> None:
    """The Vizzy hand file closes by reference detection, which takes no mesh; a config's
    ``detection: surface`` closes it on a mesh, as on the cube it meshes."""
    trimesh.creation.box(extents=(60.0, 60.0, 60.0)).export(tmp_path / "cube.stl")
    vizzy = REPO / "grasps" / "hands" / "vizzy.yaml"
    rows = {}
    for kind, obj in (("cube", "{type: cube, dims: [60, 60, 60]}"), ("mesh", "{type: mesh, file: cube.stl}")):
        cfg = tmp_path / f"{kind}.yaml"
        cfg.write_text(f"hand: {vizzy}\nobject: {obj}\ndetection: surface\nposes:\n  - {{id: a, center: [71, -5, 30.5]}}\n")
        code, _, err = pgr("grasp", cfg, "-o", tmp_path / f"{kind}.parquet")
        assert code == 0, err
        rows[kind] = pq.read_table(tmp_path / f"{kind}.parquet").to_pylist()[0]
    np.testing.assert_allclose(rows["mesh"]["points"], rows["cube"]["points"], atol=1e-9)
    cfg.write_text(f"hand: {vizzy}\nobject: {{type: mesh, file: cube.stl}}\nposes:\n  - {{id: a, center: [71, -5, 30.5]}}\n")
    code, _, err = pgr("grasp", cfg, "-o", tmp_path / "x.parquet")
    assert code == 2 and "needs surface detection" in err


def _part_sdf(p: np.ndarray, frame: np.ndarray, half: np.ndarray | float) -> np.ndarray:
    """Signed distance (mm) of points ``p`` to a box of half extents ``half`` (a sphere of
    radius ``half`` when it is a number) posed by ``frame`` (4x4, mm)."""
    local = (np.atleast_2d(p) - frame[:3, 3]) @ frame[:3, :3]
    if np.isscalar(half):
        return np.linalg.norm(local, axis=1) - half
    q = np.abs(local) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


def _part_surface(frame: np.ndarray, half: np.ndarray | float) -> np.ndarray:
    """Points (mm) on the surface of a box or sphere posed by ``frame``: a 9 x 9 grid on each
    face, or a 12 x 24 latitude-longitude net."""
    if np.isscalar(half):
        t, f = np.meshgrid(np.linspace(0, np.pi, 12), np.linspace(0, 2 * np.pi, 24))
        local = half * np.c_[(np.sin(t) * np.cos(f)).ravel(), (np.sin(t) * np.sin(f)).ravel(), np.cos(t).ravel()]
    else:
        u, v = np.meshgrid(np.linspace(-1, 1, 9), np.linspace(-1, 1, 9))
        faces = []
        for ax in range(3):
            for side in (-1.0, 1.0):
                local = np.zeros((u.size, 3))
                o = [i for i in range(3) if i != ax]
                local[:, ax], local[:, o[0]], local[:, o[1]] = side * half[ax], u.ravel() * half[o[0]], v.ravel() * half[o[1]]
                faces.append(local)
        local = np.vstack(faces)
    return local @ frame[:3, :3].T + frame[:3, 3]


def test_links_of_collision_boxes_touch_and_never_sink_in(tmp_path: Path) -> None:
    """``link_geometry: collision``: the Allegro hand's links are its URDF's collision boxes
    (and its fingertips' spheres). Checked with yourdfpy's frames and numpy: every contact on
    the object's surface and within the tolerance of a part of its link; no part's surface
    deeper in the object than the tolerance."""
    urdf_path, extra, _ = HANDS["allegro"]
    (tmp_path / "allegro.yaml").write_text(f"name: allegro\nurdf: {urdf_path}\n{extra.replace('link_radius: 12', 'link_geometry: collision')}")
    cfg = tmp_path / "g.yaml"
    cfg.write_text(
        "hand: allegro.yaml\nposes:\n"
        "  - {id: sphere, center: [62, 0, 60], object: {type: sphere, radius: 35}}\n"
        "  - {id: cube, center: [55, 0, 60], rpy_deg: [0, 0, 10], object: {type: cube, dims: [50, 50, 50]}}\n"
        "  - {id: cylinder, center: [50, 0, 70], rpy_deg: [90, 0, 0], object: {type: cylinder, radius: 25, height: 140}}\n"
    )
    config, hand = load_grasp_config(cfg)
    rows = grasp_table(config, hand).to_pylist()
    assert len(rows) == 3
    urdf = yourdfpy.URDF.load(str(urdf_path), load_meshes=False, build_collision_scene_graph=False)
    by_child = {j.child: j for j in urdf.robot.joints}
    for row, pose in zip(rows, config.poses):
        obj = pose.object.model_dump()
        obj["center"], obj["rpy_deg"] = np.asarray(pose.center), np.asarray(pose.rpy(pose.object))
        urdf.update_cfg({j: v for j, v in zip(hand._info["joints"], row["joints"]) if j in urdf.actuated_joint_names})
        boxes: list[list[list[tuple]]] = []  # per finger, per link: (frame mm, half extents)
        for tip in hand._info["tips"]:
            chain, link = [], tip
            while link != hand.palm:
                chain.append(by_child[link])
                link = by_child[link].parent
            links: list[list[tuple]] = []
            for j in reversed(chain):
                if j.type != "fixed":
                    links.append([])
                if links:
                    for c in urdf.link_map[j.child].collisions:
                        frame = urdf.get_transform(j.child, hand.palm) @ (c.origin if c.origin is not None else np.eye(4))
                        frame[:3, 3] *= 1000.0
                        g = c.geometry
                        links[-1].append((frame, np.asarray(g.box.size) * 500.0 if g.box is not None else g.sphere.radius * 1000.0))
            boxes.append(links)
        points = np.asarray(row["points"])
        np.testing.assert_allclose(_sdf(obj, points, None), 0.0, atol=1e-6, err_msg=row["grasp_id"])
        for p, f, k in zip(points, row["finger"], row["link"]):
            if k == 0:
                continue
            gap = min(_part_sdf(p, fr, h)[0] for fr, h in boxes[f - 1][k - 1])
            assert -1e-6 <= gap <= TOL + 1e-6, (row["grasp_id"], f, k, gap)
        for finger in boxes:
            for link in finger:
                for fr, h in link:
                    assert _sdf(obj, _part_surface(fr, h), None).min() >= -TOL - 1e-6, row["grasp_id"]


def _allegro_with_mesh_boxes(tmp: Path) -> tuple[Path, int]:
    """The Allegro URDF with every collision box a mesh file: a box mesh made by trimesh,
    at twice its size with ``scale="0.5 0.5 0.5"``, named ``package://allegro_meshes/...``
    (found through ``package_dirs``) or by a path relative to the URDF (every third)."""

    text = (ERD / "allegro_right_hand.urdf").read_text()
    (tmp / "pkgs" / "allegro_meshes").mkdir(parents=True)
    (tmp / "urdf" / "meshes").mkdir(parents=True)
    count = 0

    def mesh(m: re.Match) -> str:
        nonlocal count
        count += 1
        size = 2.0 * np.asarray([float(v) for v in m.group(1).split()])
        box = trimesh.creation.box(extents=size)
        if count % 3:
            box.export(tmp / "pkgs" / "allegro_meshes" / f"box{count}.stl")
            name = f"package://allegro_meshes/box{count}.stl"
        else:
            box.export(tmp / "urdf" / "meshes" / f"box{count}.stl")
            name = f"meshes/box{count}.stl"
        return f'<mesh filename="{name}" scale="0.5 0.5 0.5"/>'

    text = re.sub(r"<collision>(.*?)</collision>", lambda c: re.sub(r'<box size="([^"]+)"\s*/>', mesh, c.group(0)), text, flags=re.S)
    (tmp / "urdf" / "allegro.urdf").write_text(text)
    return tmp / "urdf" / "allegro.urdf", count


def test_collision_meshes_are_their_convex_hulls(tmp_path: Path, pgr) -> None:
    """Collision meshes found through ``package_dirs`` or relative to the URDF, with the URDF's
    ``scale``: a box mesh is its convex hull, the box, so the hand grasps as with the URDF's
    collision boxes (same contact labels, points within 1e-6 mm, same joints within 1e-6)."""
    urdf_path, extra, _ = HANDS["allegro"]
    meshed, n = _allegro_with_mesh_boxes(tmp_path)
    assert n >= 16
    geometry = extra.replace("link_radius: 12", "link_geometry: collision")
    (tmp_path / "boxes.yaml").write_text(f"name: allegro\nurdf: {urdf_path}\n{geometry}")
    (tmp_path / "meshes.yaml").write_text(f"name: allegro\nurdf: {meshed}\npackage_dirs: [pkgs]\n{geometry}")
    poses = (
        "poses:\n  - {id: sphere, center: [62, 0, 60], object: {type: sphere, radius: 35}}\n"
        "  - {id: cube, center: [55, 0, 60], rpy_deg: [0, 0, 10], object: {type: cube, dims: [50, 50, 50]}}\n"
    )
    rows = {}
    for hand_file in ("boxes", "meshes"):
        (tmp_path / f"{hand_file}_g.yaml").write_text(f"hand: {hand_file}.yaml\n{poses}")
        config, hand = load_grasp_config(tmp_path / f"{hand_file}_g.yaml")
        rows[hand_file] = grasp_table(config, hand).to_pylist()
        assert sum(sum(f) for f in hand._info["collision_parts"]) >= n - 4, hand_file  # the palm's boxes are not finger links
    assert len(rows["boxes"]) == 2
    for a, b in zip(rows["boxes"], rows["meshes"]):
        assert (a["finger"], a["link"]) == (b["finger"], b["link"])
        np.testing.assert_allclose(b["points"], a["points"], atol=1e-6)
        np.testing.assert_allclose(b["joints"], a["joints"], atol=1e-6)
    # pgr hand show names each finger's shapes and draws them
    code, out, err = pgr("hand", "show", tmp_path / "meshes.yaml", "--motors", "0.5,0.5,0.5,0.5", "--plot", tmp_path / "hand.png")
    assert code == 0 and (tmp_path / "hand.png").stat().st_size > 10_000, err
    assert out.count("(collision 4 hulls, 1 sphere)") == 4, out
    # a mesh that is not where the URDF says: one line naming the URDF, the link and the file
    kept = {f: f.read_bytes() for f in (tmp_path / "pkgs" / "allegro_meshes").iterdir()}
    for f in kept:
        f.unlink()
    code, out, err = pgr("grasp", str(tmp_path / "meshes_g.yaml"), "-o", str(tmp_path / "x.parquet"))
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert str(meshed) in err and "link 'link_" in err and "not found" in err and "package_dirs" in err, err
    assert re.search(r"collision mesh package://allegro_meshes/box\d+\.stl not found", err), err
    assert not (tmp_path / "x.parquet").exists()
    for f in kept:  # a file that holds no triangles
        f.write_text("solid nothing\nendsolid nothing\n")
    code, out, err = pgr("grasp", str(tmp_path / "meshes_g.yaml"), "-o", str(tmp_path / "x.parquet"))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "collision mesh" in err and "no triangles" in err, err


@pytest.mark.parametrize(
    ("hand", "extra", "grid"),
    [
        (REPO / "grasps" / "hands" / "vizzy.yaml", "detection: surface\n", "x: {start: 65, stop: 77, step: 6}, y: {start: -13, stop: -1, step: 6}, z: 28"),
        (REPO / "grasps" / "hands" / "gripper3.yaml", "", "x: {start: -6, stop: 6, step: 3}, y: {start: 0, stop: 0, step: 1}, z: 32"),
    ],
)
def test_a_real_mesh_goes_through_posegrid_with_noise(tmp_path: Path, pgr, hand: Path, extra: str, grid: str) -> None:
    """robosuite's lemon (a 528-triangle STL in metres) in a pose grid with pose noise: the Vizzy
    hand (surface detection) and gripper3 grasp it in every cell; the best cell's grasp, made
    again by ``pgr grasp``, has its contacts on the lemon's surface (trimesh's signed distance),
    its normals into it, no two closer than the merge distance."""
    from pgr_cli.mesh import load_mesh

    obj = f"{{type: mesh, file: {LEMON}, units: m, scale: 1.4, rpy_deg: [0, 90, 0]}}"
    table, _ = _posegrid(
        pgr,
        tmp_path,
        f"hand: {hand}\nobject: {obj}\n{extra}grid: {{{grid}}}\n"
        "variation: {method: per_side, pos_step_mm: 3, rot_step_deg: 1.6, kmax: 2, psi: 3}\n"
        "noise: {samples: 4, seed: 1}\nheuristic: h4\n",
    )
    g = table.to_pylist()
    assert g and all(r["status"] == "ok" and r["n_contacts"] >= 2 for r in g), g
    assert sum(r["pgr"] > 1 for r in g) >= 2 and all(0 <= r["p_success"] <= 1 for r in g if r["pgr"] > 3), g  # P(success): PGR > psi
    best = max(g, key=lambda r: r["pgr"])
    center = [best["x_mm"], best["y_mm"], best["z_mm"]]
    one = tmp_path / "one.yaml"
    one.write_text(f"hand: {hand}\nobject: {obj}\n{extra}poses:\n  - {{id: best, center: {center}}}\n")
    code, _, err = pgr("grasp", one, "-o", tmp_path / "one.parquet")
    assert code == 0, err
    row = pq.read_table(tmp_path / "one.parquet").to_pylist()[0]
    data = load_mesh(LEMON, 1.4, "m")
    mesh = trimesh.Trimesh(data.vertices, data.faces)
    shape = {"type": "mesh", "center": np.asarray(center), "rpy_deg": [0.0, 90.0, 0.0]}
    points, normals = np.asarray(row["points"]), np.asarray(row["normals"])
    assert len(points) >= 2
    np.testing.assert_allclose(_sdf(shape, points, mesh), 0.0, atol=1e-6)
    assert (_sdf(shape, points + 0.05 * normals, mesh) < 0).all() and (_sdf(shape, points - 0.05 * normals, mesh) > 0).all()
    gaps = np.linalg.norm(points[:, None] - points[None], axis=2) + np.eye(len(points)) * 1e9
    assert gaps.min() >= MERGE


def test_capsules_and_hulls_have_their_volume_and_need_surface_detection(tmp_path: Path, pgr) -> None:
    """A capsule's and a convex hull's mass from a density (volumes against trimesh's); the
    Vizzy hand file's reference detection refuses a capsule as it does a mesh."""
    hand = REPO / "grasps" / "hands" / "gripper3.yaml"
    cases = (
        ("{type: capsule, radius: 20, length: 30, density_kg_m3: 1000}", trimesh.creation.capsule(height=30, radius=20, count=[128, 128]).volume),
        (f"{{type: mesh, file: {LEMON}, units: m, convex_hull: true, density_kg_m3: 1000}}", trimesh.load(LEMON).convex_hull.volume * 1e9),
    )
    for obj, volume in cases:
        cfg = tmp_path / "c.yaml"
        cfg.write_text(f"hand: {hand}\nobject: {obj}\nposes:\n  - {{id: a, center: [0, 0, 40]}}\n")
        config, _ = load_grasp_config(cfg)
        assert config.mass() == pytest.approx(volume * 1e-6, rel=2e-3), obj
    cfg.write_text(
        f"hand: {REPO / 'grasps' / 'hands' / 'vizzy.yaml'}\nobject: {{type: capsule, radius: 25, length: 30}}\nposes:\n  - {{id: a, center: [71, -5, 30.5]}}\n"
    )
    code, _, err = pgr("grasp", cfg, "-o", tmp_path / "x.parquet")
    assert code == 2 and "a capsule object needs surface detection" in err and err.count("\n") == 1, err
    cfg.write_text(f"hand: {hand}\nobject: {{type: capsule, radius: 25, height: 30}}\nposes:\n  - {{id: a, center: [0, 0, 40]}}\n")
    code, _, err = pgr("grasp", cfg, "-o", tmp_path / "x.parquet")
    assert code == 2 and "a capsule needs 'length'" in err and err.count("\n") == 1, err
