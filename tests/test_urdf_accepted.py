"""What a URDF hand file that is accepted gives is what it says: J is the derivative of the
contact points with respect to the joint values on random accepted hands (random trees, mimic
chains, the wrist column, axes of any length, calibrated origins within the rigidity tolerance);
what would break that is refused with one line naming the file, the key or element and the
problem."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO
from test_hostile_yaml import refused
from urdf_trees import hand_file, random_tree

from pgr_cli import _core
from pgr_cli.handfile import load_hand

GOOD = (REPO / "grasps" / "hands" / "gripper3.urdf").read_text()
HAND = "name: h\nurdf: hand.urdf\npalm: palm\n"
CFG = "hand: hand.yaml\nobject: {type: cube, dims: [50, 50, 50]}\nposes:\n  - {id: a, center: [0, 0, 30]}\n"
RIGID_TOL = 1e-3  # docs/guides/hands.md: the rotation part within 1e-3 of a rotation


def _matrix(r: np.ndarray, t) -> str:
    return "[" + ", ".join("[" + ", ".join(f"{v:.17g}" for v in [*r[i], t[i]]) + "]" for i in range(3)) + "]"


def _rot(rng: np.random.Generator) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


SCALED = _matrix(np.eye(3) * 1.01, [0, 0, 0])
SHEARED = _matrix(np.array([[1, 0.01, 0], [0, 1, 0], [0, 0, 1]]), [0, 0, 0])
MIRROR = _matrix(np.diag([1.0, 1.0, -1.0]), [0, 0, 0])
CASES = [
    (
        "origin scaled by 1.01",
        GOOD,
        HAND + f"origins: {{f1_mount: {SCALED}}}\n",
        ("hand.yaml", "'origins.f1_mount'", "joint 'f1_mount'", "not a rotation", "at most 1e-3"),
    ),
    ("origin sheared", GOOD, HAND + f"origins: {{f2_j2: {SHEARED}}}\n", ("hand.yaml", "'origins.f2_j2'", "joint 'f2_j2'", "not a rotation")),
    ("origin a mirror", GOOD, HAND + f"origins: {{f3_j1: {MIRROR}}}\n", ("hand.yaml", "'origins.f3_j1'", "joint 'f3_j1'", "reflection")),
    ("base scaled", GOOD, HAND + f"base: {SCALED}\n", ("hand.yaml", "'base'", "not a rotation")),
    ("base a mirror", GOOD, HAND + f"base: {MIRROR}\n", ("hand.yaml", "'base'", "reflection")),
    ("tip twice", GOOD, HAND + "tips: [f1_tip, f2_tip, f1_tip]\n", ("hand.yaml", "'tips'", "link 'f1_tip'", "named twice")),
    ("tip twice in a row", GOOD, HAND + "tips: [f3_tip, f3_tip]\n", ("hand.yaml", "'tips'", "link 'f3_tip'", "named twice")),
    (
        "a joint named wrist",
        GOOD.replace('name="f2_j1"', 'name="wrist"').replace('joint="f2_j1"', 'joint="wrist"'),
        HAND + "wrist: true\n",
        ("hand.urdf", "joint 'wrist'", "virtual wrist"),
    ),
    ("a fixed joint named wrist", GOOD.replace('name="f1_mount"', 'name="wrist"'), HAND + "wrist: true\n", ("hand.urdf", "joint 'wrist'", "virtual wrist")),
    ("infinite axis", GOOD.replace('<axis xyz="0 -1 0"/>', '<axis xyz="0 -inf 0"/>', 1), HAND, ("hand.urdf", "joint 'f1_j1'", "non-finite")),
]


VIZZY = (REPO / "grasps" / "hands" / "vizzy.yaml").read_text()
THUMB_BASE = """    base: [[-0.2982, 0.0799, -0.9512, 17.5949],
           [0.9187, -0.2462, -0.3087, -54.2112],"""
DH_CFG = "hand: hand.yaml\nobject: {type: cube, dims: [60, 60, 60]}\nposes:\n  - {id: a, center: [71, -5, 30.5]}\n"
DH_CASES = [
    (
        "DH base scaled by 1.01",
        VIZZY.replace(
            THUMB_BASE,
            """    base: [[-0.301182, 0.080699, -0.960712, 17.5949],
           [0.927887, -0.248662, -0.311787, -54.2112],""",
        ),
        ("hand.yaml", "'fingers.0.base'", "finger 'thumb'", "not a rotation"),
    ),
    (
        "DH base a mirror",
        VIZZY.replace(
            THUMB_BASE,
            """    base: [[0.2982, -0.0799, 0.9512, 17.5949],
           [0.9187, -0.2462, -0.3087, -54.2112],""",
        ),
        ("hand.yaml", "'fingers.0.base'", "finger 'thumb'", "reflection"),
    ),
    ("DH finger named twice", VIZZY.replace("  - name: ring", "  - name: index"), ("hand.yaml", "'fingers.3.name'", "'index'", "given twice")),
]


@pytest.mark.parametrize("case", DH_CASES, ids=[c[0] for c in DH_CASES])
def test_a_dh_hand_that_would_be_wrong_is_refused(tmp_path: Path, case) -> None:
    """The same rules for DH hands: a finger's base is a rotation within 1e-3 (the Vizzy bases,
    rounded to 4 decimals, pass), and finger names are unique."""
    _, hand, needles = case
    assert hand != VIZZY
    refused(tmp_path, "grasp", DH_CFG, hand, needles=needles)


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_a_hand_that_would_be_wrong_is_refused(tmp_path: Path, case) -> None:
    _, urdf, hand, needles = case
    (tmp_path / "hand.urdf").write_text(urdf)
    refused(tmp_path, "grasp", CFG, hand, needles=needles)


def test_a_joint_named_wrist_is_fine_without_the_wrist_column(tmp_path: Path) -> None:
    urdf = GOOD.replace('name="f2_j1"', 'name="wrist"').replace('joint="f2_j1"', 'joint="wrist"')
    info = _core.hand_info(load_hand(hand_file(tmp_path, urdf)).core())
    assert "wrist" in info["joints"] and info["joints"].count("wrist") == 1


@pytest.mark.parametrize("scale", ["1e155", "1e300", "1e-200", "1e-300", "7"])
def test_an_axis_of_any_length_is_its_direction(tmp_path: Path, scale: str) -> None:
    """`<axis xyz="0 -S 0"/>` is the axis `0 -1 0` for every finite S (its norm overflowed past
    1e154 and the joint's rotation scaled the finger): FK and J as with the unit axis."""
    long = GOOD.replace('<axis xyz="0 -1 0"/>', f'<axis xyz="0 -{scale} 0"/>')
    assert long != GOOD
    a, b = (load_hand(hand_file(tmp_path, t, n)) for t, n in ((GOOD, "unit"), (long, "long")))
    m = [0.4, 0.9, 1.2]
    ia, ib = _core.hand_info(a.core(), m), _core.hand_info(b.core(), m)
    for oa, ob in zip(ia["origins"], ib["origins"]):
        np.testing.assert_allclose(ob, oa, rtol=0, atol=1e-12)
    g = [{"contacts": np.array([[1, 3, 0.5], [2, 2, 0.3], [3, 1, 1.0]]), "center": np.array([0.0, 0.0, 30.0])}]
    ra, rb = (_core.contact_grasps(h.core(), np.array(m), g)[0] for h in (a, b))
    np.testing.assert_allclose(rb["jacobian"], ra["jacobian"], rtol=0, atol=1e-12)


def _random_hand(tmp_path: Path, rng: np.random.Generator, k: int) -> tuple[Path, float]:
    """A random accepted hand file: a random tree (mimic chains in odd cases), its axes scaled by
    random powers of ten, the wrist column in even cases, and calibrated origins (a rotation
    times I + E, |E| below the tolerance) for a few joints. Returns the file and the summed
    non-rigidity of its origins."""
    text = random_tree(rng, int(rng.integers(4, 13)), mimic=bool(k % 2))
    text = re.sub(
        r'<axis xyz="([^"]+)"/>',
        lambda mt: '<axis xyz="{}"/>'.format(" ".join(f"{float(v) * 10.0 ** rng.integers(-250, 250):.17g}" for v in mt.group(1).split())),
        text,
    )
    joints = re.findall(r'<joint name="(j\d+)"', text)
    extra, dev = "wrist: true\n" if k % 2 == 0 else "", 0.0
    chosen = rng.choice(joints, size=min(3, len(joints)), replace=False)
    lines = []
    for j in chosen:
        e = rng.uniform(-1, 1, (3, 3)) * rng.choice([0.0, 1e-6, 2e-4])
        r = _rot(rng) @ (np.eye(3) + e)
        dev += float(np.abs(r @ r.T - np.eye(3)).max())
        lines.append(f"  {j}: {_matrix(r, rng.uniform(-40, 40, 3))}")
    extra += "origins:\n" + "\n".join(lines) + "\n"
    return hand_file(tmp_path, text, f"h{k}", extra), dev


@pytest.mark.parametrize("k", range(8))
def test_jacobian_is_the_derivative_of_the_points_on_random_accepted_hands(tmp_path: Path, k: int) -> None:
    """Central differences of the core's contact points (every link of every finger and a palm
    contact) against J: 1e-6 relative to J's largest entry for rigid origins, plus a few times
    the origins' non-rigidity (the Jacobian's rule treats their rotation parts as rotations)."""
    rng = np.random.default_rng(100 + k)
    path, dev = _random_hand(tmp_path, rng, k)
    hand = load_hand(path)
    info = _core.hand_info(hand.core())
    contacts = [(f + 1, link + 1, rng.uniform()) for f, js in enumerate(info["finger_joints"]) for link in range(len(js))] + [(1, 0, 0.5)]
    m = rng.uniform(-0.5, 0.5, len(info["motors"]))
    g = [{"contacts": np.array(contacts, dtype=np.float64), "center": np.array([1e4, 0.0, 0.0])}]
    run = _core.contact_grasps(hand.core(), m, g)[0]
    jac = np.asarray(run["jacobian"]) @ np.asarray(info["synergy"])  # d points / d motors
    h = 1e-5
    fd = np.zeros_like(jac)
    for i in range(len(m)):
        e = np.zeros(len(m))
        e[i] = h
        plus = np.asarray(_core.contact_grasps(hand.core(), m + e, g)[0]["points"]).ravel()
        minus = np.asarray(_core.contact_grasps(hand.core(), m - e, g)[0]["points"]).ravel()
        fd[:, i] = (plus - minus) / (2 * h)
    err = np.abs(fd - jac).max() / np.abs(jac).max()
    assert err < 1e-6 + 10 * dev, (err, dev)
