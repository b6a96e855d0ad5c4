"""Random YAML documents for the config and hand loaders (hypothesis): whatever the text —
aliases (recursive ones too), odd scalars, non-finite numbers, the real schema's keys in random
places, duplicate and complex keys, stray bytes — a loader either loads it or raises the
project's one-line InputError; never anything else. A document that loads also converts to the
core's dicts (and passes or fails the size caps with an InputError)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from conftest import REPO
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pgr_cli.config import load_grasp_config, load_hand, load_posegrid_config
from pgr_cli.errors import InputError

FUZZ = settings(
    max_examples=120, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)

HANDS = REPO / "grasps" / "hands"
# every key of the config and hand-file schemas, and a few that are not
KEYS = (
    "hand object mu fmin fmax reference_quirks poses contact_grasps motors id center rpy_deg type dims radius "
    "height contacts normals grid x y z start stop step grasp_type variation method pos_step_mm rot_step_deg "
    "kmax psi palm_lift window_pos_half_mm window_pos_step_mm window_rot_half_deg window_rot_step_deg heuristic "
    "objective compat plot_cell name fingers palm_origin closing base joints dh motor segments linear synergies "
    "offset stop_step max_motor restart_step max_rounds slow_down above palm bogus <<"
).split()
ODD_SCALARS = (
    ".nan",
    ".NaN",
    ".inf",
    "-.inf",
    "+.inf",
    "~",
    "null",
    "yes",
    "no",
    "on",
    "true",
    "0x1F",
    "0o17",
    "1e5",
    "1.0e+30",
    "-1.0e+308",
    "1.0e+309",
    "190:20:30",
    "2001-13-01",
    "2001-12-14",
    "''",
    '""',
    "'a: b'",
    '"\\0"',
    '"\\uD800"',
    "!!binary aGk=",
    "!!binary ***",
    "!!python/name:os.system",
    "!foo x",
    "!!set {a, b}",
    "!!omap [{a: 1}]",
    "*a",
    "*b",
    "*c",
    "*undefined",
    "&a 1",
    "cube",
    "sphere",
    "cylinder",
    "power",
    "bf",
    "syngrasp",
    "vizzy.yaml",
    "human.yaml",
    "-1",
    "0",
    "1",
    "3",
    "65",
    "0.5",
    "1.5",
    "-0.0",
    "9" * 40,
    "[]",
    "{}",
)


def _scalars() -> st.SearchStrategy[str]:
    return st.one_of(
        st.sampled_from(ODD_SCALARS),
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(-(2**70), 2**70).map(str),
        st.text(st.characters(blacklist_categories=("Cc", "Cs")), max_size=6).map(lambda s: '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'),
    )


def _node(children: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    key = st.one_of(st.sampled_from(KEYS), st.sampled_from(("? [a, b]", "? {a: 1}", "1", ".nan", "*a")))
    return st.one_of(
        st.lists(children, max_size=5).map(lambda xs: "[" + ", ".join(xs) + "]"),
        st.lists(st.tuples(key, children), max_size=5).map(lambda kv: "{" + ", ".join(f"{k}: {v}" for k, v in kv) + "}"),
        st.tuples(st.sampled_from(("&a ", "&b ", "&c ")), children).map("".join),
        st.tuples(children, st.integers(0, 10**6)).map(lambda c: f"&r{c[1]} [{c[0]}, *r{c[1]}]"),  # recursive aliases
        st.tuples(children, st.integers(0, 10**6)).map(lambda c: f"&r{c[1]} {{id: {c[0]}, center: *r{c[1]}}}"),
    )


NODES = st.recursive(_scalars(), _node, max_leaves=12)


@st.composite
def documents(draw, hand_line: bool) -> str:
    """A block mapping of random keys and flow nodes; for configs, often a real hand file."""
    lines = []
    if hand_line and draw(st.booleans()):
        lines.append(f"hand: {draw(st.sampled_from(('vizzy.yaml', 'human.yaml', 'missing.yaml')))}")
    for key, value in draw(st.lists(st.tuples(st.sampled_from(KEYS), NODES), max_size=8)):
        lines.append(f"{key}: {value}")
    text = "\n".join(lines) + "\n"
    if draw(st.integers(0, 9)) == 7:  # stray bytes: NUL, invalid UTF-8, a BOM, a tab, NEL
        junk = draw(st.sampled_from(("\x00", "\udcff", "\ufeff", "\t", "\x85")))
        at = draw(st.integers(0, len(text)))
        text = text[:at] + junk + text[at:]
    return text


_BLOCK_KEY = re.compile(r"^(\s*(?:- )?[A-Za-z_]+):")  # a block-style "key:" line
_FLOW_NUMBER = re.compile(r"(?<=[\[ ])-?[0-9.]+(?=[,\]])")  # a number inside a flow list


@st.composite
def mutated(draw, base: str) -> str:
    """A shipped file, one to three times: a block value replaced by a random node, a number
    of a flow list replaced by a random scalar, or a line repeated (a duplicate key)."""
    lines = base.splitlines()
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(lines) - 1))
        line, how = lines[i], draw(st.sampled_from(("value", "number", "repeat")))
        numbers = list(_FLOW_NUMBER.finditer(line))
        if how == "value" and _BLOCK_KEY.match(line):
            lines[i] = f"{_BLOCK_KEY.match(line).group(1)}: {draw(NODES)}"
        elif how == "number" and numbers:
            m = numbers[draw(st.integers(0, len(numbers) - 1))]
            lines[i] = line[: m.start()] + draw(_scalars()) + line[m.end() :]
        else:
            lines.insert(i, line)
    return "\n".join(lines) + "\n"


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    return path


def _check(load, path: Path) -> None:
    try:
        loaded = load(path)
    except InputError as e:
        assert "\n" not in str(e) and str(e).startswith(os.fspath(path.parent)), str(e)
        return
    cfg, hand = loaded if isinstance(loaded, tuple) else (None, loaded)
    hand.core()
    hand.closing_core()
    if cfg is None:
        return
    try:
        cfg.check_limits()
    except InputError as e:
        assert "\n" not in str(e)
        return
    if hasattr(cfg, "centers"):
        cfg.centers()
        cfg.variation_core()
        cfg.object.core()


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fuzz")
    for name in ("vizzy.yaml", "human.yaml"):
        (path / name).write_text((HANDS / name).read_text())
    return path


@FUZZ
@given(text=st.one_of(documents(hand_line=True), mutated((REPO / "grasps" / "example.yaml").read_text())))
def test_grasp_config_loads_or_one_line(folder: Path, text: str) -> None:
    _check(load_grasp_config, _write(folder, "g.yaml", text.replace("hands/", "")))


@FUZZ
@given(text=st.one_of(documents(hand_line=True), mutated((REPO / "grasps" / "cube60.yaml").read_text())))
def test_posegrid_config_loads_or_one_line(folder: Path, text: str) -> None:
    _check(load_posegrid_config, _write(folder, "p.yaml", text.replace("hands/", "")))


@FUZZ
@given(text=st.one_of(documents(hand_line=False), mutated((HANDS / "vizzy.yaml").read_text()), mutated((HANDS / "human.yaml").read_text())))
def test_hand_file_loads_or_one_line(folder: Path, text: str) -> None:
    _check(load_hand, _write(folder, "h.yaml", text))
