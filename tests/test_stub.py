"""The typed stub ``python/pgr_cli/_core.pyi`` is exact, and the Python vocabulary is the core's."""

from __future__ import annotations

import subprocess
import sys
import typing

from pgr_cli import _core, vocabulary


def test_the_stub_matches_the_extension() -> None:
    """mypy's stubtest: every function, argument, default and class of the stub exists at run
    time and nothing of the extension is missing from the stub."""
    proc = subprocess.run([sys.executable, "-m", "mypy.stubtest", "pgr_cli._core"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_literal_names_are_the_cores() -> None:
    names = _core.names()
    for alias, key in (
        (vocabulary.Heuristic, "heuristic"),
        (vocabulary.Objective, "objective"),
        (vocabulary.Solver, "solver"),
        (vocabulary.Compat, "compat"),
        (vocabulary.Method, "method"),
        (vocabulary.ObjectType, "object"),
    ):
        assert typing.get_args(alias) == tuple(names[key]), key


def test_defaults_are_the_cores_and_the_clis() -> None:
    """The CLI's and the API's defaults are read from the core, not written again."""
    import inspect

    from pgr_cli import api, cli

    d = _core.defaults()
    assert (vocabulary.DEFAULT_MU, vocabulary.DEFAULT_FMIN, vocabulary.DEFAULT_FMAX) == (d["mu"], d["fmin"], d["fmax"])
    settings = api.Settings()
    assert (settings.kg, settings.max_combinations) == (d["kg"], d["max_combinations"])
    params = inspect.signature(cli.evaluate_cmd).parameters
    assert params["kg"].default == d["kg"] and params["max_combinations"].default == d["max_combinations"]
    assert params["heuristic"].default == [d["heuristic"]]  # names or heuristic files (pgr learn): strings
    assert params["objective"].default.value == d["objective"] and params["solver"].default.value == d["solver"]
    assert d["closing"]["slow_down"] == []  # a hand's own slow-down lives in its hand file
