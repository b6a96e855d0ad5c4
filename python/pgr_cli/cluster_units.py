"""The units of :mod:`pgr_cli.cluster`'s work, as the Dask workers run them: one
``_core.evaluate`` call on a record batch of grasps, one ``_core.search_range`` index range of
one grasp's set, a run of pose-grid cells; and what they carry (Arrow record batches as IPC
bytes, the client's pgr version that every unit checks first). Every unit passes the core a
progress callback (:func:`stop_check`) that stops it within a fraction of a second once its
task is no longer wanted: the client cancelled it, stopped or went away, or the worker closes.

This side needs no Dask: a worker imports it to run a unit, and the client imports it to
submit them.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Optional

import numpy as np
import pyarrow as pa

from . import core
from .errors import PgrError


class ClusterError(PgrError):
    """The cluster cannot run the job: no answer, no workers, another pgr on a worker, a unit
    lost with its workers (one line, exit code 2)."""

    code = "cluster"


class UnitCancelled(Exception):
    """Raised by :func:`stop_check` to stop the core's work on a unit nobody wants any more.
    The scheduler has already let the task go, so this is never anyone's result."""


def stop_check() -> Optional[Callable[[int, int], None]]:
    """The core's ``progress`` callback of the unit running in this thread of a Dask worker: it
    raises :class:`UnitCancelled` when the worker no longer runs the unit's task (the scheduler
    released it: cancelled by the client, the client stopped or disconnected) or the worker is
    closing. The core calls it about every 0.1 s from this thread; the check reads the worker's
    own task table (no message to the scheduler). None outside a Dask worker's task."""
    try:
        from distributed import get_worker

        worker = get_worker()
        key = worker.get_current_task()
        tasks = worker.state.tasks
    except (ImportError, ValueError, AttributeError):  # not on a worker, or a Dask without these
        return None

    def check(done: int, total: int) -> None:
        ts = tasks.get(key)
        if ts is None or ts.state not in _RUNNING or getattr(worker.status, "name", "") in _CLOSING:
            raise UnitCancelled(f"task {key!r} was released")

    return check


_RUNNING = frozenset({"executing", "long-running"})  # a worker's states of a task it runs
_CLOSING = frozenset({"closing", "closed", "failed"})  # a worker's states (Status) that end its tasks


def versions() -> tuple[str, str]:
    """(pgr version, core version) of this process: what every worker must have too."""
    from . import __version__

    return __version__, core.version()


def same_pgr(expected: tuple[str, str]) -> None:
    """The first step of every unit: a worker that joined after the check of the run's start
    (:func:`check_workers`) and runs another pgr refuses the unit."""
    mine = versions()
    if tuple(expected) != mine:
        import socket

        raise ClusterError(
            f"a Dask worker on {socket.gethostname()} runs pgr {mine[0]} (core {mine[1]}), the client pgr "
            f"{expected[0]} (core {expected[1]}); install the same pgr wheel on every worker"
        )


# --- Arrow record batches on the wire -----------------------------------------------------------


def to_ipc(rb: pa.RecordBatch) -> bytes:
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, rb.schema) as w:
        w.write_batch(rb)
    return sink.getvalue().to_pybytes()


def from_ipc(data: bytes) -> pa.Table:
    return pa.ipc.open_stream(data).read_all()


# --- the units, on the workers ------------------------------------------------------------------


def task_threads(settings: Any) -> int:
    """Core threads per unit: ``--threads``, else 1 (a worker runs one unit per Dask thread)."""
    return settings.threads or 1


def _grasps(ipc: bytes, first_row: int, settings: Any) -> list:
    from .io import read_grasps

    table = from_ipc(ipc)
    return [
        (first_row + i, gid, g)
        for batch in read_grasps(table, batch_size=max(table.num_rows, 1), warn=False, check=False, **settings.bounds)
        for i, gid, g in batch
    ]


def evaluate_unit(ipc: bytes, first_row: int, settings: Any, label: str, expected: tuple[str, str]) -> bytes:
    """The RESULTS rows of a record batch of grasps (Arrow IPC in and out)."""
    from .engine import evaluate_batch

    same_pgr(expected)
    return to_ipc(evaluate_batch(label, _grasps(ipc, first_row, settings), settings, stop_check(), threads=task_threads(settings)))


def range_unit(ipc: bytes, position: int, start: int, stop: int, settings: Any, expected: tuple[str, str]) -> dict[str, Any]:
    """``_core.search_range`` of one grasp (a one-row record batch) for the heuristic at
    ``position``; a panic in the core is the pair's ``error``, as in a local run."""
    same_pgr(expected)
    started = time.time()
    grasp = _grasps(ipc, 0, settings)[0][2]
    try:
        r = dict(core.search_range(grasp, settings.core_heuristic(position), start, stop, progress=stop_check(), **search_options(settings)))
    except core.InternalError as e:
        r = {"error": f"internal error: {e}"}
    r["started"], r["ended"] = started, time.time()
    return r


def search_options(settings: Any, threads: Optional[int] = None) -> dict[str, Any]:
    """The options of ``_core.search_range``."""
    return {
        "objective": settings.objective,
        "compat": settings.compat,
        "kg": settings.kg,
        "solver": settings.solver,
        "threads": task_threads(settings) if threads is None else threads,
        "max_combinations": settings.max_combinations,
    }


def identity(x: Any) -> Any:
    """A unit that returns its argument: data put on the cluster once, for several units."""
    return x


def grid_unit(kwargs: dict[str, Any], centers: np.ndarray, first_cell: int, expected: tuple[str, str]) -> dict[str, Any]:
    same_pgr(expected)
    return dict(core.posegrid(centers=centers, first_cell=first_cell, progress=stop_check(), **kwargs))
