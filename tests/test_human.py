"""The human-hand study (SPEC §11): the paradigmatic hand file, grasps from explicit contacts,
the reference values at the visible sizes and the paper's mean errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import scipy.io as sio

import pgr_cli
from pgr_cli.compare import compare
from pgr_cli.config import load_grasp_config, load_hand
from pgr_cli.posegrid import grasp_table

REPO = Path(__file__).resolve().parents[1]
HUMAN_HAND = REPO / "grasps" / "hands" / "human.yaml"
STUDY = REPO / "grasps" / "human_study.yaml"

# SPEC §11, reference results (SynGrasp index, reference quirk), the visible half
REFERENCE = {
    "human-03": {"bf": (24.7509, "111"), "h2": (24.7509, "111"), "h3": (24.7509, "111"), "h4": (24.7509, "111")},
    "human-04": {"bf": (31.1311, "1131"), "h2": (31.1311, "1131"), "h3": (31.1311, "1131"), "h4": (21.9390, "1212")},
    "human-06": {
        "bf": (32.3062, "113321"),
        "h2": (29.5312, "313131"),
        "h3": (32.3062, "113321"),
        "h4": (29.1541, "213123"),
    },
    "human-09": {
        "bf": (39.1604, "213331123"),
        "h2": (32.8258, "331133313"),
        "h3": (39.1604, "213331123"),
        "h4": (34.9187, "122331333"),
    },
}
PAPER_MEAN_ERROR = {"h2": 16.3, "h3": 9.4, "h4": 14.0}


@pytest.fixture(scope="module")
def human_results():
    cfg, hand = load_grasp_config(STUDY)
    grasps = grasp_table(cfg, hand)
    assert grasps.num_rows == 8
    return pgr_cli.evaluate(grasps, heuristic=["bf", "h2", "h3", "h4"], compat=True)


def test_hand_file_holds_the_reference_synergies(data_dir):
    """The shipped hand file carries qm and the first three Santello synergies of SynGrasp's data."""
    human = data_dir.parent / "syngrasp-human"
    s = sio.loadmat(human / "S_matrix.mat")["S"][:, :3]
    qm = sio.loadmat(human / "qm.mat")["qm"].ravel()
    hand = load_hand(HUMAN_HAND)
    joints = [j for f in hand.fingers for j in f.joints]
    assert len(joints) == 20 and hand.motors == ["s1", "s2", "s3"]
    np.testing.assert_allclose([j.synergies for j in joints], s, atol=1e-6)
    np.testing.assert_allclose([j.offset for j in joints], qm, atol=1e-6)


def test_visible_sizes_reproduce_the_reference(human_results):
    rows = {(r["grasp_id"], r["heuristic"]): r for r in human_results.to_pylist()}
    checked = 0
    for gid, methods in REFERENCE.items():
        for h, (pgr, states) in methods.items():
            ours = rows[(gid, h)]
            assert ours["pgr"] == pytest.approx(pgr, rel=0.01), (gid, h)
            assert ours["best_states"] == states, (gid, h)
            checked += 1
    assert checked == 16


def test_mean_errors_are_the_papers(human_results):
    """Over all eight sizes the paper reports H2 16.3 %, H3 9.4 %, H4 14.0 %."""
    table = {r["heuristic"]: r for r in compare(human_results, baseline="bf").to_pylist() if r["n_contacts"] is None}
    for h, err in PAPER_MEAN_ERROR.items():
        assert table[h]["mean_error_pct"] == pytest.approx(err, abs=0.1), h
    # the 12-contact BF enumerated all 531,441 combinations
    bf12 = [r for r in human_results.to_pylist() if r["grasp_id"] == "human-12" and r["heuristic"] == "bf"][0]
    assert bf12["n_combinations"] == 3**12


def test_the_study_through_the_cli(pgr, tmp_path):
    grasps, results = tmp_path / "human.parquet", tmp_path / "res.parquet"
    assert pgr("grasp", STUDY, "-o", grasps)[0] == 0
    code, out, _ = pgr("evaluate", grasps, "-H", "bf", "-H", "h4", "--compat", "syngrasp", "-o", results)
    assert code == 0
    assert pq.read_table(results).num_rows == 16


FULLY_ACTUATED = """
name: two-finger
motors: [a1, a2, a3, b1, b2, b3]
fingers:
  - name: a
    base: [[1, 0, 0, 0], [0, 1, 0, -30], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:
      - {dh: [1.5707963267948966, 0, 0, 0], motor: a1}
      - {dh: [0, 40, 0.6, 0], motor: a2}
      - {dh: [0, 30, 0.5, 0], motor: a3}
  - name: b
    base: [[-1, 0, 0, 0], [0, -1, 0, 30], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:
      - {dh: [1.5707963267948966, 0, 0, 0], motor: b1}
      - {dh: [0, 40, 0.6, 0], motor: b2}
      - {dh: [0, 30, 0.5, 0], motor: b3}
"""

ONE_SYNERGY = """
name: one-synergy
motors: [close]
fingers:
  - name: a
    base: [[1, 0, 0, 0], [0, 1, 0, -30], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:
      - {dh: [1.5707963267948966, 0, 0, 0], offset: 0.1, synergies: [0.2]}
      - {dh: [0, 40, 0, 0], offset: 0.6, synergies: [1.0]}
      - {dh: [0, 30, 0, 0], offset: 0.5, synergies: [0.7]}
  - name: b
    base: [[-1, 0, 0, 0], [0, -1, 0, 30], [0, 0, 1, 0], [0, 0, 0, 1]]
    joints:
      - {dh: [1.5707963267948966, 0, 0, 0], offset: -0.1, synergies: [0.2]}
      - {dh: [0, 40, 0, 0], offset: 0.6, synergies: [1.0]}
      - {dh: [0, 30, 0, 0], offset: 0.5, synergies: [0.7]}
"""


@pytest.mark.parametrize("hand_text, nz", [(FULLY_ACTUATED, 6), (ONE_SYNERGY, 1)])
def test_any_number_of_synergies(tmp_path, hand_text, nz):
    """A fully actuated hand (S = I, nz = nq - 1) and a one-synergy hand work the same way."""
    (tmp_path / "hand.yaml").write_text(hand_text)
    motors = "[0, 0, 0, 0, 0, 0]" if nz == 6 else "[0]"
    (tmp_path / "g.yaml").write_text(
        f"hand: hand.yaml\nmotors: {motors}\ncontact_grasps:\n"
        "  - {id: pinch, contacts: [[1, 3, 0.5], [2, 3, 0.5], [1, 2, 0.5], [2, 2, 0.5]]}\n"
    )
    cfg, hand = load_grasp_config(tmp_path / "g.yaml")
    grasps = grasp_table(cfg, hand)
    s = np.array(grasps.column("synergy")[0].as_py())
    assert s.shape == (7, nz)
    if nz == 6:
        np.testing.assert_array_equal(s, np.vstack([np.zeros(6), np.eye(6)]))
    res = pgr_cli.evaluate(grasps, heuristic=["bf", "h4"]).to_pylist()
    assert all(np.isfinite(r["pgr"]) and r["pgr"] > 0 for r in res)
    assert res[1]["pgr"] <= res[0]["pgr"]


def test_bad_contact_names_the_grasp_and_line(pgr, tmp_path):
    (tmp_path / "g.yaml").write_text(
        f"hand: {HUMAN_HAND}\ncontact_grasps:\n  - {{id: ok, contacts: [[1, 4, 0.5], [2, 4, 0.5], [3, 4, 0.5]]}}\n"
        "  - {id: bad, contacts: [[1, 4, 0.5], [7, 4, 0.5]]}\n"
    )
    out = tmp_path / "out.parquet"
    code, _, err = pgr("grasp", tmp_path / "g.yaml", "-o", out)
    assert code == 2 and not out.exists()
    assert "line 4" in err and "finger 7" in err and "'bad'" in err


def test_compat_none_is_the_default_frame(pgr, tmp_path):
    grasps = tmp_path / "h.parquet"
    assert pgr("grasp", STUDY, "-o", grasps)[0] == 0
    out = {}
    for mode in ("none", "syngrasp"):
        res = tmp_path / f"{mode}.parquet"
        assert pgr("evaluate", grasps, "-H", "h4", "--compat", mode, "-o", res)[0] == 0
        out[mode] = pq.read_table(res).to_pylist()
    default = tmp_path / "default.parquet"
    assert pgr("evaluate", grasps, "-H", "h4", "-o", default)[0] == 0
    assert [r["pgr"] for r in pq.read_table(default).to_pylist()] == [r["pgr"] for r in out["none"]]
    assert [r["compat"] for r in out["syngrasp"]] == [True] * 8
    assert [r["pgr"] for r in out["syngrasp"]] != [r["pgr"] for r in out["none"]]
