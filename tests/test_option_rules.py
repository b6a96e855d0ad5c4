"""The rules of the scoring options live in the core: the Python settings, the configs and the
core's own calls refuse the same values with the same words (one rule, one message)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from pgr_cli import core
from pgr_cli.errors import OptionError
from pgr_cli.settings import Settings, check_bounds

REPO = Path(__file__).resolve().parents[1]

# (Settings keywords, the same values as the core's evaluate options, the flag named)
CASES: list[tuple[dict[str, Any], dict[str, Any], str]] = [
    ({"kg": 0}, {"kg": 0}, "--kg"),
    ({"kg": -3}, {"kg": -3}, "--kg"),
    ({"kg": 2**70}, {"kg": 2**70}, "--kg"),
    ({"threads": 10**6}, {"threads": 10**6}, "--threads"),
    ({"threads": -1}, {"threads": -1}, "--threads"),
    ({"max_combinations": 0}, {"max_combinations": 0}, "--max-combinations"),
    ({"budget": 0}, {"budget": 0}, "--budget"),
    ({"budget": -5}, {"budget": -5}, "--budget"),
    ({"budget": 1.5}, {"budget": 1.5}, "--budget"),
    ({"budget": 0.0}, {"budget": 0.0}, "--budget"),
    ({"budget": True}, {"budget": True}, "--budget"),
    ({"budget": "10"}, {"budget": "10"}, "--budget"),
    ({"local_search": 0}, {"local_search": 0}, "--local-search"),
    ({"local_search": 1.5}, {"local_search": 1.5}, "--local-search"),
    ({"local_search": False}, {"local_search": False}, "--local-search"),
    ({"objective": "best"}, {"objective": "best"}, "--objective"),
    ({"solver": "nelder"}, {"solver": "nelder"}, "--solver"),
]


def _core_message(heuristics: list[str], **options: Any) -> str:
    with pytest.raises(core.CoreInputError) as e:
        core.evaluate([], heuristics, **options)
    assert e.value.input == "options"
    return core.text(e.value)


@pytest.mark.parametrize("settings, options, flag", CASES, ids=[repr(c[0]) for c in CASES])
def test_settings_refuse_with_the_cores_words(settings: dict[str, Any], options: dict[str, Any], flag: str) -> None:
    with pytest.raises(OptionError) as e:
        Settings(**settings)
    assert e.value.option == flag
    assert e.value.message == _core_message(["bf"], **options)
    shown = repr(next(iter(options.values())))
    assert f"got {shown}" in e.value.message or f"'{options.get('objective', options.get('solver'))}'" in e.value.message


def test_the_profile_rules_are_the_cores() -> None:
    with pytest.raises(OptionError) as e:
        Settings(heuristics="h4", pattern_profile=True)
    assert (e.value.option, e.value.message) == ("--pattern-profile", _core_message(["h4"], profile=True))
    with pytest.raises(OptionError) as e:
        Settings(heuristics="bf", pattern_profile=True, budget=10)
    assert (e.value.option, e.value.message) == ("--budget", _core_message(["bf"], profile=True, budget=10))


@pytest.mark.parametrize(
    "settings, max_mass, flag",
    [
        ({"gravity": (0.0, 0.0, 0.0)}, {"gravity": [0.0, 0.0, 0.0]}, "--gravity"),
        ({"gravity": (0.0, float("nan"), -9.81)}, {"gravity": [0.0, float("nan"), -9.81]}, "--gravity"),
        ({"max_mass_cap": 0.0}, {"cap_kg": 0.0}, "--max-mass-cap"),
        ({"max_mass_cap": 2e9}, {"cap_kg": 2e9}, "--max-mass-cap"),
    ],
)
def test_the_max_mass_rules_are_the_cores(settings: dict[str, Any], max_mass: dict[str, Any], flag: str) -> None:
    with pytest.raises(OptionError) as e:
        Settings(max_mass=True, **settings)
    assert (e.value.option, e.value.message) == (flag, _core_message(["bf"], max_mass=max_mass))


@pytest.mark.parametrize(
    "bounds, field",
    [
        ((0.0, None, None), "mu"),
        ((float("nan"), None, None), "mu"),
        ((None, -1.0, None), "fmin"),
        ((None, None, float("inf")), "fmax"),
        ((None, 5.0, 5.0), "fmax"),
        ((None, None, 0.0), "fmax"),
    ],
)
def test_the_bounds_of_options_and_configs_are_one_rule(bounds: tuple[float | None, ...], field: str) -> None:
    mu, fmin, fmax = bounds
    with pytest.raises(OptionError) as option:
        Settings(mu=mu, fmin=fmin, fmax=fmax)
    with pytest.raises(OptionError) as key:
        check_bounds(mu, fmin, fmax, names={k: k for k in ("mu", "fmin", "fmax")})
    with pytest.raises(core.CoreInputError) as e:
        core.check_options(["bf"], mu=mu, fmin=fmin, fmax=fmax)
    assert (option.value.option, key.value.option, e.value.field) == (f"--{field}", field, field)
    assert option.value.message == key.value.message == core.text(e.value)


def test_valid_options_pass_unchanged() -> None:
    s = Settings(heuristics=["bf", "h4"], kg=2, threads=1, budget=0.5, mu=0.5, fmin=0.0, fmax=10.0, max_combinations=1)
    assert (s.kg, s.threads, s.budget, s.mu, s.fmin, s.fmax) == (2, 1, 0.5, 0.5, 0.0, 10.0)
    assert s.core_budget == {"budget": 0.5, "local_search": None}
    core.check_options(["bf", "h4"], profile=True, max_mass={"cap_kg": 5.0}, kg=2, budget=None, mu=None)


def test_a_heuristic_is_read_by_one_rule_for_options_and_configs(tmp_path: Path, pgr) -> None:
    """``-H`` of evaluate and posegrid and a config's ``heuristic`` are read by one resolver: a
    set's name, else a heuristic file; the same words when it is neither (a config's file is
    relative to the config, and the message names the path tried)."""
    from pgr_cli.config import load_posegrid_config
    from pgr_cli.errors import InputError
    from pgr_cli.heuristicfile import LearnedHeuristic, resolve_heuristic

    words = "unknown value 'nope.yaml': neither one of bf, h1, h2, h3, h4 nor an existing heuristic file (pgr learn)"
    with pytest.raises(OptionError) as option:
        Settings(heuristics=["bf", "nope.yaml"])
    assert (option.value.option, option.value.message) == ("--heuristic", words)
    config = tmp_path / "grid.yaml"
    config.write_text((REPO / "grasps" / "cube60.yaml").read_text().replace("heuristic: bf", "heuristic: nope.yaml"))
    (tmp_path / "hands").symlink_to(REPO / "grasps" / "hands")
    with pytest.raises(InputError) as key:
        load_posegrid_config(config)
    assert key.value.loc == ("heuristic",) and key.value.detail == f"{words} ({tmp_path / 'nope.yaml'}: no such file)"
    shipped = REPO / "grasps" / "heuristics" / "vizzy.yaml"
    assert resolve_heuristic("h4") == "h4"
    read = resolve_heuristic("heuristics/vizzy.yaml", base=REPO / "grasps")
    assert isinstance(read, LearnedHeuristic) and read == resolve_heuristic(shipped)
    code, _, err = pgr("posegrid", REPO / "grasps" / "cube60.yaml", "-o", tmp_path / "g.parquet", "-H", "nope.yaml")
    assert code == 2 and err.strip() == f"pgr: error: option --heuristic: {words}"
