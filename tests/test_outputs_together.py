"""A run's outputs appear together or not at all: each is written to a temporary beside its
target and all are moved into place only when the whole run has succeeded, so a late failure
or an interruption leaves every previous output as it was (and no temporary, no new folder)."""

from __future__ import annotations

import importlib
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from conftest import REPO
from helpers import EXAMPLES, no_leftovers, run_ok

from pgr_cli.errors import OutputError

plots = importlib.import_module("pgr_cli.plots")
pictures = importlib.import_module("pgr_cli.pictures")
PREVIOUS = b"previous output"


def _late(monkeypatch, module, name: str, exc: BaseException) -> None:
    """Make ``module.NAME`` (called after the run's other outputs are written) fail with exc."""

    def fail(*args, **kwargs):
        raise exc

    monkeypatch.setattr(module, name, fail)


FAILURES = [OutputError("figs/x.png", "cannot write (No space left on device)"), KeyboardInterrupt()]


@pytest.mark.parametrize("exc", FAILURES, ids=["a full disk", "Ctrl-C"])
def test_posegrid_keeps_the_previous_grid_when_its_plots_fail(tmp_path: Path, pgr, monkeypatch, exc) -> None:
    """The grid and four heatmaps were written when the 3-D picture fails: none replaces anything."""
    out, figs = tmp_path / "grid.parquet", tmp_path / "new" / "figs"
    out.write_bytes(PREVIOUS)
    _late(monkeypatch, pictures, "grasp_picture", exc)
    code, _, err = pgr("posegrid", REPO / "grasps" / "urdf_cube.yaml", "-o", out, "--plots", figs)
    assert code != 0, err
    assert out.read_bytes() == PREVIOUS
    assert not (tmp_path / "new").exists()
    assert no_leftovers(tmp_path)


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("together") / "r.parquet"
    run_ok("evaluate", EXAMPLES, "-H", "bf", "-H", "h4", "--pattern-profile", "-o", path)
    return path


@pytest.mark.parametrize("exc", FAILURES, ids=["a full disk", "Ctrl-C"])
def test_compare_keeps_the_previous_table_when_its_plots_fail(results: Path, tmp_path: Path, pgr, monkeypatch, exc) -> None:
    out, figs = tmp_path / "stats.parquet", tmp_path / "figs"
    out.write_bytes(PREVIOUS)
    figs.mkdir()
    (figs / "pgr_per_grasp.png").write_bytes(PREVIOUS)
    save, calls = plots.save_figure, []

    def third_fails(fig, path):  # two figures written, the third fails
        calls.append(path)
        if len(calls) == 3:
            raise exc
        save(fig, path)

    monkeypatch.setattr(plots, "save_figure", third_fails)
    code, _, err = pgr("compare", results, "-o", out, "--plots", figs)
    assert code != 0, err
    assert out.read_bytes() == PREVIOUS
    assert len(calls) == 3
    assert [p.name for p in figs.iterdir()] == ["pgr_per_grasp.png"] and (figs / "pgr_per_grasp.png").read_bytes() == PREVIOUS
    assert no_leftovers(tmp_path) and no_leftovers(figs)


@pytest.mark.parametrize("exc", FAILURES, ids=["a full disk", "Ctrl-C"])
def test_learn_keeps_the_previous_heuristic_when_its_plot_fails(results: Path, tmp_path: Path, pgr, monkeypatch, exc) -> None:
    out = tmp_path / "h.yaml"
    out.write_bytes(PREVIOUS)
    _late(monkeypatch, plots, "write_learn_plot", exc)
    code, _, err = pgr("learn", results, "-o", out, "--folds", "0", "--plots", tmp_path / "figs")
    assert code != 0, err
    assert out.read_bytes() == PREVIOUS
    assert not (tmp_path / "figs").exists() and no_leftovers(tmp_path)


def test_a_run_that_succeeds_writes_every_output(results: Path, tmp_path: Path, pgr) -> None:
    out, figs = tmp_path / "stats.parquet", tmp_path / "figs"
    out.write_bytes(PREVIOUS)
    code, _, err = pgr("compare", results, "-o", out, "--plots", figs)
    assert code == 0, err
    assert pq.read_table(out).num_rows > 0
    assert len(list(figs.iterdir())) == 4 and no_leftovers(tmp_path) and no_leftovers(figs)
