"""``evaluate`` and ``posegrid`` on a Dask cluster (``--cluster ADDRESS``, ``client=``).

The one place that knows Dask (``dask.distributed``, the optional extra ``pgr[cluster]``); it
is imported only when a cluster is asked for. The client validates everything first (the
local path's checks), then cuts the work into units whose results do not depend on the
cluster: consecutive grasps in Arrow record batches of at most :data:`GRASPS_PER_TASK` (one
``_core.evaluate`` call each), except a grasp with a (grasp, heuristic) set larger than
:data:`MIN_RANGE` combinations, whose sets are searched in index ranges of
:func:`range_size` (a function of the set's size alone; ``_core.search_range``) and merged by the core (``_core.merge_ranges``: the first best by
enumeration order, so bit-identical to the local search); pose-grid cells in runs of
:data:`CELLS_PER_TASK` that keep their index in the grid. Dask schedules the units, reruns
those of a worker that dies, and the client puts the results back in input order. Ctrl-C /
SIGTERM (``errors.Stopped``) or any error cancels every unit not yet finished, and the units
already running on the workers stop within a fraction of a second
(:func:`pgr_cli.cluster_units.stop_check`).
"""

from __future__ import annotations

import contextlib
import logging
from collections import deque
from collections.abc import Callable, Iterator
from typing import Any, NoReturn, Optional

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from . import _core
from .cluster_units import ClusterError, evaluate_unit, from_ipc, grid_unit, identity, range_unit, search_options, to_ipc, versions
from .errors import OptionError, PgrError

MIN_RANGE = 1 << 14  # the smallest range of a split set; a (grasp, heuristic) set larger than this is split
MAX_RANGE = 1 << 20  # the largest range
RANGES_PER_SET = 1024  # a split set is cut into about this many ranges, within those sizes
GRASPS_PER_TASK = 16  # grasps per evaluate unit
CELLS_PER_TASK = 4  # pose-grid cells per unit
MIN_IN_FLIGHT = 256  # units submitted ahead of the results (at least 4 per worker thread)

Progress = Callable[[int, int], None]


def range_size(n: int) -> int:
    """The size of the ranges a set of ``n`` combinations is cut into: about
    :data:`RANGES_PER_SET` ranges, at least :data:`MIN_RANGE` and at most :data:`MAX_RANGE`
    combinations each (3^13: 98 ranges of 16,384; 3^20: 3,326 of 1,048,576). It depends on
    ``n`` alone, so neither the split nor the result depends on the cluster."""
    return min(max(n // RANGES_PER_SET, MIN_RANGE), MAX_RANGE)


def _distributed():
    try:
        import distributed
    except ImportError:
        raise ClusterError("--cluster needs dask.distributed: pip install 'pgr[cluster]'") from None
    logging.getLogger("distributed").setLevel(logging.ERROR)  # the one-line contract on stderr
    return distributed


SCHEMES = ("tcp", "tls", "ws", "wss")  # Dask's transports that reach a scheduler in another process
ADDRESSES = "local:N or a scheduler's tcp://HOST:PORT (or tls://, ws://, wss://), e.g. tcp://scheduler:8786"
CLOSE_TIMEOUT = 2.0  # seconds given to a LocalCluster to close before its worker processes are killed


def check_address(address: str) -> None:
    """OptionError unless ``address`` is ``local:N`` (N 1-1024) or a scheduler address that
    this process can reach: ``SCHEME://HOST:PORT`` (Dask's own parsing) with a scheme of
    :data:`SCHEMES` that this Dask provides, a host and a port 1-65535."""
    from distributed.comm import registry
    from distributed.comm.addressing import parse_address, parse_host_port

    def refuse(what: str) -> NoReturn:
        raise OptionError("--cluster", f"{address!r}: {what}; expected {ADDRESSES}")

    if address.startswith("local:"):
        n = address[len("local:") :]
        if not n.isdigit() or not 1 <= int(n) <= 1024:
            refuse("local:N takes 1 to 1024 worker processes")
        return
    try:
        scheme, location = parse_address(address, strict=True)
    except (ValueError, TypeError):
        refuse("no scheme")
    if scheme not in SCHEMES:
        refuse(
            f"the scheme {scheme + '://'!r} cannot reach a scheduler in another process"
            if scheme in registry.backends
            else f"unknown scheme {scheme + '://'!r}"
        )
    if scheme not in registry.backends:
        refuse(f"this Dask has no {scheme}:// transport")
    try:
        host, port = parse_host_port(location)
    except ValueError as e:
        refuse(f"not HOST:PORT ({' '.join(str(e).split())})")
    if not host:
        refuse("no host")
    if not 1 <= port <= 65535:
        refuse(f"port {port} is not in 1-65535")


@contextlib.contextmanager
def connect(address: str) -> Iterator[Any]:
    """A ``distributed.Client`` of ``address`` (checked by :func:`check_address`): ``local:N``
    starts a LocalCluster of N worker processes (one thread each); else the scheduler at
    ``address`` (e.g. ``tcp://host:8786``), which must complete Dask's handshake within Dask's
    connect timeout (``distributed.comm.timeouts.connect``, e.g.
    ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=5s``): a peer that is silent, closes, or
    answers anything but Dask's protocol is one ClusterError line."""
    distributed = _distributed()
    check_address(address)
    cluster = None
    if address.startswith("local:"):
        # no dashboard; the scheduler's HTTP server on a free port (by default it takes 8787 and
        # warns when another cluster has it)
        cluster = distributed.LocalCluster(
            n_workers=int(address[len("local:") :]),
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            scheduler_kwargs={"dashboard": False},
            silence_logs=logging.ERROR,
        )
        client = distributed.Client(cluster)
    else:
        timeout = connect_timeout()
        handshake(address, timeout)
        # it has just answered: the client's connection, its first request and the scheduler's
        # welcome each within the timeout (Dask bounds the last two, not the connection's handshake)
        client = within(
            2 * timeout + GRACE,
            f"the Dask scheduler {address} did not finish connecting within {2 * timeout:g} s",
            lambda: _client(distributed, address, timeout),
        )
    try:
        yield client
    finally:
        if cluster is None:
            client.close()
        else:
            _close_local(client, cluster)


def _client(distributed: Any, address: str, timeout: float) -> Any:
    try:
        return distributed.Client(address, timeout=timeout)
    except Exception as e:  # it answered the handshake a moment ago: gone since, or not a scheduler
        raise ClusterError(f"the Dask scheduler {address} did not accept this client ({_said(e)})") from None


def _close_local(client: Any, cluster: Any) -> None:
    """Close a LocalCluster within about :data:`CLOSE_TIMEOUT` seconds: its worker processes
    (this process's children) are killed if they are still there by then."""
    import os
    import signal

    pids = [pid for nanny in cluster.workers.values() if isinstance(pid := getattr(nanny, "pid", None), int)]
    try:
        client.close(timeout=CLOSE_TIMEOUT)
        cluster.close(timeout=CLOSE_TIMEOUT)
    except (TimeoutError, OSError, RuntimeError):  # not closed in time: its processes are still there
        for pid in pids:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


GRACE = 0.5  # seconds allowed beyond Dask's connect timeout for a call that must end within it


def _said(e: BaseException) -> str:
    return f"{type(e).__name__}: {' '.join(str(e).split())[:200]}".rstrip(": ")


def handshake(address: str, timeout: float) -> None:
    """Connect to ``address`` and complete Dask's handshake (Dask's ``distributed.comm.connect``,
    with the client's security settings), all within ``timeout`` (+ :data:`GRACE`) seconds;
    ClusterError saying what the peer did otherwise. Dask bounds the TCP connect by the
    timeout but waits for the peer's handshake without one."""
    import asyncio

    from distributed.comm import CommClosedError
    from distributed.comm import connect as dask_connect
    from distributed.security import Security

    async def shake() -> None:
        comm = await dask_connect(address, timeout=timeout, **Security().get_connection_args("client"))
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(shake(), timeout + GRACE))
    except TimeoutError:
        raise ClusterError(
            f"{address} accepted the connection but did not complete Dask's handshake within {timeout:g} s (not a Dask scheduler, or it is stuck)"
        ) from None
    except OSError as e:
        chain = list(_chain(e))  # Dask wraps a refused connection in CommClosedError too
        if not any(isinstance(x, ConnectionRefusedError) for x in chain) and any(
            isinstance(x, (CommClosedError, ConnectionResetError)) for x in chain
        ):  # at once, or at the last retry
            raise ClusterError(f"{address} closed the connection during Dask's handshake (not a Dask scheduler?)") from None
        raise ClusterError(f"the Dask scheduler {address} does not answer within {timeout:g} s ({_said(e)})") from None
    except Exception as e:  # what it sent is not Dask's protocol: a frame too large to allocate, bytes that do not decode, ...
        raise ClusterError(f"{address} does not speak Dask's protocol ({_said(e)[:120]})") from None


def _chain(e: BaseException) -> Iterator[BaseException]:
    """``e`` and the exceptions it was raised from."""
    seen: Optional[BaseException] = e
    for _ in range(16):  # a chain is short; never follow a cycle
        if seen is None:
            return
        yield seen
        seen = seen.__cause__ or seen.__context__


def within(seconds: float, message: str, call: Callable[[], Any]) -> Any:
    """``call()``, or ClusterError(``message``) if it has not returned within ``seconds`` (a
    scheduler that stopped answering: Dask waits for some replies without a timeout). The call
    runs in a daemon thread, left behind if it hangs; Ctrl-C / SIGTERM still stop the wait."""
    import threading

    out: dict[str, Any] = {}

    def run() -> None:
        try:
            out["value"] = call()
        except BaseException as e:  # noqa: BLE001 - raised again in the caller's thread
            out["error"] = e

    t = threading.Thread(target=run, name="pgr-cluster-call", daemon=True)
    t.start()
    t.join(seconds)
    if t.is_alive():
        raise ClusterError(message)
    if "error" in out:
        raise out["error"]
    return out["value"]


def connect_timeout() -> float:
    """Dask's connect timeout (``distributed.comm.timeouts.connect``), seconds."""
    import dask
    from dask.utils import parse_timedelta

    return float(parse_timedelta(dask.config.get("distributed.comm.timeouts.connect")))


def check_workers(client: Any) -> int:
    """The number of workers, after checking that there is one and that every worker runs this
    client's pgr (package and core versions); ClusterError otherwise (also for a scheduler that
    stops answering: each step must end within the connect timeout)."""
    timeout = connect_timeout()
    try:
        within(timeout + GRACE, f"the Dask scheduler did not answer within {timeout:g} s", lambda: client.wait_for_workers(1, timeout=timeout))
    except (TimeoutError, OSError):
        raise ClusterError(f"no Dask worker joined the scheduler within {timeout:g} s") from None
    try:
        found = within(timeout + GRACE, f"the Dask workers did not answer within {timeout:g} s", lambda: client.run(versions))
    except ClusterError:
        raise
    except Exception as e:  # a worker without pgr: ModuleNotFoundError, pickling errors, ...
        raise ClusterError(f"a Dask worker cannot run pgr ({type(e).__name__}: {e}); install the same pgr wheel on every worker") from None
    mine = versions()
    for worker, theirs in sorted(found.items()):
        if tuple(theirs) != mine:
            raise ClusterError(
                f"Dask worker {worker} runs pgr {theirs[0]} (core {theirs[1]}), this client pgr {mine[0]} "
                f"(core {mine[1]}); install the same pgr wheel on every worker"
            )
    return len(found)


def _worker_info(client: Any) -> dict[str, Any]:
    def info() -> dict[str, Any]:
        try:
            return client.scheduler_info(n_workers=-1)["workers"]  # every worker (recent Dask lists 5 by default)
        except TypeError:  # Dask before n_workers: all of them
            return client.scheduler_info()["workers"]

    timeout = connect_timeout()
    return within(timeout + GRACE, f"the Dask scheduler did not answer within {timeout:g} s", info)


def workers(client: Any) -> int:
    return len(_worker_info(client))


def _threads(client: Any) -> int:
    return sum(w["nthreads"] for w in _worker_info(client).values())


# --- the plan, on the client --------------------------------------------------------------------


class _Slot:
    """A run of results rows in input order and the futures that make them (``remaining``: those
    not finished yet, counted down by :func:`_run`)."""

    futures: list
    remaining: int


class _Batch(_Slot):
    def __init__(self, client: Any, rb: pa.RecordBatch, first_row: int, settings: Any, label: str) -> None:
        self.futures = [client.submit(evaluate_unit, to_ipc(rb), first_row, settings, label, versions(), pure=False)]
        self.remaining = 1
        self.result: Optional[pa.RecordBatch] = None

    def combinations(self, future: Any) -> tuple[int, int]:
        """(combinations done, h1 combinations: not in the plan's total)."""
        n = self.batch().column("n_combinations").to_numpy()
        return int(n.sum()), int(n[np.asarray(self.batch().column("heuristic").to_pylist()) == "h1"].sum())

    def batch(self) -> pa.RecordBatch:
        if self.result is None:
            self.result = from_ipc(self.futures[0].result()).combine_chunks().to_batches()[0]
        return self.result


class _Ranges(_Slot):
    """Every heuristic of one large grasp, each set in ranges of :func:`range_size` (or of
    ``fixed``)."""

    def __init__(self, client: Any, one: pa.RecordBatch, grasp: dict[str, Any], index: int, counts: list[int], settings: Any, fixed: Optional[int]) -> None:
        # a task, not scattered data: the scheduler can make it again when its worker dies
        ipc = client.submit(identity, to_ipc(one), pure=False)
        self.batch_meta = [(index, one.column("grasp_id")[0].as_py(), grasp)]
        self.settings = settings
        self.counts = counts
        self.names = settings.core_heuristics()["heuristics"]
        self.parts: list[list] = []
        self.length: dict[str, int] = {}
        for position, n in enumerate(counts):
            size = fixed or range_size(n)
            bounds = [(a, min(a + size, n)) for a in range(0, n, size)] or [(0, 0)]
            fs = [client.submit(range_unit, ipc, position, a, b, settings, versions(), pure=False) for a, b in bounds]
            self.parts.append(fs)
            self.length.update({f.key: b - a for f, (a, b) in zip(fs, bounds)})
        self.futures = [f for fs in self.parts for f in fs]
        self.remaining = len(self.futures)

    def combinations(self, future: Any) -> tuple[int, int]:
        return self.length[future.key], 0

    def batch(self) -> pa.RecordBatch:
        from .engine import results_batch

        cols: dict[str, list] = {
            k: [] for k in ("pgr", "pcr", "best_states", "n_contacts", "n_combinations", "n_admissible", "n_failed", "n_undetermined", "seconds", "error")
        }
        nc = len(self.batch_meta[0][2]["points"])
        for fs, n in zip(self.parts, self.counts):
            parts = [f.result() for f in fs]
            seconds = max(p["ended"] for p in parts) - min(p["started"] for p in parts)
            errors = [p["error"] for p in parts if "error" in p]
            pcr = next((p["pcr"] for p in parts if "error" not in p), float("nan"))
            if errors:
                merged = {"pgr": float("nan"), "best_states": "", "n_admissible": 0, "n_failed": 0, "n_undetermined": 0}
            else:
                merged = _core.merge_ranges(parts, objective=self.settings.objective)
            for k, v in (
                *merged.items(),
                ("pcr", pcr),
                ("n_contacts", nc),
                ("n_combinations", n),
                ("seconds", seconds),
                ("error", errors[0] if errors else None),
            ):
                cols[k].append(v)
        k = len(self.names)
        # whole sets (settings.whole_pairs keeps budgets, profiles and max masses off this path)
        out = {
            "grasp_index": np.zeros(k, dtype=np.int64),
            "heuristic": self.names,
            "heuristic_index": np.arange(k),
            **cols,
            "exhaustive": np.ones(k, dtype=bool),
            "pattern_pgr": [None] * k,
            "max_mass_kg": np.full(k, np.nan),
        }
        return results_batch(self.batch_meta, out, self.settings)


class _Cells(_Slot):
    """Cells ``k..k + CELLS_PER_TASK`` of a grid (``kw``: the study, a future)."""

    def __init__(self, client: Any, kw: Any, centers: np.ndarray, k: int) -> None:
        self.futures = [client.submit(grid_unit, kw, centers[k : k + CELLS_PER_TASK], k, versions(), pure=False)]
        self.remaining = 1
        self.cells = len(centers[k : k + CELLS_PER_TASK])


def _counts(nc: int, settings: Any, split_above: int) -> list[int | None]:
    """The set size of each heuristic for nc contacts (the core's); h1's is known per grasp:
    None when it may exceed ``split_above`` (3^nc does), else 0 (it stays in an evaluate unit)."""
    core = settings.core_heuristics()
    out: list[int | None] = []
    for position, h in enumerate(core["heuristics"]):
        if h == "h1":
            out.append(None if _core.count_combinations("bf", nc) > split_above else 0)
        else:
            patterns = settings.patterns_at(position)
            out.append(
                _core.plan_combinations(
                    [nc], [h], settings.kg, settings.max_combinations, patterns=None if patterns is None else [patterns], **settings.core_budget
                )
            )
    return out


def _slots(client: Any, source: Any, settings: Any, label: str, fixed: Optional[int], added: list[int]) -> Iterator[_Slot]:
    """The units of an evaluation, in input order (submitted as they are made). ``added[0]``
    gathers the h1 combinations that the plan's total does not hold."""
    from .engine import core_error
    from .io import record_batches
    from .schema import row_to_grasp

    known: dict[int, list[int | None]] = {}
    split_above = fixed or MIN_RANGE
    first_row = 0
    for rb in record_batches(source, GRASPS_PER_TASK):
        contacts = pc.list_value_length(rb.column("points")).to_numpy(zero_copy_only=False)
        for nc in set(contacts.tolist()) - known.keys():
            known[nc] = _counts(nc, settings, split_above)
        large = [not settings.whole_pairs and any(c is None or c > split_above for c in known[nc]) for nc in contacts.tolist()]
        start = 0
        for i in [*[k for k, big in enumerate(large) if big], rb.num_rows]:
            if i > start:
                yield _Batch(client, rb.slice(start, i - start), first_row + start, settings, label)
            if i < rb.num_rows:
                one = rb.slice(i, 1)
                row = one.to_pylist()[0]
                grasp = row_to_grasp(row, **settings.bounds)
                counts = []
                for _h, c in zip(settings.core_heuristics()["heuristics"], known[int(contacts[i])]):
                    if c is None:  # h1: its set needs the grasp's PCR (the core sizes it, and checks the limit)
                        try:
                            c = _core.search_range(grasp, "h1", 0, 0, **search_options(settings, threads=1))["n_combinations"]
                        except _core.CombinationLimitError as e:
                            raise core_error(label, [(first_row + i, row["grasp_id"], grasp)], e, settings) from None
                        added[0] += c
                    counts.append(c)
                yield _Ranges(client, one, grasp, first_row + i, counts, settings, fixed)
            start = i + 1
        first_row += rb.num_rows


def _run(client: Any, slots: Iterator[_Slot], on_done: Callable[[_Slot, Any], None]) -> Iterator[_Slot]:
    """Submit the units of ``slots`` ahead of the results (a bounded window), call
    ``on_done(slot, future)`` as each unit finishes, and yield the slots in order once all their
    units are done. Whatever stops it (an error, Ctrl-C, the consumer) cancels the rest."""
    distributed = _distributed()
    window = max(MIN_IN_FLIGHT, 4 * _threads(client))
    pending: deque[_Slot] = deque()
    owner: dict[str, _Slot] = {}
    done = distributed.as_completed()
    in_flight = 0
    exhausted = False
    finished = False
    try:
        while True:
            while not exhausted and in_flight < window:
                slot = next(slots, None)
                if slot is None:
                    exhausted = True
                    break
                pending.append(slot)
                for f in slot.futures:
                    owner[f.key] = slot
                    done.add(f)
                in_flight += len(slot.futures)
            while pending and not pending[0].remaining:
                head = pending.popleft()
                for f in head.futures:
                    if f.status != "finished":
                        _raise_unit_error(f)  # a unit's error, in input order
                yield head
            if not in_flight:
                break
            f = next(done)
            in_flight -= 1
            slot = owner.pop(f.key)
            slot.remaining -= 1
            if f.status == "finished":
                on_done(slot, f)
        finished = True
    finally:
        if not finished:
            client.cancel([f for s in pending for f in s.futures])


def _raise_unit_error(future: Any) -> None:
    """The error of a unit: pgr's own (bad input, a core error) as a local run raises it, else
    one ClusterError line (a unit lost with its workers, a worker that cannot run it)."""
    distributed = _distributed()
    exc = future.exception()
    if isinstance(exc, distributed.KilledWorker):
        raise ClusterError(f"a unit of work was lost with the workers that ran it ({exc}); the cluster is unstable") from None
    if isinstance(exc, (PgrError, _core.InputError, _core.CombinationLimitError, _core.InternalError)):
        raise exc
    raise ClusterError(f"a unit of work failed on a Dask worker ({type(exc).__name__}: {exc})") from None


def iter_evaluate_on(
    client: Any, source: Any, settings: Any, progress: Optional[Progress] = None, batch_size: int = 256, range_size: Optional[int] = None
) -> Iterator[pa.RecordBatch]:
    """:func:`pgr_cli.api.iter_evaluate` on the Dask cluster of ``client``: the same rows in the
    same order, the same values (bit for bit), whatever the workers. ``range_size`` (a test
    and benchmark knob) fixes both the largest set searched in one unit and the size of the
    ranges of larger ones; by default :data:`MIN_RANGE` and :func:`range_size`."""
    from .engine import plan
    from .io import source_label

    label = source_label(source)
    total = sum(plan(source, settings, batch_size))  # every check of a local run, before any unit
    check_workers(client)
    added = [0]
    state = {"done": 0}

    def on_done(slot: _Slot, future: Any) -> None:
        n, h1 = slot.combinations(future)
        state["done"] += n
        added[0] += h1
        if progress is not None:
            progress(state["done"], total + added[0])

    for slot in _run(client, _slots(client, source, settings, label, range_size, added), on_done):
        yield slot.batch()


def grid_on(client: Any, kwargs: dict[str, Any], centers: np.ndarray, progress: Optional[Progress] = None) -> dict[str, Any]:
    """``_core.posegrid(centers=centers, **kwargs)`` on the cluster, :data:`CELLS_PER_TASK`
    cells per unit (each with its index in the grid): the columns of the whole grid. The
    caller has validated the study (``_core.posegrid`` of no cells)."""
    check_workers(client)
    kw = client.submit(identity, kwargs, pure=False)  # made again if its worker dies
    n = len(centers)
    state = {"done": 0}

    def on_done(slot: Any, future: Any) -> None:
        state["done"] += slot.cells
        if progress is not None:
            progress(state["done"], n)

    parts = [s.futures[0].result() for s in _run(client, (_Cells(client, kw, centers, k) for k in range(0, n, CELLS_PER_TASK)), on_done)]
    if not parts:
        return {}
    return {k: (np.concatenate([p[k] for p in parts]) if isinstance(parts[0][k], np.ndarray) else sum((list(p[k]) for p in parts), [])) for k in parts[0]}
