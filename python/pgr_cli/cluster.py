"""``evaluate`` and ``posegrid`` on a Dask cluster (``--cluster ADDRESS``, ``client=``).

With :mod:`pgr_cli.cluster_client` (reaching the cluster), the one place that knows Dask
(``dask.distributed``, the optional extra ``pgr[cluster]``); both are imported only when a
cluster is asked for. The client validates everything first (the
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

from collections import deque
from collections.abc import Callable, Iterator
from typing import Any, Optional, TypeVar

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from . import core
from .cluster_client import check_workers, dask_distributed, total_threads
from .cluster_units import ClusterError, evaluate_unit, from_ipc, grid_unit, identity, range_unit, search_options, to_ipc, versions
from .errors import PgrError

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
        self.names = list(settings.heuristics)  # the rows' labels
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
            merged: core.MergedRanges
            if errors:
                merged = {"pgr": float("nan"), "best_states": "", "n_admissible": 0, "n_failed": 0, "n_undetermined": 0}
            else:
                merged = core.merge_ranges(parts, objective=self.settings.objective)
            for k, v in (
                *merged.items(),
                ("pcr", pcr),
                ("n_contacts", nc),
                ("n_combinations", n),
                ("seconds", seconds),
                ("error", errors[0] if errors else None),
            ):
                cols[k].append(v)
        n_rows = len(self.names)
        # whole sets (settings.whole_pairs keeps budgets, profiles and max masses off this path)
        out = {
            "grasp_index": np.zeros(n_rows, dtype=np.int64),
            "heuristic": self.names,
            "heuristic_index": np.arange(n_rows),
            **cols,
            "exhaustive": np.ones(n_rows, dtype=bool),
            "pattern_pgr": [None] * n_rows,
            "max_mass_kg": np.full(n_rows, np.nan),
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
    out: list[int | None] = []
    for h in settings.core_heuristics():
        if h == "h1":
            out.append(None if core.count_combinations("bf", nc) > split_above else 0)
        else:
            out.append(core.plan_combinations([nc], [h], settings.kg, settings.max_combinations, **settings.core_budget))
    return out


def _slots(client: Any, source: Any, settings: Any, label: str, fixed: Optional[int], added: list[int]) -> Iterator[_Batch | _Ranges]:
    """The units of an evaluation, in input order (submitted as they are made). ``added[0]``
    gathers the h1 combinations that the plan's total does not hold."""
    from .engine import at_rows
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
                for c in known[int(contacts[i])]:
                    if c is None:  # h1: its set needs the grasp's PCR (the core sizes it, and checks the limit)
                        with core.errors_at(at_rows(label, [(first_row + i, row["grasp_id"], grasp)], settings)):
                            c = core.search_range(grasp, "h1", 0, 0, **search_options(settings, threads=1))["n_combinations"]
                        added[0] += c
                    counts.append(c)
                yield _Ranges(client, one, grasp, first_row + i, counts, settings, fixed)
            start = i + 1
        first_row += rb.num_rows


_S = TypeVar("_S", bound=_Slot)


def _run(client: Any, slots: Iterator[_S], on_done: Callable[[_S, Any], None]) -> Iterator[_S]:
    """Submit the units of ``slots`` ahead of the results (a bounded window), call
    ``on_done(slot, future)`` as each unit finishes, and yield the slots in order once all their
    units are done. Whatever stops it (an error, Ctrl-C, the consumer) cancels the rest."""
    distributed = dask_distributed()
    window = max(MIN_IN_FLIGHT, 4 * total_threads(client))
    pending: deque[_S] = deque()
    owner: dict[str, _S] = {}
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
    distributed = dask_distributed()
    exc = future.exception()
    if isinstance(exc, distributed.KilledWorker):
        raise ClusterError(f"a unit of work was lost with the workers that ran it ({exc}); the cluster is unstable") from None
    if isinstance(exc, (PgrError, core.CoreInputError, core.CombinationLimitError, core.InternalError)):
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

    def on_done(slot: _Batch | _Ranges, future: Any) -> None:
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

    def on_done(slot: _Cells, future: Any) -> None:
        state["done"] += slot.cells
        if progress is not None:
            progress(state["done"], n)

    parts = [s.futures[0].result() for s in _run(client, (_Cells(client, kw, centers, k) for k in range(0, n, CELLS_PER_TASK)), on_done)]
    if not parts:
        return {}
    return {k: (np.concatenate([p[k] for p in parts]) if isinstance(parts[0][k], np.ndarray) else sum((list(p[k]) for p in parts), [])) for k in parts[0]}
