"""Bad URDF hands through the real CLI: each refused with exit code 2, one
``pgr: error:`` line naming the file, the element (joint or link) and the problem, no traceback,
nothing written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import REPO
from helpers import run_pgr
from test_hostile_yaml import VIZZY_TEXT, refused
from urdf_trees import random_tree

GOOD = (REPO / "grasps" / "hands" / "gripper3.urdf").read_text()
HAND = "name: h\nurdf: hand.urdf\npalm: palm\n"
CFG = "hand: hand.yaml\nobject: {type: cube, dims: [50, 50, 50]}\nposes:\n  - {id: a, center: [0, 0, 30]}\n"

J1 = '<joint name="f1_j1" type="revolute">'
EYE34 = "[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]"
CASES = [
    ("malformed XML", GOOD.replace("</robot>", ""), HAND, ("hand.urdf", "not a valid URDF")),
    (
        "missing child link",
        GOOD.replace('<child link="f2_middle"/>', '<child link="f2_nowhere"/>'),
        HAND,
        ("hand.urdf", "joint 'f2_j2'", "child link 'f2_nowhere' does not exist"),
    ),
    (
        "missing parent link",
        GOOD.replace('<parent link="f3_distal"/>', '<parent link="gone"/>'),
        HAND,
        ("hand.urdf", "joint 'f3_tip_joint'", "parent link 'gone' does not exist"),
    ),
    ("two roots", GOOD.replace('<link name="palm"/>', '<link name="palm"/><link name="stray"/>'), HAND, ("hand.urdf", "link 'stray'", "2 roots")),
    (
        "a cycle",
        GOOD.replace("</robot>", '<joint name="back" type="fixed"><parent link="f1_tip"/><child link="palm"/></joint></robot>'),
        HAND,
        ("hand.urdf", "cycle"),
    ),
    (
        "two parents",
        GOOD.replace("</robot>", '<joint name="again" type="fixed"><parent link="f1_tip"/><child link="f2_base"/></joint></robot>'),
        HAND,
        ("hand.urdf", "joint 'again'", "already the child of joint 'f2_mount'"),
    ),
    ("floating joint", GOOD.replace(J1, '<joint name="f1_j1" type="floating">'), HAND, ("hand.urdf", "joint 'f1_j1'", "floating", "not supported")),
    ("planar joint", GOOD.replace(J1, '<joint name="f1_j1" type="planar">'), HAND, ("hand.urdf", "joint 'f1_j1'", "planar")),
    (
        "mimic of a missing joint",
        GOOD.replace('<mimic joint="f2_j1"', '<mimic joint="f9_j1"'),
        HAND,
        ("hand.urdf", "joint 'f2_j2'", "mimics joint 'f9_j1', which does not exist"),
    ),
    (
        "mimic cycle",
        GOOD.replace(
            J1
            + '\n    <parent link="f1_base"/><child link="f1_proximal"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>\n    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/>',
            J1
            + '\n    <parent link="f1_base"/><child link="f1_proximal"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>\n    <limit lower="-0.3" upper="1.6" effort="5" velocity="2"/><mimic joint="f1_j3"/>',
        ),
        HAND,
        ("hand.urdf", "joint 'f1_j1'", "mimic chain is a cycle"),
    ),
    ("zero axis", GOOD.replace('<axis xyz="0 -1 0"/>', '<axis xyz="0 0 0"/>', 1), HAND, ("hand.urdf", "joint 'f1_j1'", "axis is zero")),
    ("non-finite origin", GOOD.replace('<origin xyz="0 0 0.050"', '<origin xyz="0 nan 0.050"', 1), HAND, ("hand.urdf", "joint 'f1_j2'", "non-finite")),
    ("non-finite mimic", GOOD.replace('multiplier="0.8"', 'multiplier="inf"', 1), HAND, ("hand.urdf", "joint 'f1_j2'", "non-finite")),
    # finite multipliers whose product along a mimic chain (f1_j3 -> f1_j2 -> f1_j1) overflows
    (
        "overflowing mimic chain",
        GOOD.replace('multiplier="0.8"', 'multiplier="1e308"').replace('multiplier="0.6"', 'multiplier="1e308"'),
        HAND,
        ("hand.urdf", "joint 'f1_j3'", "multiply to a non-finite number"),
    ),
    # urdf-rs's parse recurses per level: refused before it (20,000 levels overflowed its stack)
    (
        "deep nesting",
        GOOD.replace('<link name="palm"/>', '<link name="palm"/>' + "<x>" * 20000 + "</x>" * 20000),
        HAND,
        ("hand.urdf", "nested deeper than 256 levels"),
    ),
    ("palm missing", GOOD, HAND.replace("palm: palm", "palm: hand_base"), ("hand.yaml", "line 3", "'palm'", "link 'hand_base'", "does not exist")),
    ("tip missing", GOOD, HAND + "tips: [f1_tip, f4_tip]\n", ("hand.yaml", "'tips'", "link 'f4_tip'", "does not exist")),
    (
        "tip not below the palm",
        GOOD,
        HAND.replace("palm: palm", "palm: f1_base") + "tips: [f1_tip, f2_tip]\n",
        ("hand.yaml", "'tips'", "link 'f2_tip'", "not below the palm 'f1_base'"),
    ),
    ("tip without a movable joint", GOOD, HAND + "tips: [f1_base]\n", ("hand.yaml", "'tips'", "link 'f1_base'", "no movable joint")),
    ("motor naming a mimic joint", GOOD, HAND + "motors: [f1_j1, f2_j2, f3_j1]\n", ("hand.yaml", "'motors'", "joint 'f2_j2'", "mimic joint")),
    ("motor naming no joint", GOOD, HAND + "motors: [f1_j1, f2_j1, thumb]\n", ("hand.yaml", "'motors'", "joint 'thumb'", "not a movable joint")),
    ("a leader fixed and a motor", GOOD, HAND + "motors: [f1_j1, f2_j1, f3_j1]\nfixed: {f3_j1: 0.2}\n", ("hand.yaml", "'motors'", "held fixed")),
    ("link radius of no finger", GOOD, HAND + "link_radius: {f1_base: 2}\n", ("hand.yaml", "'link_radius.f1_base'", "link 'f1_base'", "not a tip")),
    ("negative link radius", GOOD, HAND + "link_radius: -1\n", ("hand.yaml", "'link_radius'", "finite and >= 0")),
    (
        "origin of no joint",
        GOOD,
        HAND + f"origins: {{f9_mount: {EYE34}}}\n",
        ("hand.yaml", "line 4", "'origins.f9_mount'", "joint 'f9_mount'", "not a joint of the URDF"),
    ),
    (
        "origin 3x3",
        GOOD,
        HAND + "origins: {f1_mount: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}\n",
        ("hand.yaml", "'origins.f1_mount'", "joint 'f1_mount'", "3x3, expected 4x4 or 3x4"),
    ),
    (
        "origin ragged",
        GOOD,
        HAND + "origins: {f1_mount: [[1, 0, 0, 0], [0, 1, 0], [0, 0, 1, 0]]}\n",
        ("hand.yaml", "'origins.f1_mount'", "joint 'f1_mount'", "ragged"),
    ),
    (
        "origin non-finite",
        GOOD,
        HAND + "origins:\n  f1_j2: [[1, 0, 0, 0], [0, 1, 0, .nan], [0, 0, 1, 0]]\n",
        ("hand.yaml", "line 5", "'origins.f1_j2.1.3'", "finite number"),
    ),
    (
        "origin last row",
        GOOD,
        HAND + "origins: {f1_mount: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1e-9, 1]]}\n",
        ("hand.yaml", "'origins.f1_mount'", "joint 'f1_mount'", "last row", "not 0 0 0 1"),
    ),
    ("origin not a matrix", GOOD, HAND + "origins: {f1_mount: [1, 0, 0, 0]}\n", ("hand.yaml", "'origins.f1_mount", "list")),
    ("origins of a DH hand", GOOD, VIZZY_TEXT + f"origins: {{f1_mount: {EYE34}}}\n", ("hand.yaml", "'origins' belongs to a URDF hand")),
    ("URDF path missing", GOOD, HAND.replace("urdf: hand.urdf", "urdf: nowhere.urdf"), ("hand.yaml", "line 2", "'urdf'", "nowhere.urdf", "no such file")),
    (
        "DH and URDF keys mixed",
        GOOD,
        HAND + "fingers: [{name: a, base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], joints: [{dh: [0, 1, 0, 0], motor: f1_j1}]}]\n",
        ("hand.yaml", "either 'fingers'"),
    ),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_urdf_hand_is_one_located_line(tmp_path: Path, case) -> None:
    _, urdf, hand, needles = case
    (tmp_path / "hand.urdf").write_text(urdf)
    refused(tmp_path, "grasp", CFG, hand, needles=needles)


def test_nesting_up_to_the_limit_is_parsed(tmp_path: Path) -> None:
    """256 levels (the robot element and 255 inside it) pass the nesting check; 257 do not."""
    (tmp_path / "hand.yaml").write_text(HAND)
    for levels, code in ((255, 0), (256, 2)):
        (tmp_path / "hand.urdf").write_text(GOOD.replace('<link name="palm"/>', '<link name="palm"/>' + "<x>" * levels + "</x>" * levels))
        proc = run_pgr("hand", "show", "hand.yaml", cwd=tmp_path, timeout=60)
        assert proc.returncode == code and "Traceback" not in proc.stderr, (levels, proc.stderr)
        assert (code == 0) == ("nested deeper" not in proc.stderr), proc.stderr


def test_more_joints_than_the_model_limit(tmp_path: Path) -> None:
    (tmp_path / "hand.urdf").write_text(random_tree(np.random.default_rng(0), 257))
    refused(tmp_path, "grasp", CFG, HAND, needles=("hand.urdf", "257 movable joints", "at most 256"))


def test_geometry_is_one_warning_line(tmp_path: Path) -> None:
    box = '<visual><geometry><box size="0.01 0.01 0.01"/></geometry></visual>'
    text = GOOD.replace('<link name="f1_tip"/>', f'<link name="f1_tip">{box}</link>').replace('<link name="f2_tip"/>', f'<link name="f2_tip">{box}</link>')
    (tmp_path / "hand.urdf").write_text(text)
    (tmp_path / "hand.yaml").write_text(HAND)
    proc = run_pgr("hand", "show", "hand.yaml", cwd=tmp_path, timeout=60)
    assert proc.returncode == 0, proc.stderr
    warnings = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(warnings) == 1 and "warning" in warnings[0] and "geometry ignored" in warnings[0], proc.stderr


def test_hand_show_refuses_bad_motors(tmp_path: Path) -> None:
    for motors, needle in (("1,2", "2 values for the 3 motors"), ("1,x,2", "comma-separated numbers"), ("1,nan,0", "finite")):
        proc = run_pgr("hand", "show", REPO / "grasps" / "hands" / "gripper3.yaml", "--motors", motors, "--plot", tmp_path / "h.png", timeout=60)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr and needle in proc.stderr, proc.stderr
        assert not (tmp_path / "h.png").exists()


def test_contact_on_a_missing_link_is_located(tmp_path: Path) -> None:
    (tmp_path / "hand.urdf").write_text(GOOD)
    config = "hand: hand.yaml\nmotors: [0.5, 0.5, 0.5]\ncontact_grasps:\n  - id: c\n    contacts: [[1, 3, 1.0], [nowhere, 0, 0, 0], [3, 3, 1.0]]\n"
    refused(tmp_path, "grasp", config, HAND, needles=("cfg.yaml", "line 5", "contact_grasps.0.contacts", "contact 2", "link 'nowhere'"))


def test_joint_values_of_a_mimic_joint_are_refused(tmp_path: Path) -> None:
    (tmp_path / "hand.urdf").write_text(GOOD)
    config = "hand: hand.yaml\njoints: {f1_j1: 0.5, f2_j2: 0.3}\ncontact_grasps:\n  - id: c\n    contacts: [[1, 3, 1.0], [2, 3, 1.0]]\n"
    refused(tmp_path, "grasp", config, HAND, needles=("cfg.yaml", "line 2", "'joints.f2_j2'", "not a motor"))
    config = config.replace("joints: {f1_j1: 0.5, f2_j2: 0.3}", "joints: {f1_j1: 0.5}\nmotors: [0, 0, 0]")
    refused(tmp_path, "grasp", config, HAND, needles=("cfg.yaml", "either 'motors' or 'joints'"))
