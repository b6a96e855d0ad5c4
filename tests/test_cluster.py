"""Issue 14: ``evaluate`` and ``posegrid`` on a Dask cluster (``--cluster``, ``client=``) give
the local run's results: the same rows in the same order, PGR bit for bit, the same
best_states and counts, whatever the workers (one LocalCluster of 2 worker processes, 1 thread
each, for the module); a large set split into index ranges; a worker killed mid-run; Ctrl-C /
SIGTERM cancel every pending unit; bad input and an unreachable scheduler are one line, exit 2;
the local path never imports dask."""

from __future__ import annotations

import math
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import distributed
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from helpers import assert_one_error_line, grasp_row, pgr_command, run_pgr, write_grasps

import pgr_cli
from pgr_cli import cluster, cluster_client, cluster_units
from pgr_cli.api import Settings
from pgr_cli.errors import InputError, OptionError
from pgr_cli.schema import RESULTS_SCHEMA, row_to_grasp
from pgr_cli.syngrasp import import_syngrasp

REPO = Path(__file__).resolve().parents[1]
HEURISTICS = ["bf", "h1", "h2", "h3", "h4"]


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of 2 worker processes (they inherit this environment: PYTHONPATH, the
    build of pgr under test)."""
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40) as lc,
        distributed.Client(lc) as c,
    ):
        yield c


@pytest.fixture(scope="module")
def large_diameter(data_dir: Path, tmp_path_factory) -> Path:
    """The 13-contact LargeDiameter grasp of the reference's drawn/ grasps (3^13 BF)."""
    out = tmp_path_factory.mktemp("drawn") / "large.parquet"
    assert import_syngrasp([data_dir / "drawn" / "LargeDiameter.mat"], out) == 1
    return out


@pytest.fixture(scope="module")
def large_local(large_diameter: Path) -> pa.Table:
    return pgr_cli.evaluate(large_diameter, heuristic="bf", threads=2)


def assert_same_results(got: pa.Table, want: pa.Table) -> None:
    """Rows, order and every column but the wall time equal; PGR and PCR bit for bit."""
    assert got.schema == want.schema == RESULTS_SCHEMA
    assert got.num_rows == want.num_rows > 0
    for name in got.column_names:
        if name == "seconds":
            continue
        if pa.types.is_list(got.schema.field(name).type):  # pattern_pgr: every value's bits
            bits = lambda t: [None if v is None else np.asarray(v, dtype=np.float64).view(np.uint64).tolist() for v in t[name].to_pylist()]  # noqa: E731
            assert bits(got) == bits(want), name
            continue
        a, b = got[name].to_numpy(zero_copy_only=False), want[name].to_numpy(zero_copy_only=False)
        if a.dtype == np.float64:
            assert (a.view(np.uint64) == b.view(np.uint64)).all(), name
        else:
            assert a.tolist() == b.tolist(), name


def assert_nothing_held(client, timeout: float = 30) -> None:
    """The run let go of every unit (no task stays on the scheduler, without waiting for the
    garbage collector)."""
    deadline = time.monotonic() + timeout
    held = lambda: client.run_on_scheduler(lambda dask_scheduler: sorted(str(k) for k in dask_scheduler.tasks))  # noqa: E731
    while held() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert held() == []


def on_cluster(client, source, settings: Settings, **kw) -> pa.Table:
    return pa.Table.from_batches(list(cluster.iter_evaluate_on(client, source, settings, **kw)), schema=RESULTS_SCHEMA)


def test_the_local_path_never_imports_dask(tmp_path: Path) -> None:
    code = (
        "import sys; import pgr_cli; from pgr_cli.cli import run; "
        f"pgr_cli.evaluate({str(REPO / 'grasps/example.parquet')!r}, heuristic='h4'); "
        f"assert run(['evaluate', {str(REPO / 'grasps/example.parquet')!r}, '-o', {str(tmp_path / 'r.parquet')!r}]) == 0; "
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')); "
        "assert not bad, bad"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("objective, range_size", [("syngrasp", None), ("margin", 200)])
def test_the_vizzy_grasps_equal_the_local_run(client, vizzy_table: pa.Table, objective: str, range_size: int) -> None:
    """All 132 grasps with BF and H1-H4; with ranges of 200 combinations every BF of 6 or more
    contacts (and every large H1/H3 set) is split across the workers too."""
    settings = Settings(heuristics=HEURISTICS, objective=objective)
    want = pgr_cli.evaluate(vizzy_table, heuristic=HEURISTICS, objective=objective, threads=2)
    got = on_cluster(client, vizzy_table, settings, range_size=range_size)
    assert_same_results(got, want)
    assert_nothing_held(client)
    if range_size is not None:
        assert (want["n_combinations"].to_numpy() > range_size).sum() > 100  # the split is exercised
    else:  # the API's client= is the same path
        assert_same_results(pgr_cli.evaluate(vizzy_table, heuristic=HEURISTICS, objective=objective, client=client), want)


def test_learned_heuristics_budgets_profiles_and_max_masses_equal_the_local_run(client, vizzy_table: pa.Table, tmp_path: Path) -> None:
    """Two heuristic files among fixed heuristics, their sets split in ranges of 200; and the
    options whose pairs stay whole (a budget, the pattern profile, the max-mass search)."""
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text("patterns:\n  - {state1: 3, state2: 0, rest: detached}\n")
    b.write_text("patterns:\n  - {state1: 2, state2: 2, rest: detached}\n  - {state1: 2, state2: 3, rest: detached}\n")
    hs = ["bf", str(a), "h4", str(b)]
    want = pgr_cli.evaluate(vizzy_table, heuristic=hs, threads=2)
    got = on_cluster(client, vizzy_table, Settings(heuristics=hs), range_size=200)
    assert_same_results(got, want)
    assert len(set(want["heuristic"].to_pylist())) == 4
    few = vizzy_table.slice(40, 6)
    for options in ({"heuristic": ["bf", str(b)], "budget": 50}, {"heuristic": ["bf", "h4"], "pattern_profile": True}, {"heuristic": ["h2"], "max_mass": True}):
        want = pgr_cli.evaluate(few, threads=2, **options)
        settings = Settings(heuristics=options["heuristic"], **{k: v for k, v in options.items() if k != "heuristic"})
        assert_same_results(on_cluster(client, few, settings, range_size=20), want)
    assert want["max_mass_kg"].null_count == 0 and not want["exhaustive"].to_pylist() == [False] * 6
    assert_nothing_held(client)


def test_a_13_contact_bf_split_into_ranges_equals_the_local_bf(client, large_diameter: Path, large_local: pa.Table) -> None:
    n = large_local["n_combinations"][0].as_py()
    ranges = math.ceil(n / cluster.range_size(n))
    assert n == 3**13 and ranges >= 16  # the split: 98 ranges of 16,384
    done = []
    got = on_cluster(client, large_diameter, Settings(heuristics=("bf",)), progress=lambda d, t: done.append((d, t)))
    assert_same_results(got, large_local)
    assert done[-1] == (n, n) and len(done) == ranges


def test_the_posegrid_grid_equals_the_local_grid(client) -> None:
    from pgr_cli.config import NoiseSpec, load_posegrid_config
    from pgr_cli.posegrid import grid_table

    cfg, hand = load_posegrid_config(REPO / "grasps" / "cube60.yaml")
    grid = cfg.grid.model_copy(
        update={"x": cfg.grid.x.model_copy(update={"start": 71, "stop": 80}), "y": cfg.grid.y.model_copy(update={"start": -9, "stop": -5})}
    )
    # 8 cells (2 units of 4) with noise: the draws of a cell follow its index in the grid
    cfg = cfg.model_copy(update={"grid": grid, "heuristic": "h4", "noise": NoiseSpec(samples=3, seed=5)})
    want = grid_table(cfg, hand, threads=2)
    got = grid_table(cfg, hand, client=client)
    assert_nothing_held(client)
    assert want.num_rows == 8 > cluster.CELLS_PER_TASK
    assert got.drop(["seconds"]).equals(want.drop(["seconds"]))
    assert want["p_success"].null_count == 0


def test_bad_input_is_refused_on_the_client_before_any_unit(client, tmp_path: Path, monkeypatch) -> None:
    rows = [grasp_row(f"g{k}") for k in range(40)]
    rows[37]["normals"][1] = [0.0, 0.0, 0.01]
    path = write_grasps(tmp_path / "bad.parquet", rows)
    with pytest.raises(InputError) as local:
        pgr_cli.evaluate(path, heuristic="bf")
    submitted = []
    monkeypatch.setattr(client, "submit", lambda *a, **k: submitted.append(a))
    with pytest.raises(InputError) as remote:
        pgr_cli.evaluate(path, heuristic="bf", client=client)
    assert str(remote.value) == str(local.value) and "row 37" in str(local.value)
    assert submitted == []


def test_errors_of_a_worker_reach_the_client_whole() -> None:
    from pgr_cli import _core

    e = InputError("f.parquet", "bad", row=3, field="mu", grasp_id="g")
    assert str(pickle.loads(pickle.dumps(e))) == str(e)
    o = OptionError("--kg", "too big")
    assert str(pickle.loads(pickle.dumps(o))) == str(o)
    try:
        _core.search_range(row_to_grasp(grasp_row()), "bf", 0, 1, max_combinations=5)
    except _core.CombinationLimitError as limit:
        back = pickle.loads(pickle.dumps(limit))
        assert (back.index, back.heuristic, back.count, back.limit) == (0, "bf", 27, 5)
    else:
        pytest.fail("no CombinationLimitError")


class _Workers:
    """A stand-in for a client whose workers answer ``client.run(versions)`` with ``answer``."""

    def __init__(self, answer) -> None:
        self.answer = answer

    def wait_for_workers(self, n: int, timeout: float) -> None:
        pass

    def run(self, f):
        if isinstance(self.answer, Exception):
            raise self.answer
        return self.answer


def test_workers_must_run_the_clients_pgr() -> None:
    mine = cluster_units.versions()
    assert cluster_client.check_workers(_Workers({"tcp://a:1": mine, "tcp://b:1": mine})) == 2
    with pytest.raises(cluster_client.ClusterError) as e:
        cluster_client.check_workers(_Workers({"tcp://a:1": mine, "tcp://b:1": ("0.0.1", "0.0.1")}))
    assert "tcp://b:1 runs pgr 0.0.1" in str(e.value) and "\n" not in str(e.value) and e.value.exit_code == 2
    with pytest.raises(cluster_client.ClusterError, match="cannot run pgr .*ModuleNotFoundError"):
        cluster_client.check_workers(_Workers(ModuleNotFoundError("No module named 'pgr_cli'")))


def test_every_unit_checks_the_workers_pgr(client) -> None:
    """A worker that joins after the start-up check: each unit compares the versions first; a
    unit that fails for a reason not pgr's is one ClusterError line too."""
    f = client.submit(cluster_units.same_pgr, ("0.0.1", "0.0.1"), pure=False)
    distributed.wait([f])
    with pytest.raises(cluster_client.ClusterError, match="runs pgr .* the client pgr 0.0.1"):
        cluster._raise_unit_error(f)
    g = client.submit(int, "not a number", pure=False)
    distributed.wait([g])
    with pytest.raises(cluster_client.ClusterError, match="failed on a Dask worker .ValueError"):
        cluster._raise_unit_error(g)
    client.cancel([f, g])


def test_a_scheduler_that_does_not_answer_is_one_line(tmp_path: Path) -> None:
    out = tmp_path / "r.parquet"
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"}
    r = subprocess.run(
        [*pgr_command(), "evaluate", REPO / "grasps/example.parquet", "-o", out, "--cluster", "tcp://127.0.0.1:9"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert_one_error_line(r.returncode, r.stderr, "tcp://127.0.0.1:9", "does not answer within 1 s")
    assert not out.exists()
    r = run_pgr("evaluate", REPO / "grasps/example.parquet", "-o", out, "--cluster", "local:many")
    assert_one_error_line(r.returncode, r.stderr, "--cluster", "local:N")
    assert not out.exists()


def _others_tasks(client) -> list[str]:
    """The tasks that clients other than this test's want (a ``pgr`` subprocess's units)."""
    me = client.id
    return client.run_on_scheduler(
        lambda dask_scheduler: sorted(str(ts.key) for cid, cs in dask_scheduler.clients.items() if cid != me for ts in cs.wants_what)
    )


def _wait_no_other_tasks(client, timeout: float = 60) -> None:
    """Until no other client wants a task; fails after ``timeout``."""
    deadline = time.monotonic() + timeout
    while _others_tasks(client) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _others_tasks(client) == []


@pytest.mark.parametrize("sig, code, line", [(signal.SIGINT, 130, "pgr: interrupted"), (signal.SIGTERM, 143, "pgr: terminated")])
def test_a_signal_cancels_every_pending_unit(client, large_diameter: Path, tmp_path: Path, sig: int, code: int, line: str) -> None:
    """``pgr evaluate --cluster tcp://...`` on the module's cluster: stopped once its units are
    on the scheduler, it exits with the one line, writes nothing, and its units go."""
    _wait_no_other_tasks(client)
    out = tmp_path / "r.parquet"
    out.write_bytes(b"previous results")
    child = subprocess.Popen(
        [*pgr_command(), "evaluate", large_diameter, "-H", "bf", "-o", out, "--cluster", client.scheduler.address],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while len(_others_tasks(client)) < 10 and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert child.poll() is None, child.communicate()
    child.send_signal(sig)
    _, err = child.communicate(timeout=60)
    assert child.returncode == code, err
    assert err.strip().splitlines() == [line]
    assert out.read_bytes() == b"previous results"
    _wait_no_other_tasks(client)  # cancelled, the running units stopped (tests/test_cluster_peers.py watches their CPU)


def test_the_command_line_on_a_cluster(client, tmp_path: Path) -> None:
    """``pgr evaluate`` / ``pgr posegrid --cluster tcp://...``: the local files and lines; the
    summary names the workers."""
    address = client.scheduler.address
    ex = REPO / "grasps" / "example.parquet"
    r = run_pgr("evaluate", ex, "-H", "bf", "-H", "h4", "-o", tmp_path / "remote.parquet", "--cluster", address)
    assert r.returncode == 0, r.stderr
    assert "2 Dask workers" in r.stdout
    assert run_pgr("evaluate", ex, "-H", "bf", "-H", "h4", "-o", tmp_path / "local.parquet").returncode == 0
    assert_same_results(pq.read_table(tmp_path / "remote.parquet"), pq.read_table(tmp_path / "local.parquet"))
    grids = []
    for extra in (("--cluster", address), ()):
        out = tmp_path / f"grid{len(grids)}.parquet"
        r = run_pgr("posegrid", REPO / "grasps" / "cube60.yaml", "-o", out, *extra)
        assert r.returncode == 0, r.stderr
        grids.append((pq.read_table(out).drop(["seconds"]), [line for line in r.stdout.splitlines() if line.startswith("best by")]))
    assert grids[0][0].equals(grids[1][0]) and grids[0][1] == grids[1][1] and len(grids[0][1]) == 2


def test_a_worker_killed_during_a_split_bf_changes_nothing(client, large_diameter: Path, large_local: pa.Table) -> None:
    """SIGKILL one worker process when the first range is back: Dask reruns its units on the
    other worker and the restarted one; the result is still the local BF. (Last: the cluster
    has a new worker afterwards.)"""
    before = client.run(os.getpid)
    victim = sorted(before.values())[0]
    killed = []

    def progress(done: int, total: int) -> None:
        if not killed:
            os.kill(victim, signal.SIGKILL)
            killed.append(done)

    got = on_cluster(client, large_diameter, Settings(heuristics=("bf",)), progress=progress)
    assert killed and killed[0] < large_local["n_combinations"][0].as_py()
    assert_same_results(got, large_local)
    client.wait_for_workers(2, timeout=60)
    assert victim not in client.run(os.getpid).values()
