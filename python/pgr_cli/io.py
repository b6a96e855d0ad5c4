"""Streaming reads of grasp files and atomic writes of outputs."""

from __future__ import annotations

import contextlib
import logging
import os
import tempfile
from collections.abc import Iterator
from typing import Any, Union

import pyarrow as pa
import pyarrow.parquet as pq

from . import _core
from .errors import InputError
from .schema import GRASP_COLUMNS, check_grasp_schema, row_to_grasp

log = logging.getLogger("pgr")

GraspSource = Union[str, os.PathLike, pa.Table]
GraspBatch = list[tuple[int, str, dict[str, Any]]]  # (row index in the file, grasp_id, GraspDict)

TABLE_LABEL = "<table>"


def source_label(source: GraspSource) -> str:
    return TABLE_LABEL if isinstance(source, pa.Table) else os.fspath(source)


def open_parquet(path: str | os.PathLike[str]) -> pq.ParquetFile:
    """Open a Parquet file; InputError naming the file when it is missing or not Parquet."""
    label = os.fspath(path)
    if not os.path.exists(label):
        raise InputError(label, "no such file")
    if os.path.isdir(label):
        raise InputError(label, "is a directory, not a Parquet file")
    try:
        return pq.ParquetFile(label)
    except (pa.ArrowException, OSError) as e:
        raise InputError(label, f"not a Parquet file ({e})") from None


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


def _record_batches(source: GraspSource, batch_size: int) -> Iterator[pa.RecordBatch]:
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
    row: dict[str, Any], mu: float | None = None, fmin: float | None = None, fmax: float | None = None
) -> tuple[dict[str, Any], list[str]]:
    """:func:`row_to_grasp` then ``_core.check_grasp``: (GraspDict, warnings).

    Raises InputError naming the field (the caller adds the location)."""
    grasp = row_to_grasp(row, mu, fmin, fmax)
    try:
        return grasp, _core.check_grasp(grasp)
    except _core.GraspInputError as e:
        raise InputError(None, e.message, field=e.field) from None


def read_grasps(
    source: GraspSource,
    mu: float | None = None,
    fmin: float | None = None,
    fmax: float | None = None,
    batch_size: int = 256,
    warn: bool = True,
) -> Iterator[GraspBatch]:
    """Stream a grasp file (or an in-memory table) as validated GraspDict batches.

    Every row goes through :func:`row_to_grasp` and ``_core.check_grasp``; any problem raises
    InputError with the file, the 0-based row, the grasp id and the field. With ``warn``, the
    checker's warnings (e.g. renormalised normals) and duplicate grasp ids are logged on the
    ``pgr`` logger, once per row.
    """
    label = source_label(source)
    first_row: dict[str, int] = {}
    start = 0
    for rb in _record_batches(source, batch_size):
        batch: GraspBatch = []
        for k, row in enumerate(rb.to_pylist()):
            i, gid = start + k, row["grasp_id"]
            try:
                if gid is None:
                    raise InputError(None, "required value is null", field="grasp_id")
                grasp, warnings = checked_grasp(row, mu, fmin, fmax)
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


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    On any exception (KeyboardInterrupt included) the temporary file is removed and a previous
    ``path`` is left untouched.
    """
    target = os.path.abspath(os.fspath(path))
    folder = os.path.dirname(target)
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(target) + ".tmp", dir=folder)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_parquet_writer(path: str | os.PathLike[str], schema: pa.Schema) -> Iterator[pq.ParquetWriter]:
    """A ParquetWriter whose file appears at ``path`` only if the block succeeds."""
    with atomic_output(path) as tmp:
        writer = pq.ParquetWriter(tmp, schema)
        try:
            yield writer
        finally:
            writer.close()


def atomic_write_table(table: pa.Table, path: str | os.PathLike[str]) -> None:
    with atomic_parquet_writer(path, table.schema) as writer:
        writer.write_table(table)
