"""The local executor of an evaluation: the first pass that validates a grasp source and
sizes its enumerations (:func:`plan`), one core call on a record batch of grasps
(:func:`evaluate_batch`) and its columns as a RESULTS record batch (:func:`results_batch`);
the core's errors are located at their row or option (:func:`at_rows`). The Dask executor
(:mod:`pgr_cli.cluster`) runs the same units on its workers.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Any

import numpy as np
import pyarrow as pa

from . import core
from .io import GraspBatch, GraspSource, read_grasps, source_label
from .schema import RESULTS_SCHEMA
from .settings import Settings

Progress = Callable[[int, int], None]


def at_rows(label: str, batch: GraspBatch, settings: Settings) -> core.GraspRows:
    """Where the grasps of a core call on ``batch`` came from: rows of ``label``."""
    return core.GraspRows(label, batch, settings.label)


def plan(source: GraspSource, settings: Settings, batch_size: int) -> list[int]:
    """First pass: validate every row and let the core refuse too large enumerations (or an h2 /
    h3 that needs more contacts than a grasp has) before any work. Returns, per batch, the
    combinations known in advance (h1 sets depend on the grasp, known when evaluated)."""
    label = source_label(source)
    totals = []
    first: dict[int, tuple[int, str]] = {}  # contact count -> (row, grasp id) of its first grasp
    for batch in read_grasps(source, batch_size=batch_size, **settings.bounds):
        contacts = [grasp["points"].shape[0] for _, _, grasp in batch]
        for (row, gid, _), nc in zip(batch, contacts):
            first.setdefault(nc, (row, gid))
        with core.errors_at(at_rows(label, batch, settings)):
            totals.append(core.plan_combinations(contacts, settings.core_heuristics(), settings.kg, settings.max_combinations, **settings.core_budget))
    for learned in settings.learned:
        learned.check_fit(first, label)
    return totals


def results_batch(batch: GraspBatch, out: Mapping[str, Any], settings: Settings) -> pa.RecordBatch:
    """The RESULTS record batch of the columns ``out`` of ``batch``: the core's evaluate
    (``core.EvaluateColumns``), or the same columns as lists, merged from a split search."""
    index = np.asarray(out["grasp_index"], dtype=np.int64)
    n = len(index)
    cols: dict[str, Any] = {
        "grasp_id": pa.array([gid for _, gid, _ in batch], pa.string()).take(pa.array(index)),
        "heuristic": out["heuristic"],  # the heuristics' labels (a learned one's ``learned:NAME@HASH``)
        **{k: out[k] for k in ("pgr", "pcr", "best_states", "n_contacts")},
        **{k: out[k] for k in ("n_combinations", "n_admissible", "seconds", "n_failed", "n_undetermined", "exhaustive", "error")},
        "pattern_pgr": pa.array(out["pattern_pgr"], pa.list_(pa.float64())),
        "max_mass_kg": pa.array(out["max_mass_kg"], pa.float64(), mask=np.isnan(out["max_mass_kg"]) if not settings.max_mass else None),
    }
    for key in ("mu", "fmin", "fmax"):
        cols[key] = np.array([g[key] for _, _, g in batch], dtype=np.float64)[index]
    for key in ("objective", "compat", "solver", "kg"):
        cols[key] = [getattr(settings, key)] * n
    return pa.RecordBatch.from_pydict({f.name: cols[f.name] for f in RESULTS_SCHEMA}, schema=RESULTS_SCHEMA)


def evaluate_batch(label: str, batch: GraspBatch, settings: Settings, report: Progress | None = None, threads: int | None = None) -> pa.RecordBatch:
    """One core call on ``batch`` (``threads`` replaces the settings' count): its RESULTS
    record batch; a core error becomes the InputError / OptionError at its row."""
    with core.errors_at(at_rows(label, batch, settings)):
        out = core.evaluate(
            [g for _, _, g in batch],
            settings.core_heuristics(),
            objective=settings.objective,
            compat=settings.compat,
            kg=settings.kg,
            solver=settings.solver,
            threads=settings.threads if threads is None else threads,
            max_combinations=settings.max_combinations,
            progress=report,
            profile=settings.pattern_profile,
            max_mass=settings.core_max_mass,
            **settings.core_budget,
        )
    return results_batch(batch, out, settings)


def iter_local(table_or_path: GraspSource, settings: Settings, progress: Progress | None = None, batch_size: int = 256) -> Iterator[pa.RecordBatch]:
    """The RESULTS record batches of the grasps, one core call per batch of ``batch_size``, in
    this process; the whole input is validated first (:func:`plan`)."""
    label = source_label(table_or_path)
    ahead = plan(table_or_path, settings, batch_size)
    remaining = sum(ahead)  # known combinations not yet started
    finished = 0  # combinations of the calls already evaluated
    # rows were validated by the first pass: the core converts each one once more, here
    batches = read_grasps(table_or_path, batch_size=batch_size, warn=False, check=False, **settings.bounds)
    for b, batch in enumerate(batches):
        remaining -= ahead[b]
        seen = [0]

        def report(done: int, total: int) -> None:
            seen[0] = total
            assert progress is not None  # report is given to the core only with a progress
            progress(finished + done, finished + total + remaining)

        rb = evaluate_batch(label, batch, settings, report if progress is not None else None)
        finished += max(seen[0], int(np.sum(rb.column("n_combinations").to_numpy())))
        if progress is not None:
            progress(finished, finished + remaining)
        yield rb
