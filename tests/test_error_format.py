"""``pgr --error-format json``: each error as one JSON object (code, location, message, text)
with the exit code of the text form; and the one door to the core (pgr_cli.core), where the
core's errors get their location."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from helpers import grasp_row, write_grasps

REPO = Path(__file__).resolve().parents[1]


def _both(pgr, *args: object) -> tuple[int, str, dict]:
    """Run the command with text and with JSON errors: the code, the text line, the record."""
    code, _, text = pgr(*args)
    code_json, _, err = pgr("--error-format", "json", *args)
    assert code_json == code and code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    record = json.loads(lines[0])
    assert record["text"] == text.strip(), (record, text)  # the very line of the text form
    return code, text.strip(), record


def test_a_bad_row_names_file_row_grasp_and_field(pgr, tmp_path: Path) -> None:
    bad = grasp_row("b")
    bad["normals"] = [[0.0, 0.0, 0.01], *bad["normals"][1:]]
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a"), bad])
    code, text, record = _both(pgr, "evaluate", grasps, "-o", tmp_path / "r.parquet")
    assert code == 2 and text.startswith(f"pgr: error: {grasps}: row 1 (grasp 'b'): field 'normals': ")
    assert {k: record[k] for k in ("code", "file", "row", "grasp_id", "field")} == {
        "code": "input",
        "file": str(grasps),
        "row": 1,
        "grasp_id": "b",
        "field": "normals",
    }
    assert text.endswith(record["message"]) and "row 1" not in record["message"]
    assert not (tmp_path / "r.parquet").exists()


def test_an_option_names_its_flag(pgr, tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a")])
    code, text, record = _both(pgr, "evaluate", grasps, "--mu", "0")
    assert (code, record["code"], record["option"]) == (2, "option", "--mu")
    assert text == f"pgr: error: option --mu: {record['message']}"


def test_a_combination_limit_has_its_own_code(pgr, tmp_path: Path) -> None:
    grasps = write_grasps(tmp_path / "g.parquet", [grasp_row("a"), grasp_row("b")])
    code, text, record = _both(pgr, "evaluate", grasps, "-H", "bf", "--max-combinations", "5")
    assert (code, record["code"], record["row"], record["grasp_id"]) == (2, "combination_limit", 0, "a")
    assert "--max-combinations 5" in record["message"]


def test_a_config_error_gives_its_line_and_key(pgr, tmp_path: Path) -> None:
    shutil.copytree(REPO / "grasps" / "hands", tmp_path / "hands")
    cfg = tmp_path / "urdf_example.yaml"
    cfg.write_text((REPO / "grasps" / "urdf_example.yaml").read_text() + "bogus: 1\n")
    code, line, record = _both(pgr, "grasp", cfg, "-o", tmp_path / "g.parquet")
    assert (code, record["code"], record["file"], record["loc"]) == (2, "input", str(cfg), ["bogus"])
    n = len(cfg.read_text().splitlines())
    assert record["line"] == n and line.startswith(f"pgr: error: {cfg}: line {n}: key 'bogus': ") and line.endswith(": " + record["message"])
    assert "line" not in record["message"]


def test_a_core_error_of_a_hand_file_names_its_key(pgr, tmp_path: Path) -> None:
    """An error the core finds in a hand (a fixed joint that is not in the URDF) is located
    at the hand file's key, its line and the item the core names."""
    shutil.copytree(REPO / "grasps" / "hands", tmp_path / "hands")
    hand = tmp_path / "hands" / "gripper3.yaml"
    hand.write_text(hand.read_text() + "fixed: {no_such_joint: 0.1}\n")
    code, line, record = _both(pgr, "hand", "show", hand)
    assert (code, record["code"], record["file"], record["loc"]) == (2, "input", str(hand), ["fixed"])
    assert record["message"].startswith("joint 'no_such_joint': ") and line.endswith(record["message"])


def test_a_usage_error_and_the_text_default(pgr) -> None:
    code, text, record = _both(pgr, "evaluate", "--no-such-option")
    assert (code, record["code"]) == (2, "usage") and "--no-such-option" in record["message"]
    code, _, err = pgr("--error-format", "xml", "evaluate")
    assert code == 2 and err.startswith("pgr: error: ")


def test_the_core_message_carries_no_position() -> None:
    """The core's ``message`` is the message alone; pgr_cli.core.text puts the item in front."""
    from pgr_cli import _core, core
    from pgr_cli.handfile import load_hand

    hand = load_hand(REPO / "grasps" / "hands" / "vizzy.yaml").core()
    hand["fingers"][1]["base"] = [[1.0, 0.0], [0.0, 1.0]]
    with pytest.raises(_core.InputError) as e:
        _core.hand_info(hand)
    assert (e.value.item, e.value.message) == ("finger 2", "2x2, expected 4x4")
    assert core.text(e.value) == "finger 2: 2x2, expected 4x4" == e.value.args[2]
