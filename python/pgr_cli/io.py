"""Streaming reads of grasp files and atomic writes of outputs."""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator, Sequence
from typing import Any, Union

import pyarrow as pa
import pyarrow.parquet as pq

from . import core
from .errors import EvaluationFailed, InputError, OutputError, raise_lost_stop
from .paths import check_input, make_folders, remove_folders, temp_name
from .schema import GRASP_COLUMNS, check_grasp_schema, row_to_grasp

log = logging.getLogger("pgr")

GraspSource = Union[str, os.PathLike, pa.Table]
GraspBatch = list[tuple[int, str, dict[str, Any]]]  # (row index in the file, grasp_id, GraspDict)

TABLE_LABEL = "<table>"


def source_label(source: GraspSource) -> str:
    return TABLE_LABEL if isinstance(source, pa.Table) else os.fspath(source)


def open_parquet(path: str | os.PathLike[str]) -> pq.ParquetFile:
    """Open a Parquet file; InputError naming the file when it is missing, not a regular file,
    not Parquet, or has two columns of the same name."""
    label = os.fspath(path)
    check_input(label)
    try:
        pf = pq.ParquetFile(label)
    except (pa.ArrowException, OSError) as e:
        raise InputError(label, f"not a Parquet file ({e})") from None
    seen: set[str] = set()
    for name in pf.schema_arrow.names:
        if name in seen:
            raise InputError(label, "the file has two columns of this name", field=name)
        seen.add(name)
    return pf


def read_table(path: str | os.PathLike[str]) -> pa.Table:
    """Read a whole (small) Parquet file, e.g. a results file."""
    pf = open_parquet(path)
    try:
        return pf.read()
    except (pa.ArrowException, OSError) as e:
        raise InputError(os.fspath(path), f"cannot read ({e})") from None


def count_rows(source: GraspSource) -> int:
    if isinstance(source, pa.Table):
        return source.num_rows
    return open_parquet(source).metadata.num_rows


def record_batches(source: GraspSource, batch_size: int) -> Iterator[pa.RecordBatch]:
    """The known grasp columns, in batches, after the schema check."""
    label = source_label(source)
    if isinstance(source, pa.Table):
        check_grasp_schema(source.schema, label)
        columns = [c.name for c in GRASP_COLUMNS if c.name in source.schema.names]
        yield from source.select(columns).to_batches(max_chunksize=batch_size)
        return
    pf = open_parquet(source)
    check_grasp_schema(pf.schema_arrow, label)
    columns = [c.name for c in GRASP_COLUMNS if c.name in pf.schema_arrow.names]
    try:
        yield from pf.iter_batches(batch_size=batch_size, columns=columns)
    except (pa.ArrowException, OSError) as e:
        raise InputError(label, f"cannot read ({e})") from None


def checked_grasp(
    row: dict[str, Any],
    mu: float | None = None,
    fmin: float | None = None,
    fmax: float | None = None,
    wrench: Sequence[float] | None = None,
) -> tuple[dict[str, Any], list[str]]:
    """:func:`row_to_grasp` then ``core.check_grasp``: (GraspDict, warnings).

    Raises InputError naming the field (the caller adds the location)."""
    grasp = row_to_grasp(row, mu, fmin, fmax, wrench)
    with core.errors_at(core.Field()):
        return grasp, core.check_grasp(grasp)


def read_grasps(
    source: GraspSource,
    mu: float | None = None,
    fmin: float | None = None,
    fmax: float | None = None,
    batch_size: int = 256,
    warn: bool = True,
    check: bool = True,
    wrench: Sequence[float] | None = None,
) -> Iterator[GraspBatch]:
    """Stream a grasp file (or an in-memory table) as validated GraspDict batches.

    Every row goes through :func:`row_to_grasp` and ``_core.check_grasp``; any problem raises
    InputError with the file, the 0-based row, the grasp id and the field. With ``warn``, the
    checker's warnings (e.g. renormalised normals) and duplicate grasp ids are logged on the
    ``pgr`` logger, once per row. ``check=False`` skips ``_core.check_grasp`` for a source
    already read once with it (a second pass; the core validates again what it evaluates).
    """
    label = source_label(source)
    first_row: dict[str, int] = {}
    start = 0
    for rb in record_batches(source, batch_size):
        batch: GraspBatch = []
        for k, row in enumerate(rb.to_pylist()):
            i, gid = start + k, row["grasp_id"]
            try:
                if gid is None:
                    raise InputError(None, "required value is null", field="grasp_id")
                grasp, warnings = checked_grasp(row, mu, fmin, fmax, wrench) if check else (row_to_grasp(row, mu, fmin, fmax, wrench), [])
            except InputError as e:
                raise e.located(label, row=i, grasp_id=gid) from None
            if warn:
                for w in warnings:
                    log.warning("%s", InputError(label, w, row=i, grasp_id=gid))
                if gid in first_row:
                    msg = f"duplicate grasp_id, first at row {first_row[gid]}; both are kept"
                    log.warning("%s", InputError(label, msg, row=i, grasp_id=gid))
            first_row.setdefault(gid, i)
            batch.append((i, gid, grasp))
        start += rb.num_rows
        if batch:
            yield batch


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _new_temp(target: str) -> str:
    """Create the (empty) temporary file of ``target``, beside it."""
    folder, name = os.path.split(target)
    while True:
        tmp = os.path.join(folder, temp_name(name))
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
            return tmp
        except FileExistsError:
            continue


@contextlib.contextmanager
def _as_output_error(label: str, doing: str) -> Iterator[None]:
    try:
        yield
    except OSError as e:
        raise OutputError(label, f"cannot {doing} ({e.strerror or e})") from None


class _Group:
    """The outputs of one run, written to temporaries and moved into place together."""

    def __init__(self) -> None:
        self.done: list[tuple[str, str, str, list[str]]] = []  # (temporary, target, label, folders created)

    def discard(self) -> None:
        for tmp, _, _, created in reversed(self.done):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            remove_folders(created)
        self.done = []

    def commit(self) -> None:
        try:
            raise_lost_stop()
            while self.done:
                tmp, target, label, _ = self.done[0]
                with _as_output_error(label, "write"):  # e.g. a directory made at that name since the check
                    os.replace(tmp, target)
                self.done.pop(0)
        finally:
            self.discard()


_GROUP: list[_Group] = []  # the run's group, when outputs_together is active


@contextlib.contextmanager
def outputs_together() -> Iterator[None]:
    """Every output that :func:`atomic_output` writes inside the block stays a temporary beside
    its target until the block ends: then all are moved into place, or, on any exception
    (a late failure, KeyboardInterrupt, a signal), none is and every previous output is left as
    it was. A run that finished with failed pairs (EvaluationFailed, exit 1) keeps its outputs:
    they record the failures. Nested blocks belong to the outermost."""
    if _GROUP:
        yield
        return
    group = _Group()
    _GROUP.append(group)
    try:
        yield
    except EvaluationFailed:
        group.commit()
        raise
    except BaseException:
        group.discard()
        raise
    else:
        group.commit()
    finally:
        _GROUP.clear()


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically (inside
    :func:`outputs_together`: when the whole run has succeeded).

    Missing folders are created here, when the output is written. On any exception
    (KeyboardInterrupt and signals included) the temporary file and the folders this call
    created are removed, and a previous ``path`` is left untouched. The path should have passed
    ``paths.check_output`` before any work; an OSError here still becomes one OutputError line.
    """
    label = os.fspath(path)
    target = os.path.abspath(label)
    with _as_output_error(label, "create its folder"):
        created = make_folders(os.path.dirname(target))
    deferred = False
    try:
        with _as_output_error(label, "write"):
            tmp = _new_temp(target)
        try:
            yield tmp
            raise_lost_stop()  # a stop CPython dropped must not let the output replace its file
            with _as_output_error(label, "write"):  # e.g. a directory made at that name since the check
                os.chmod(tmp, 0o666 & ~_umask())
                if _GROUP:
                    _GROUP[0].done.append((tmp, target, label, created))
                    deferred = True
                else:
                    os.replace(tmp, target)
        finally:
            if not deferred:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp)
    except BaseException:
        remove_folders(created)
        raise


@contextlib.contextmanager
def atomic_parquet_writer(path: str | os.PathLike[str], schema: pa.Schema) -> Iterator[pq.ParquetWriter]:
    """A ParquetWriter whose file appears at ``path`` only if the block succeeds."""
    with atomic_output(path) as tmp:
        # the writes happen in the caller's block: an OSError there (a full disk, a quota) is
        # this output's, one line
        with _as_output_error(os.fspath(path), "write"):
            writer = pq.ParquetWriter(tmp, schema)
            try:
                yield writer
            finally:
                writer.close()


def atomic_write_table(table: pa.Table, path: str | os.PathLike[str]) -> None:
    with atomic_parquet_writer(path, table.schema) as writer:
        writer.write_table(table)
