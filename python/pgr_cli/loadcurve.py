"""``pgr load-curve``: PGR of chosen grasps against the mass of their object, with the max mass
of each (``evaluate --max-mass``); the evaluations are :func:`pgr_cli.api.evaluate_settings`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pyarrow as pa

from .api import Settings, evaluate_settings
from .errors import InputError, OptionError
from .io import GraspSource, read_table, source_label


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
    evaluation of every chosen grasp, plus their max mass (``settings.max_mass``)."""
    label = source_label(source)
    ids = list(dict.fromkeys(grasp_ids))
    if not 1 <= len(ids) <= MAX_CURVES:
        raise OptionError("--grasp", f"give 1 to {MAX_CURVES} grasp ids, got {len(ids)}")
    if not 2 <= points <= MAX_POINTS:
        raise OptionError("--points", f"must be between 2 and {MAX_POINTS}, got {points}")
    if to is not None and not (0 < to <= 1e9):
        raise OptionError("--to", f"a mass in (0, 1e9] kg, got {to}")
    table = source if isinstance(source, pa.Table) else read_table(source)
    present = table["grasp_id"].to_pylist() if "grasp_id" in table.column_names else []
    rows = []
    for gid in ids:
        if gid not in present:
            raise InputError(label, f"no grasp with grasp_id {gid!r}", field="grasp_id")
        rows.append(present.index(gid))
    chosen = table.take(pa.array(rows))
    first = evaluate_settings(chosen, settings)
    max_mass = dict(zip(ids, first["max_mass_kg"].to_pylist()))
    top = to if to is not None else max(0.1, 1.25 * max(max_mass.values()))
    masses = np.linspace(0.0, top, points)
    plain = settings.replaced(max_mass=False)
    pgr = {gid: np.empty(points) for gid in ids}
    for k, m in enumerate(masses):
        out = evaluate_settings(chosen, plain.replaced(mass=float(m), wrench=None) if m > 0 else plain)
        for gid, v in zip(ids, out["pgr"].to_numpy()):
            pgr[gid][k] = v
    return LoadCurve(masses, pgr, max_mass)
