"""The Vizzy example grasps (`pgr example-grasps`, the shipped grasps/example.parquet)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
import scipy.io

import pgr_cli
from pgr_cli.examples import VIZZY_FINGERS, example_table, vizzy_hand, vizzy_pose
from pgr_cli.io import read_grasps
from conftest import REPO

SHIPPED = REPO / "grasps" / "example.parquet"


def _motors_of(hand) -> tuple[float, float, float]:
    """Invert the tables at each motor's first joint, using the slope stored in hand.S."""
    motors = []
    for motor, joint in ((0, 1), (1, 4), (2, 7)):
        table = VIZZY_FINGERS[motor][1][0]
        slope = hand.S[joint, motor]
        _, _, s, b = min(table, key=lambda seg: abs(seg[2] - slope))
        motors.append((hand.q[joint] - b) / s)
    return tuple(motors)


def test_tables_match_reference(data_dir: Path) -> None:
    """Joint angles, synergy matrix, bases and DH rows of SPEC §7 = the reference hands'."""
    files = sorted((data_dir / "grasps").glob("*.mat"))[::10]
    assert files
    for path in files:
        hand = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)["hand"]
        q, synergy = vizzy_pose(_motors_of(hand))
        np.testing.assert_allclose(q, hand.q, atol=1e-5, err_msg=path.name)
        np.testing.assert_allclose(synergy, hand.S, atol=1e-5, err_msg=path.name)
        bases, dh = vizzy_hand(q)
        for f, finger in enumerate(np.atleast_1d(hand.F)):
            np.testing.assert_allclose(bases[f], finger.base, atol=1e-9)
            np.testing.assert_allclose(dh[f], finger.DHpars, atol=1e-5)


def test_examples_valid_and_fast() -> None:
    table = example_table()
    assert 6 <= table.num_rows <= 8
    batches = list(read_grasps(table))  # every row passes validation
    ncs = [g["points"].shape[0] for b in batches for _, _, g in b]
    assert min(ncs) >= 4 and max(ncs) <= 8
    start = time.perf_counter()
    res = pgr_cli.evaluate(table, heuristic=["bf", "h2", "h3", "h4"])
    assert time.perf_counter() - start < 10
    pgr = {h: res.filter(pc.equal(res["heuristic"], h))["pgr"].to_numpy() for h in ("bf", "h2", "h3", "h4")}
    for h in ("h2", "h3", "h4"):
        assert np.all(pgr[h] <= pgr["bf"] * (1 + 1e-9))
    assert np.count_nonzero(pgr["bf"] > 1e-3) >= table.num_rows - 1


def test_shipped_file_is_current() -> None:
    """grasps/example.parquet is what `pgr example-grasps` writes."""
    if not SHIPPED.exists():
        pytest.fail(f"{SHIPPED} is missing: run `pgr example-grasps -o grasps/example.parquet`")
    shipped, fresh = pq.read_table(SHIPPED), example_table()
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
