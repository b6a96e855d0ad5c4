"""The shipped example grasps (grasps/example.parquet = `pgr grasp grasps/example.yaml`) and
the Vizzy hand file (grasps/hands/vizzy.yaml)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
import scipy.io
from conftest import REPO

import pgr_cli
from pgr_cli.config import load_grasp_config, load_hand
from pgr_cli.grasping import grasp_table
from pgr_cli.io import read_grasps

SHIPPED = REPO / "grasps" / "example.parquet"
CONFIG = REPO / "grasps" / "example.yaml"
VIZZY = REPO / "grasps" / "hands" / "vizzy.yaml"


def _fresh():
    cfg, hand = load_grasp_config(CONFIG)
    return grasp_table(cfg, hand)


def test_hand_file_matches_reference(data_dir: Path) -> None:
    """Bases and DH rows of the hand file = the reference hands' (SPEC §7)."""
    hand = load_hand(VIZZY).core()
    ref = scipy.io.loadmat(data_dir / "grasps" / "CubePos2_1.mat", squeeze_me=True, struct_as_record=False)["hand"]
    for f, finger in enumerate(np.atleast_1d(ref.F)):
        np.testing.assert_allclose(hand["fingers"][f]["base"], finger.base, atol=1e-12)
        np.testing.assert_allclose(np.delete(hand["fingers"][f]["dh"], 2, axis=1), np.delete(finger.DHpars, 2, axis=1))


def test_examples_valid() -> None:
    """Every example row passes validation and evaluates (its wall time is a benchmark figure:
    "Wall time of whole runs" in benchmarks/run.py)."""
    table = _fresh()
    assert 6 <= table.num_rows <= 8
    batches = list(read_grasps(table))  # every row passes validation
    ncs = [g["points"].shape[0] for b in batches for _, _, g in b]
    assert min(ncs) >= 4 and max(ncs) <= 8
    res = pgr_cli.evaluate(table, heuristic=["bf", "h2", "h3", "h4"])
    pgr = {h: res.filter(pc.equal(res["heuristic"], h))["pgr"].to_numpy() for h in ("bf", "h2", "h3", "h4")}
    for h in ("h2", "h3", "h4"):
        assert np.all(pgr[h] <= pgr["bf"] * (1 + 1e-9))
    assert np.count_nonzero(pgr["bf"] > 1e-3) >= table.num_rows - 1


def test_shipped_file_is_current() -> None:
    """grasps/example.parquet is what `pgr grasp grasps/example.yaml` writes."""
    if not SHIPPED.exists():
        pytest.fail(f"{SHIPPED} is missing: run `pgr grasp grasps/example.yaml -o grasps/example.parquet`")
    shipped, fresh = pq.read_table(SHIPPED), _fresh()
    assert shipped.schema.names == fresh.schema.names
    for name in fresh.schema.names:
        a, b = shipped[name].to_pylist(), fresh[name].to_pylist()
        if name in ("grasp_id", "source", "finger", "link"):
            assert a == b, name
        else:
            for x, y in zip(a, b):
                assert (x is None) == (y is None), name
                if x is not None:
                    np.testing.assert_allclose(np.array(x), np.array(y), rtol=1e-12, atol=1e-9, err_msg=name)
