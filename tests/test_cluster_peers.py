"""``--cluster`` against peers that are not a healthy Dask scheduler, and stopping a run on a
cluster: a peer that accepts the connection and stays silent, announces a 2^62-byte frame,
sends garbage or a truncated frame, closes at once or speaks HTTP, a scheduler that stopped
(SIGSTOP) are one line, exit 2, within about Dask's connect timeout; malformed addresses are
refused up front, saying what is accepted; Ctrl-C / SIGTERM stop the units running on the
workers (their CPU time stops growing) and end the run promptly."""

from __future__ import annotations

import json
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import distributed
import pytest
from helpers import assert_one_error_line, pgr_command

from pgr_cli import cluster, cluster_client, cluster_units
from pgr_cli.errors import OptionError
from pgr_cli.syngrasp import import_syngrasp

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "grasps" / "example.parquet"
CONNECT_1S = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"}
HANG = 20  # seconds: a run that takes longer has hung (the bounds are generous; no timing is asserted tightly)


# --- peers that are not a Dask scheduler ---------------------------------------------------------


def _silent(c: socket.socket) -> None:
    pass


def _huge_frame(c: socket.socket) -> None:
    c.sendall(struct.pack("<Q", 2**62))  # a frame count (or length) of 2^62


def _garbage(c: socket.socket) -> None:
    c.sendall(bytes(range(256)) * 16)


def _truncated(c: socket.socket) -> None:
    c.sendall(struct.pack("<Q", 64) + b"\x01\x02\x03")  # a message of 64 bytes announced, 3 sent


def _close_at_once(c: socket.socket) -> None:
    c.close()


def _http(c: socket.socket) -> None:
    c.recv(65536)
    c.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 11\r\nConnection: close\r\n\r\nBad Request")
    c.close()


class FakePeer:
    """A TCP server on 127.0.0.1 in a thread: ``answer(connection)`` for each connection
    accepted; the connections it leaves open stay open until :meth:`close`."""

    def __init__(self, answer) -> None:
        self.server = socket.create_server(("127.0.0.1", 0))
        self.address = f"tcp://127.0.0.1:{self.server.getsockname()[1]}"
        self.answer = answer
        self.held: list[socket.socket] = []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while True:
            try:
                c, _ = self.server.accept()
            except OSError:
                return
            self.held.append(c)
            try:
                self.answer(c)
            except OSError:
                pass

    def close(self) -> None:
        self.server.close()
        for c in self.held:
            c.close()


@pytest.fixture
def peer(request) -> Iterator[FakePeer]:
    p = FakePeer(request.param)
    yield p
    p.close()


def _pgr(*args: object, env=None, timeout: float = 120) -> tuple[subprocess.CompletedProcess, float]:
    started = time.monotonic()
    r = subprocess.run([*pgr_command(), *map(str, args)], capture_output=True, text=True, timeout=timeout, env=env)
    return r, time.monotonic() - started


@pytest.mark.parametrize(
    "peer, said",
    [
        (_silent, "did not complete Dask's handshake within 1 s"),
        (_truncated, "did not complete Dask's handshake within 1 s"),
        (_huge_frame, "does not speak Dask's protocol"),
        (_garbage, "does not speak Dask's protocol"),
        (_close_at_once, ""),  # "closed the connection", or "does not answer" when Dask's connect retried
        (_http, ""),
    ],
    indirect=["peer"],
    ids=["silent", "truncated", "huge-frame", "garbage", "closes", "http"],
)
@pytest.mark.parametrize("command", ["evaluate", "posegrid"])
def test_a_peer_that_is_not_a_scheduler_is_one_line(peer: FakePeer, said: str, command: str, tmp_path: Path) -> None:
    out = tmp_path / "r.parquet"
    source = EXAMPLE if command == "evaluate" else REPO / "grasps" / "cube60.yaml"
    r, seconds = _pgr(command, source, "-o", out, "--cluster", peer.address, env=CONNECT_1S)
    assert_one_error_line(r.returncode, r.stderr, peer.address, said)
    assert seconds < HANG, seconds
    assert not out.exists()


def test_a_huge_frame_allocates_nothing() -> None:
    """The handshake's reader refuses a 2^62-byte frame (numpy cannot allocate it): the client's
    memory does not grow."""
    import resource

    p = FakePeer(_huge_frame)
    try:
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        with pytest.raises(cluster_client.ClusterError, match="does not speak Dask's protocol"):
            cluster_client.handshake(p.address, 1.0)
        assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 100_000  # kB
    finally:
        p.close()


# --- addresses ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "address, said",
    [
        ("garbage", "no scheme"),
        ("", "no scheme"),
        ("127.0.0.1:8786", "no scheme"),
        ("inproc://x", "cannot reach a scheduler in another process"),
        ("udp://host:8786", "unknown scheme"),
        ("tcp://", "not HOST:PORT"),
        ("tcp://host", "missing port"),
        ("tcp://host:notaport", "not HOST:PORT"),
        ("tcp://host:99999", "port 99999 is not in 1-65535"),
        ("tcp://host:0", "port 0 is not in 1-65535"),
        ("tcp://:8786", "no host"),
        ("tcp://::1:8786", "ipv6 needs brackets"),
        ("local:", "local:N"),
        ("local:0", "local:N"),
        ("local:x", "local:N"),
    ],
)
def test_a_malformed_address_is_refused_up_front(address: str, said: str) -> None:
    started = time.monotonic()
    with pytest.raises(OptionError) as e:
        cluster_client.check_address(address)
    text = str(e.value)
    assert said in text and repr(address) in text and "\n" not in text
    assert "expected local:N or a scheduler's tcp://HOST:PORT (or tls://, ws://, wss://)" in text
    assert time.monotonic() - started < 1  # parsed, not connected to


@pytest.mark.parametrize(
    "address",
    [
        "local:1",
        "local:1024",
        "tcp://scheduler:8786",
        "tcp://10.0.0.1:1",
        "tls://scheduler:8786",
        "tcp://[::1]:8786",
        "ws://scheduler:8786",
        "wss://scheduler:443",
    ],
)
def test_well_formed_addresses_pass(address: str) -> None:
    cluster_client.check_address(address)


@pytest.mark.parametrize("address", ["garbage", "inproc://x", "tcp://", "tcp://host:notaport", "tcp://127.0.0.1:99999", ""])
def test_the_command_line_refuses_a_malformed_address(address: str, tmp_path: Path) -> None:
    out = tmp_path / "r.parquet"
    r, seconds = _pgr("evaluate", EXAMPLE, "-o", out, "--cluster", address)
    line = assert_one_error_line(r.returncode, r.stderr, "--cluster", repr(address), "tcp://HOST:PORT")
    assert "does not answer" not in line
    assert seconds < HANG and not out.exists()


# --- a scheduler that stops answering -----------------------------------------------------------


def test_a_call_that_hangs_is_cut_at_its_deadline() -> None:
    started = time.monotonic()
    with pytest.raises(cluster_client.ClusterError, match="no answer"):
        cluster_client.within(0.3, "no answer", lambda: time.sleep(60))
    assert time.monotonic() - started < 5
    assert cluster_client.within(5, "no answer", lambda: 42) == 42
    with pytest.raises(ZeroDivisionError):
        cluster_client.within(5, "no answer", lambda: 1 / 0)


class _Silent:
    """A client whose scheduler stopped answering: every call hangs."""

    def wait_for_workers(self, n: int, timeout: float) -> None:
        time.sleep(3600)

    def run(self, f):
        time.sleep(3600)


class _SilentRun(_Silent):
    def wait_for_workers(self, n: int, timeout: float) -> None:
        pass


@pytest.mark.parametrize("client, said", [(_Silent(), "scheduler did not answer"), (_SilentRun(), "workers did not answer")])
def test_check_workers_ends_when_the_scheduler_stops_answering(client, said: str, monkeypatch) -> None:
    monkeypatch.setattr(cluster_client, "connect_timeout", lambda: 0.5)
    started = time.monotonic()
    with pytest.raises(cluster_client.ClusterError, match=said):
        cluster_client.check_workers(client)
    assert time.monotonic() - started < 10


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory) -> Iterator[dict]:
    """``dask scheduler`` and one ``dask worker --no-nanny --nthreads 1`` as processes of their
    own (the worker's pid is the process that runs the units)."""
    folder = tmp_path_factory.mktemp("dask")
    file = folder / "scheduler.json"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    scheduler = subprocess.Popen([*dask, "--scheduler-file", file, "--port", "0", "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", file, "--nthreads", "1", "--no-nanny", "--no-dashboard"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        with distributed.Client(address, timeout=30) as c:
            c.wait_for_workers(1, timeout=60)
        yield {"address": address, "scheduler": scheduler, "worker": worker}
    finally:
        for p in (worker, scheduler):
            p.send_signal(signal.SIGCONT)
            p.terminate()
        for p in (worker, scheduler):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_a_scheduler_that_stopped_is_one_line(dask_cluster: dict, tmp_path: Path) -> None:
    """A SIGSTOPped scheduler: the kernel accepts the connection, nothing answers."""
    out = tmp_path / "r.parquet"
    dask_cluster["scheduler"].send_signal(signal.SIGSTOP)
    try:
        r, seconds = _pgr("evaluate", EXAMPLE, "-o", out, "--cluster", dask_cluster["address"], env=CONNECT_1S)
    finally:
        dask_cluster["scheduler"].send_signal(signal.SIGCONT)
    assert_one_error_line(r.returncode, r.stderr, dask_cluster["address"], "within 1 s")
    assert seconds < HANG and not out.exists()


# --- stopping the units on the workers ----------------------------------------------------------


def _cpu_seconds(pid: int) -> float:
    """utime + stime of a process (/proc/PID/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _busy(pid: int, seconds: float = 0.5) -> float:
    """The CPU seconds ``pid`` used over ``seconds`` of wall time."""
    before = _cpu_seconds(pid)
    time.sleep(seconds)
    return _cpu_seconds(pid) - before


def _wait_busy(pid: int, child: subprocess.Popen, timeout: float = 120) -> None:
    """Until ``pid`` has computed for 2 s on end (the unit runs, not the start-up)."""
    deadline = time.monotonic() + timeout
    hot = 0
    while hot < 4:
        assert child.poll() is None, child.communicate()
        assert time.monotonic() < deadline, "the unit never started"
        hot = hot + 1 if _busy(pid) > 0.3 else 0


def _wait_idle(pid: int, timeout: float = 10) -> float:
    """Seconds until ``pid`` uses under 10% of a core (over 0.5 s); fails after ``timeout``."""
    started = time.monotonic()
    while _busy(pid) > 0.05:
        assert time.monotonic() - started < timeout, "the worker still computes"
    return time.monotonic() - started


@pytest.fixture(scope="module")
def large_diameter(data_dir: Path, tmp_path_factory) -> Path:
    """The 13-contact LargeDiameter grasp (3^13 BF: seconds per BF on one thread; with
    --max-mass one unit of several BFs)."""
    out = tmp_path_factory.mktemp("drawn") / "large.parquet"
    assert import_syngrasp([data_dir / "drawn" / "LargeDiameter.mat"], out) == 1
    return out


@pytest.mark.parametrize("sig, code, line", [(signal.SIGINT, 130, "pgr: interrupted"), (signal.SIGTERM, 143, "pgr: terminated")])
def test_a_signal_stops_the_unit_running_on_the_worker(dask_cluster: dict, large_diameter: Path, tmp_path: Path, sig: int, code: int, line: str) -> None:
    """An unsplit --max-mass unit (minutes of BFs on one worker thread): once the client is
    stopped, the worker's CPU time stops growing within seconds, not when the unit ends."""
    worker = dask_cluster["worker"].pid
    _wait_idle(worker, timeout=60)
    out = tmp_path / "r.parquet"
    out.write_bytes(b"previous results")
    child = subprocess.Popen(
        [*pgr_command(), "evaluate", large_diameter, "-H", "bf", "--max-mass", "-o", out, "--cluster", dask_cluster["address"]],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_busy(worker, child)
    child.send_signal(sig)
    _, err = child.communicate(timeout=60)
    assert child.returncode == code, err
    assert err.strip().splitlines() == [line]
    assert out.read_bytes() == b"previous results"
    assert _wait_idle(worker) < 10


@pytest.mark.parametrize("unit", ["range", "evaluate"])
def test_a_cancelled_unit_stops_on_the_worker(dask_cluster: dict, large_diameter: Path, unit: str) -> None:
    """A whole 3^13 BF in one range; a --max-mass evaluate unit: cancelled once running, the
    unit stops (the worker goes idle) and its future is cancelled, not an error."""
    import pyarrow.parquet as pq

    from pgr_cli.api import Settings

    worker = dask_cluster["worker"].pid
    _wait_idle(worker, timeout=60)
    ipc = cluster_units.to_ipc(pq.read_table(large_diameter).to_batches()[0])
    with distributed.Client(dask_cluster["address"], timeout=30) as client:
        if unit == "range":
            f = client.submit(cluster_units.range_unit, ipc, 0, 0, 3**13, Settings(heuristics=("bf",)), cluster_units.versions(), pure=False)
        else:
            f = client.submit(
                cluster_units.evaluate_unit, ipc, 0, Settings(heuristics=("bf",), max_mass=True), "large.parquet", cluster_units.versions(), pure=False
            )
        deadline = time.monotonic() + 60
        while _busy(worker, 0.3) < 0.15:
            assert time.monotonic() < deadline and f.status == "pending", f.status
        client.cancel([f])
        assert _wait_idle(worker) < 10
        assert f.status == "cancelled"


def _stopped(done: int, total: int) -> None:
    raise cluster_units.UnitCancelled("released")


def test_every_unit_passes_the_stop_check_to_the_core(monkeypatch) -> None:
    """Each kind of unit gives the core its stop check (the core calls it at least once, at the
    end of the call): a check that raises stops the unit with UnitCancelled."""
    import pyarrow.parquet as pq

    from pgr_cli.api import Settings
    from pgr_cli.config import load_posegrid_config
    from pgr_cli.posegrid import grid_table

    monkeypatch.setattr(cluster_units, "stop_check", lambda: _stopped)
    ipc = cluster_units.to_ipc(pq.read_table(EXAMPLE).slice(0, 2).to_batches()[0])
    mine = cluster_units.versions()
    with pytest.raises(cluster_units.UnitCancelled):
        cluster_units.evaluate_unit(ipc, 0, Settings(heuristics=("h4",)), "example.parquet", mine)
    with pytest.raises(cluster_units.UnitCancelled):
        cluster_units.range_unit(ipc, 0, 0, 10, Settings(heuristics=("bf",)), mine)
    cfg, hand = load_posegrid_config(REPO / "grasps" / "cube60.yaml")
    study = {}

    class Catch:  # the study grid_on submits
        def submit(self, f, *args, **kw):
            study["kw"] = args[0]
            raise RuntimeError("caught")

    monkeypatch.setattr(cluster, "check_workers", lambda client: 1)
    with pytest.raises(RuntimeError, match="caught"):
        grid_table(cfg, hand, client=Catch())
    with pytest.raises(cluster_units.UnitCancelled):
        cluster_units.grid_unit(study["kw"], cfg.centers()[:2], 0, mine)


def test_the_stop_check_is_none_off_a_worker() -> None:
    assert cluster_units.stop_check() is None


def test_sigterm_on_a_local_cluster_exits_promptly(large_diameter: Path, tmp_path: Path) -> None:
    """``--cluster local:1 --max-mass``: SIGTERM once the worker computes; the run exits 143
    without waiting for the unit, and leaves no worker process behind."""
    out = tmp_path / "r.parquet"
    child = subprocess.Popen(
        [*pgr_command(), "evaluate", large_diameter, "-H", "bf", "--max-mass", "-o", out, "--cluster", "local:1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        workers: list[int] = []
        hot = 0
        while hot < 4:  # the worker process (the child's descendant that computes) busy for 2 s: the unit runs
            assert child.poll() is None, child.communicate()
            assert time.monotonic() < deadline, "the unit never started"
            around = {pid: _cpu_seconds(pid) for pid in _descendants(child.pid)}
            time.sleep(0.5)
            busy = [pid for pid, cpu in around.items() if Path(f"/proc/{pid}").exists() and _cpu_seconds(pid) - cpu > 0.3]
            hot = hot + 1 if busy and busy == workers else 0
            workers = busy
        child.send_signal(signal.SIGTERM)
        started = time.monotonic()
        _, err = child.communicate(timeout=60)
        seconds = time.monotonic() - started
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 143, err
    assert err.strip().splitlines() == ["pgr: terminated"]
    assert seconds < 3.5, seconds  # was 4.2 s: the unit ran on until the LocalCluster gave up waiting for it
    assert not out.exists()
    time.sleep(0.5)
    assert not [pid for pid in workers if Path(f"/proc/{pid}").exists() and "Z" not in _state(pid)]


def _descendants(pid: int) -> list[int]:
    children = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    children.append(int(entry.name))
            except (OSError, IndexError):
                continue
    return children + [d for c in children for d in _descendants(c)]


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_text().replace("\0", " ")
    except OSError:
        return ""


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return "Z"


def test_a_local_cluster_beside_another_is_quiet(tmp_path: Path) -> None:
    """Port 8787 (Dask's default dashboard port) taken by another cluster: ``local:1`` runs
    without a warning."""
    held = socket.socket()
    try:
        held.bind(("", 8787))
        held.listen(1)
    except OSError:  # already taken by someone else: the same situation
        pass
    try:
        r, _ = _pgr("evaluate", EXAMPLE, "-o", tmp_path / "r.parquet", "--cluster", "local:1")
    finally:
        held.close()
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
