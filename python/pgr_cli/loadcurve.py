"""``pgr load-curve``: PGR of chosen grasps against the mass of their object, with the max mass
of each (``evaluate --max-mass``); the evaluations are :func:`pgr_cli.api.evaluate_settings`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from . import core
from .engine import at_rows, evaluate_batch
from .errors import InputError, OptionError
from .io import GraspBatch, GraspSource, read_grasps, read_table, source_label
from .settings import Settings


@dataclass
class LoadCurve:
    """PGR of chosen grasps against the mass of their object (``pgr load-curve``)."""

    masses: np.ndarray  # kg
    pgr: dict[str, np.ndarray]  # grasp_id -> PGR at each mass
    max_mass: dict[str, float]  # grasp_id -> max_mass_kg


MAX_CURVES, MAX_POINTS = 8, 1000


def load_curve(source: GraspSource, grasp_ids: Sequence[str], settings: Settings, to: float | None = None, points: int = 41) -> LoadCurve:
    """The PGR of the grasps ``grasp_ids`` (their first rows) of ``source`` at ``points`` masses
    from 0 to ``to`` (default 1.25 x the largest max mass, at least 0.1 kg), each a core
    evaluation of every chosen grasp, plus their max mass (``settings.max_mass``).

    Every row of ``source`` is checked first, as ``evaluate`` checks its input (the chosen
    grasps or not); errors name the row in ``source``."""
    label = source_label(source)
    ids = list(dict.fromkeys(grasp_ids))
    if not 1 <= len(ids) <= MAX_CURVES:
        raise OptionError("--grasp", f"give 1 to {MAX_CURVES} grasp ids, got {len(ids)}")
    if not 2 <= points <= MAX_POINTS:
        raise OptionError("--points", f"must be between 2 and {MAX_POINTS}, got {points}")
    if to is not None and not (0 < to <= 1e9):
        raise OptionError("--to", f"a mass in (0, 1e9] kg, got {to}")
    for _ in read_grasps(source, **settings.bounds):  # the whole file, as evaluate reads it
        pass
    table = source if isinstance(source, pa.Table) else read_table(source)
    present = table["grasp_id"].to_pylist()
    rows = []
    for gid in ids:
        if gid not in present:
            raise InputError(label, f"no grasp with grasp_id {gid!r}", field="grasp_id")
        rows.append(present.index(gid))
    chosen = table.take(pa.array(rows))
    _plan(label, _batch(label, chosen, rows, settings), settings)
    first = _evaluate(label, chosen, rows, settings)
    max_mass = dict(zip(ids, first.column("max_mass_kg").to_pylist()))
    top = to if to is not None else max(0.1, 1.25 * max(max_mass.values()))
    masses = np.linspace(0.0, top, points)
    plain = settings.replaced(max_mass=False)
    pgr = {gid: np.empty(points) for gid in ids}
    for k, m in enumerate(masses):
        out = _evaluate(label, chosen, rows, plain.replaced(mass=float(m), wrench=None) if m > 0 else plain)
        for gid, v in zip(ids, out.column("pgr").to_numpy()):
            pgr[gid][k] = v
    return LoadCurve(masses, pgr, max_mass)


def _batch(label: str, chosen: pa.Table, rows: list[int], settings: Settings) -> GraspBatch:
    """The grasps of ``chosen`` (rows ``rows`` of ``label``, already checked) under ``settings``,
    each with its row in ``label``."""
    try:
        batches = list(read_grasps(chosen, batch_size=len(rows), warn=False, check=False, **settings.bounds))
    except InputError as e:
        raise (e.located(label, rows[e.row], e.grasp_id) if e.row is not None else e) from None
    return [(rows[i], gid, grasp) for batch in batches for i, gid, grasp in batch]


def _plan(label: str, batch: GraspBatch, settings: Settings) -> None:
    """What ``evaluate`` refuses before any work, for the chosen grasps: too large enumerations,
    an h2 / h3 that needs more contacts than a grasp has, a learned heuristic that fits none."""
    contacts = [grasp["points"].shape[0] for _, _, grasp in batch]
    with core.errors_at(at_rows(label, batch, settings)):
        core.plan_combinations(contacts, settings.core_heuristics(), settings.kg, settings.max_combinations, **settings.core_budget)
    first: dict[int, tuple[int, str]] = {}
    for (row, gid, _), nc in zip(batch, contacts):
        first.setdefault(nc, (row, gid))
    for learned in settings.learned:
        learned.check_fit(first, label)


def _evaluate(label: str, chosen: pa.Table, rows: list[int], settings: Settings) -> pa.RecordBatch:
    """One core evaluation of the chosen grasps; errors located at their rows in ``label``."""
    return evaluate_batch(label, _batch(label, chosen, rows, settings), settings)
