"""Python API: ``pgr_cli.evaluate(table_or_path, ...) -> pyarrow.Table``.

Python only parses, validates what it reads, and wraps: rows become GraspDicts, each batch of
grasps goes to ``_core.evaluate`` once (the core builds each grasp's model only while it scores
it, so a call's memory is its grasps plus one model), and its columns come back as a RESULTS
record batch. The facade over :mod:`pgr_cli.settings` (the options), :mod:`pgr_cli.engine`
(the local executor) and :mod:`pgr_cli.cluster` (the Dask executor).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import pyarrow as pa

from .engine import Progress, iter_local
from .io import GraspSource
from .schema import RESULTS_SCHEMA
from .settings import Settings, check_bounds, compat_flag

__all__ = ["Progress", "Settings", "check_bounds", "compat_flag", "evaluate", "evaluate_settings", "iter_evaluate"]


def iter_evaluate(
    table_or_path: GraspSource,
    settings: Settings,
    progress: Progress | None = None,
    batch_size: int = 256,
    client: Any = None,
) -> Iterator[pa.RecordBatch]:
    """Like :func:`evaluate`, yielding one RESULTS record batch per core call (a batch of
    ``batch_size`` grasps); with a Dask ``client``, per unit of work of the cluster
    (:func:`pgr_cli.cluster.iter_evaluate_on`), in the same order.

    The whole input is validated (and the enumeration sizes checked) before the first batch is
    evaluated, so bad input fails fast whatever its position in the file.
    """
    if client is not None:
        from .cluster import iter_evaluate_on

        yield from iter_evaluate_on(client, table_or_path, settings, progress, batch_size)
        return
    yield from iter_local(table_or_path, settings, progress, batch_size)


def evaluate(
    table_or_path: GraspSource,
    heuristic: str | Sequence[str] = Settings.heuristics,
    objective: str = Settings.objective,
    compat: bool | str = Settings.compat,
    kg: int = Settings.kg,
    solver: str = Settings.solver,
    mu: float | None = None,
    fmin: float | None = None,
    fmax: float | None = None,
    threads: int = Settings.threads,
    max_combinations: int = Settings.max_combinations,
    progress: Progress | None = None,
    wrench: Sequence[float] | None = None,
    mass: float | None = None,
    gravity: Sequence[float] = Settings.gravity,
    budget: int | float | None = None,
    local_search: int | float | None = None,
    pattern_profile: bool = Settings.pattern_profile,
    max_mass: bool = Settings.max_mass,
    max_mass_cap: float = Settings.max_mass_cap,
    client: Any = None,
) -> pa.Table:
    """PGR of every grasp of a grasp file (path) or in-memory grasp table, per heuristic.

    Returns a table with the RESULTS schema, one row per (grasp, heuristic), grasp-major.
    ``heuristic``: one name or several of bf, h1, h2, h3, h4, or a heuristic file of
    ``pgr learn`` (its rows say ``learned:NAME@HASH``). ``compat=True`` (or
    ``"syngrasp"``) reproduces the reference's state-2 quirk. ``mu``/``fmin``/``fmax``
    override the file's values when given (defaults 0.8 / 1 / 30). ``budget``: enumerate at
    most N (int) combinations or the fraction F (float) of BF's 3^nc of each set, in the set's
    order (column ``exhaustive``). ``local_search``: after each set but BF's, a tabu search
    from the set's best of at most N (int) or the fraction F (float) of BF's 3^nc more
    combinations (counted in ``n_combinations``). ``pattern_profile``: bf rows carry ``pattern_pgr`` (the
    input of ``pgr learn``'s cross-validation). ``max_mass``: every row carries
    ``max_mass_kg``, the largest mass (along ``gravity``, to 1 g, at most ``max_mass_cap``)
    the set holds. ``threads=0`` uses every
    core. ``progress(done, total)`` counts combinations over the whole run (the total grows
    when h1 sets become known). ``client``: a ``distributed.Client``: the work runs on its Dask
    cluster (``pgr_cli.cluster``; the same results). Raises InputError for bad data,
    OptionError for bad options.
    """
    settings = Settings(
        heuristics=heuristic,
        objective=objective,
        compat=compat,
        kg=kg,
        solver=solver,
        mu=mu,
        fmin=fmin,
        fmax=fmax,
        threads=threads,
        max_combinations=max_combinations,
        wrench=wrench,
        mass=mass,
        gravity=gravity,
        budget=budget,
        local_search=local_search,
        pattern_profile=pattern_profile,
        max_mass=max_mass,
        max_mass_cap=max_mass_cap,
    )
    return pa.Table.from_batches(list(iter_evaluate(table_or_path, settings, progress, client=client)), schema=RESULTS_SCHEMA)


def evaluate_settings(source: GraspSource, settings: Settings) -> pa.Table:
    """:func:`evaluate` with ready settings."""
    return pa.Table.from_batches(list(iter_evaluate(source, settings)), schema=RESULTS_SCHEMA)
