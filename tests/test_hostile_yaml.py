"""Hostile configs and hand files through the real CLI (failure classes 6, 9, 10, 15, 16).

Every refused run: exit code 2, one ``pgr: error:`` line naming the file (and the line and key
where known), no traceback, and the output folder as before (a previous output intact, nothing
new). Refusals of sizes come before anything is allocated: they are quick.
"""

from __future__ import annotations

import codecs
import json
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from conftest import REPO
from helpers import assert_one_error_line, run_pgr
from test_hostile_paths import snapshot

VIZZY_TEXT = (REPO / "grasps" / "hands" / "vizzy.yaml").read_text()
HUMAN = REPO / "grasps" / "hands" / "human.yaml"
CUBE = "hand: hand.yaml\nobject: {type: cube, dims: [60, 60, 60]}\n"
POSE = "poses:\n  - {id: a, center: [71, -5, 30.5]}\n"
GRID = "grid:\n  x: {start: 71, stop: 74, step: 3}\n  y: {start: -5, stop: -5, step: 1}\n  z: 30.5\nvariation: {kmax: 1}\n"
CONTACTS = f"hand: {HUMAN}\ncontact_grasps:\n  - {{id: c, contacts: [[1, 4, 0.5], [2, 4, 0.5], [3, 4, 0.5]]}}\n"


def _bomb(levels: int = 9, width: int = 10) -> str:
    """The billion laughs: each level an alias list of ``width`` copies of the level below."""
    rows = [f"  l0: &l0 [{', '.join(['lol'] * width)}]"]
    rows += [f"  l{k}: &l{k} [{', '.join([f'*l{k - 1}'] * width)}]" for k in range(1, levels)]
    return "bomb:\n" + "\n".join(rows) + "\n"


def refused(tmp_path: Path, command: str, config: bytes | str, hand: bytes | str = VIZZY_TEXT, *options: str, needles: tuple[str, ...] = ()) -> str:
    """``pgr COMMAND cfg.yaml -o out.parquet`` on these files: refused, the folder unchanged."""
    for name, content in (("cfg.yaml", config), ("hand.yaml", hand)):
        data = content if isinstance(content, bytes) else content.encode()
        (tmp_path / name).write_bytes(data)
    (tmp_path / "out.parquet").write_bytes(b"previous output")
    before = snapshot(tmp_path)
    proc = run_pgr(command, "cfg.yaml", "-o", "out.parquet", *options, cwd=tmp_path, timeout=60)
    line = assert_one_error_line(proc.returncode, proc.stderr, *needles)
    assert snapshot(tmp_path) == before
    return line


# --- 9. YAML that used to raise: recursion, bytes, complex keys; duplicate keys -----------------


def test_bad_yaml_is_one_located_line(tmp_path: Path) -> None:
    cases = [
        (CUBE + "poses: &p [{id: a, center: [71, -5, 30.5]}, *p]\n", VIZZY_TEXT, ("cfg.yaml", "line 3", "recursive alias")),
        (CUBE + POSE, VIZZY_TEXT.replace("closing:\n", "closing: &c\n  again: *c\n", 1), ("hand.yaml", "recursive alias")),
        ((CUBE + POSE).encode() + b"name: caf\xe9\n", VIZZY_TEXT, ("cfg.yaml", "line 5", "not UTF-8")),
        ((CUBE + POSE).encode("utf-16"), VIZZY_TEXT, ("cfg.yaml", "UTF-16")),
        (CUBE + POSE, VIZZY_TEXT.replace("name: vizzy", "name: viz\x00zy", 1), ("hand.yaml", "0x0000", "not allowed")),
        (CUBE + POSE + "? [a, b]\n: 1\n", VIZZY_TEXT, ("cfg.yaml", "line 5", "a key must be a plain value")),
        (CUBE + POSE + "mu: 0.8\nfmin: 1\nmu: 0.9\n", VIZZY_TEXT, ("cfg.yaml", "line 7", "'mu' is repeated (first at line 5)")),
        (CUBE + POSE.replace("{id: a,", "{id: a, id: b,"), VIZZY_TEXT, ("line 4", "'id' is repeated (first at line 4)")),
        (CUBE + POSE, VIZZY_TEXT.replace("  step: ", "  step: 0.5\n  step: ", 1), ("hand.yaml", "'step' is repeated")),
        (CUBE + "poses: " + "[" * 5000 + "]" * 5000 + "\n", VIZZY_TEXT, ("cfg.yaml", "nested too deeply")),
    ]
    for config, hand, needles in cases:
        refused(tmp_path, "grasp", config, hand, needles=needles)


# --- 15. resource bombs ---------------------------------------------------------------------------


def test_alias_bombs_and_huge_files_are_refused_at_once(tmp_path: Path) -> None:
    huge = tmp_path / "huge.bin"
    with open(huge, "wb") as f:  # a sparse 17 MiB file: cheap to make
        f.truncate(17 * 2**20)
    cases = [
        ("grasp", CUBE + POSE + _bomb(), VIZZY_TEXT, ("cfg.yaml", "aliases repeat more than 100,000 values")),
        ("posegrid", CUBE + GRID + _bomb(6, 20), VIZZY_TEXT, ("cfg.yaml", "alias bomb")),
        ("grasp", CUBE + POSE, VIZZY_TEXT + _bomb(), ("hand.yaml", "alias bomb")),
        ("grasp", huge.read_bytes(), VIZZY_TEXT, ("cfg.yaml", "larger than 16 MiB")),
        ("grasp", CUBE + POSE, huge.read_bytes(), ("hand.yaml", "larger than 16 MiB")),
    ]
    huge.unlink()
    for command, config, hand, needles in cases:
        started = time.monotonic()
        refused(tmp_path, command, config, hand, needles=needles)
        assert time.monotonic() - started < 30


# --- 10. non-finite numbers anywhere, integers out of range ----------------------------------------


def _in_hand(old: str, new: str) -> str:
    assert old in VIZZY_TEXT, old
    return VIZZY_TEXT.replace(old, new, 1)


@pytest.mark.parametrize(
    "command, config, hand, key",
    [
        ("grasp", CUBE + POSE.replace("30.5]", ".nan]"), VIZZY_TEXT, "poses.0.center.2"),
        ("grasp", CUBE + POSE.replace("30.5]}", "30.5], rpy_deg: [0, .inf, 0]}"), VIZZY_TEXT, "poses.0.rpy_deg.1"),
        ("grasp", CUBE.replace("dims: [60, 60, 60]", "dims: [60, -.inf, 60]") + POSE, VIZZY_TEXT, "object.dims.1"),
        ("grasp", CUBE.replace("{type: cube, dims: [60, 60, 60]}", "{type: sphere, radius: .inf}") + POSE, VIZZY_TEXT, "object.radius"),
        ("grasp", CUBE.replace("{type: cube, dims: [60, 60, 60]}", "{type: cylinder, radius: 30, height: .nan}") + POSE, VIZZY_TEXT, "object.height"),
        ("grasp", CUBE + POSE, _in_hand("- dh: [1.5707963267948966,", "- dh: [.nan,"), "fingers.0.joints.0.dh.0"),
        ("grasp", CUBE + POSE, _in_hand("closing:\n", "palm_origin: [0, .inf, 0]\nclosing:\n"), "palm_origin.1"),
        ("grasp", CUBE + POSE, _in_hand("[0.9187, -0.2462,", "[0.9187, .nan,"), "fingers.0.base.1.1"),
        ("grasp", CUBE + POSE, _in_hand("segments: [[0.000000, 1.810484,", "segments: [[0.000000, .inf,"), "fingers.0.joints.0.segments.0.1"),
        ("grasp", CUBE + POSE, _in_hand("step: 0.783", "step: .inf"), "closing.step"),
        ("grasp", CUBE + POSE, _in_hand("above: 1.5,", "above: .nan,"), "closing.slow_down.0.above"),
        ("grasp", CUBE + POSE, _in_hand("start: [0, 0, 0]", "start: [.nan, 0, 0]"), "closing.start.0"),
        ("grasp", CUBE + POSE, _in_hand("max_rounds: 1000", "max_rounds: 1.0e+30"), "closing.max_rounds"),
        ("grasp", CONTACTS + "motors: [.nan, 0, 0]\n", VIZZY_TEXT, "motors.0"),
        ("grasp", CONTACTS.replace("[3, 4, 0.5]]", "[1.0e+30, 4, 0.5]]"), VIZZY_TEXT, "contact_grasps.0.contacts.2.0"),
        ("posegrid", CUBE + GRID.replace("start: 71", "start: .nan"), VIZZY_TEXT, "grid.x.start"),
        ("posegrid", CUBE + GRID.replace("stop: -5,", "stop: .inf,"), VIZZY_TEXT, "grid.y.stop"),
        ("posegrid", CUBE + GRID.replace("z: 30.5", "z: -.inf"), VIZZY_TEXT, "grid.z"),
        ("posegrid", CUBE + GRID + "plot_cell: [71, .nan]\n", VIZZY_TEXT, "plot_cell.1"),
        ("posegrid", CUBE + GRID.replace("{kmax: 1}", "{kmax: 1.0e+30}"), VIZZY_TEXT, "variation.kmax"),
        ("posegrid", CUBE + GRID.replace("{kmax: 1}", "{psi: .nan}"), VIZZY_TEXT, "variation.psi"),
    ],
)
def test_non_finite_and_out_of_range_numbers_are_refused(tmp_path: Path, command: str, config: str, hand: str, key: str) -> None:
    refused(tmp_path, command, config, hand, needles=(f"key '{key}'",))


# --- 6. what pgr grasp writes, pgr evaluate accepts: one validator --------------------------------


@pytest.mark.parametrize(
    "config, key, message",
    [
        (CONTACTS.replace("]]}", "]], normals: [[0, 0, 0], [0, 1, 0], [1, 0, 0]]}"), "contact_grasps.0.normals", "normal 0 has length 0"),
        (CONTACTS.replace("]]}", "]], normals: [[0, .nan, 0], [0, 1, 0], [1, 0, 0]]}"), "contact_grasps.0.normals.0.1", "finite"),
        (CONTACTS.replace("[1, 4, 0.5]", "[1, 4, 1.5]"), "contact_grasps.0.contacts.0.2", "less than or equal to 1"),
        (CONTACTS.replace("[2, 4, 0.5]", "[2, 4, -0.1]"), "contact_grasps.0.contacts.1.2", "greater than or equal to 0"),
        (CONTACTS + "mu: .inf\n", "mu", "finite"),
        (CONTACTS + "mu: 0\n", "mu", "must be a finite number > 0, got 0"),  # the words of --mu 0
        (CONTACTS + "fmin: -1\n", "fmin", "must be a finite number >= 0, got -1"),
        (CONTACTS + "fmax: .inf\n", "fmax", "finite"),
        (CONTACTS + "fmin: 5\nfmax: 2\n", "fmax", "must be > fmin 5.0, got 2.0"),
        (CUBE + POSE + "mu: .inf\n", "mu", "finite"),
    ],
)
def test_grasp_refuses_what_evaluate_would_refuse(tmp_path: Path, config: str, key: str, message: str) -> None:
    refused(tmp_path, "grasp", config, needles=(f"key '{key}'", message))


def test_what_grasp_writes_evaluate_accepts(tmp_path: Path) -> None:
    """Values grasp accepts with a warning (a normal of length 2) give a file evaluate runs."""
    (tmp_path / "cfg.yaml").write_text(CONTACTS.replace("]]}", "]], normals: [[0, 2, 0], [0, -1, 0], [1, 0, 0]]}"))
    proc = run_pgr("grasp", "cfg.yaml", "-o", "g.parquet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "renormalised" in proc.stderr and "Traceback" not in proc.stderr
    proc = run_pgr("evaluate", "g.parquet", "-o", "r.parquet", "-H", "h2", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert pq.read_table(tmp_path / "r.parquet").num_rows == 1


# --- 16. sizes: grid cells, samples per cell, poses; capped, overridable ----------------------------


@pytest.mark.parametrize(
    "command, config, options, needles",
    [
        (
            "posegrid",
            CUBE
            + GRID.replace("{start: 71, stop: 74, step: 3}", "{start: 0, stop: 9999, step: 1}").replace(
                "{start: -5, stop: -5, step: 1}", "{start: 0, stop: 9999, step: 1}"
            ),
            (),
            ("key 'grid'", "10,000 x 10,000 = 100,000,000 cells", "--max-cells 100,000"),
        ),
        ("posegrid", CUBE + GRID.replace("step: 3}", "step: 1.0e-300}"), (), ("more than 10^15 cells",)),
        ("posegrid", CUBE + GRID.replace("step: 3}", "step: 1.0e-300}"), ("--max-cells", "1e30"), ("more than 10^15",)),
        ("posegrid", CUBE + GRID, ("--max-cells", "1"), ("2 x 1 = 2 cells, over --max-cells 1",)),
        (
            "posegrid",
            CUBE + GRID.replace("{kmax: 1}", "{kmax: 1000000}"),
            (),
            ("key 'variation'", "up to 10,000,001 grasp executions per cell", "--max-samples 10,000"),
        ),
        ("posegrid", CUBE + GRID.replace("{kmax: 1}", "{method: window, window_rot_step_deg: 1.0e-300}"), (), ("grasp executions per cell",)),
        ("posegrid", CUBE + GRID, ("--max-samples", "10"), ("up to 11 grasp executions per cell, over --max-samples 10",)),
        (
            "grasp",
            CUBE + POSE + "  - {id: b, center: [72, -5, 30.5]}\n  - {id: c, center: [73, -5, 30.5]}\n",
            ("--max-poses", "2"),
            ("key 'poses'", "3 poses, over --max-poses 2"),
        ),
        ("grasp", CONTACTS, ("--max-poses", "0"), ("--max-poses", "'0' is not a positive integer")),
    ],
)
def test_sizes_are_capped_before_anything_is_allocated(tmp_path: Path, command: str, config: str, options: tuple[str, ...], needles: tuple[str, ...]) -> None:
    started = time.monotonic()
    refused(tmp_path, command, config, VIZZY_TEXT, *options, needles=needles)
    assert time.monotonic() - started < 30


def test_the_caps_are_raised_by_their_options(tmp_path: Path) -> None:
    (tmp_path / "hand.yaml").write_text(VIZZY_TEXT)
    (tmp_path / "cfg.yaml").write_text(CUBE + GRID)
    proc = run_pgr("posegrid", "cfg.yaml", "-o", "grid.parquet", "--max-cells", "2", "--max-samples", "11", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert pq.read_table(tmp_path / "grid.parquet").num_rows == 2


def test_the_docs_list_the_caps() -> None:
    from pgr_cli import limits

    readme = (REPO / "docs" / "reference" / "exit-codes.md").read_text()
    for value, option in ((limits.DEFAULT_MAX_POSES, "--max-poses"), (limits.DEFAULT_MAX_CELLS, "--max-cells"), (limits.DEFAULT_MAX_SAMPLES, "--max-samples")):
        assert f"| {value:,} | `{option} N` |" in readme
    assert f"| {limits.MAX_YAML_BYTES // 2**20} MiB |" in readme and f"| {limits.MAX_ALIAS_VALUES:,} |" in readme


def test_utf8_with_a_bom_and_non_ascii_text_is_read(tmp_path: Path) -> None:
    (tmp_path / "hand.yaml").write_bytes(codecs.BOM_UTF8 + VIZZY_TEXT.replace("name: vizzy", "name: vizzy-é", 1).encode())
    (tmp_path / "cfg.yaml").write_text(CUBE + POSE.replace("id: a", "id: café"), encoding="utf-8")
    proc = run_pgr("grasp", "cfg.yaml", "-o", "g.parquet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert pq.read_table(tmp_path / "g.parquet")["grasp_id"].to_pylist() == ["café"]


@pytest.mark.parametrize("name", ["hand\x00.yaml", "hand\x1b[31m.yaml", "hand\x07.yaml"])
def test_control_characters_in_names_are_escaped_in_the_line(tmp_path: Path, name: str) -> None:
    """A config naming a hand file with a NUL, an escape or a bell: the error line shows the
    character escaped (no raw control byte reaches the terminal), exit 2."""
    cfg = tmp_path / "g.yaml"
    cfg.write_text(f"hand: {json.dumps(name)}\nobject: {{type: cube, dims: [60, 60, 60]}}\nposes:\n  - {{id: a, center: [71, -5, 30.5]}}\n")
    proc = run_pgr("grasp", cfg, "-o", tmp_path / "out.parquet")
    assert proc.returncode == 2, proc.stderr
    line = proc.stderr.strip()
    assert len(line.splitlines()) == 1 and line.startswith("pgr: error: ")
    assert all(c.isprintable() for c in line), repr(line)
    assert repr(name[4])[1:-1] in line
