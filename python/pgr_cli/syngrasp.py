"""``pgr import-syngrasp``: SynGrasp ``.mat`` grasps (SPEC §10) to a grasp Parquet file.

The Jacobian is recomputed from the fingers' DH data by the rule of SPEC §2
(``_core.hand_jacobian``); the ``hand.J`` stored in the file is never used.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np
import pyarrow as pa

from . import _core
from .errors import InputError
from .io import atomic_parquet_writer, checked_grasp
from .paths import check_input, check_output
from .schema import GRASP_SCHEMA

log = logging.getLogger("pgr")
_BATCH = 256


def find_mat_files(paths: Iterable[str | os.PathLike[str]]) -> list[str]:
    """The ``.mat`` files of ``paths``, folders expanded (their files sorted by name)."""
    files: list[str] = []
    for p in map(os.fspath, paths):
        if os.path.isdir(p):
            names = sorted(n for n in os.listdir(p) if n.lower().endswith(".mat"))
            if not names:
                raise InputError(p, "folder holds no .mat files")
            files += [os.path.join(p, n) for n in names]
        elif os.path.exists(p):
            files.append(p)
        else:
            raise InputError(p, "no such file or folder")
    for f in files:
        check_input(f)
    return files


def _load(path: str) -> dict[str, Any]:
    import scipy.io

    try:
        return scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
    except NotImplementedError:
        raise InputError(path, "MATLAB v7.3 (HDF5) files are not supported; re-save it with save(..., '-v7')") from None
    except Exception as e:  # scipy raises ValueError, TypeError, OSError... on non-MATLAB content
        raise InputError(path, f"not a readable MATLAB .mat file ({type(e).__name__}: {e})") from None


class _Mat:
    """Field access on the loaded structs, with errors naming the file and the field."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.vars = _load(path)

    def struct(self, name: str) -> Any:
        if name not in self.vars:
            raise InputError(self.path, f"no variable {name!r} in the file", field=name)
        return self.vars[name]

    def get(self, struct: Any, field: str, required: bool = True) -> Any:
        names = getattr(struct, "_fieldnames", None)
        if names is None:
            raise InputError(self.path, "is not a struct", field=field.rsplit(".", 1)[0])
        key = field.rsplit(".", 1)[1]
        if key not in names:
            if required:
                raise InputError(self.path, "field is missing", field=field)
            return None
        return getattr(struct, key)

    def array(self, struct: Any, field: str, rows: int | None = None, required: bool = True, dtype=np.float64):
        """A numeric array; ``rows``: reshape a squeezed vector to (rows, -1)."""
        value = self.get(struct, field, required)
        if value is None:
            return None
        try:
            a = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InputError(self.path, "not a numeric array", field=field) from None
        if np.issubdtype(dtype, np.integer):
            a = self.integers(a, field)
        if rows is not None:
            if a.size % rows:
                raise InputError(self.path, f"has shape {a.shape}, expected {rows} rows", field=field)
            a = a.reshape(rows, -1) if a.ndim < 2 else a
        return np.ascontiguousarray(a)

    def integers(self, a: np.ndarray, field: str) -> np.ndarray:
        """``a`` as int64; InputError unless every entry is a finite whole number."""
        bad = ~(np.isfinite(a) & (a == np.round(a)) & (np.abs(a) < 2.0**53))
        if bad.any():
            raise InputError(self.path, f"entry {np.flatnonzero(bad)[0]} is {a.flat[np.flatnonzero(bad)[0]]}, "
                             "expected a whole number", field=field)
        return a.astype(np.int64)


def _fingers(m: _Mat, hand: Any) -> tuple[list[np.ndarray], list[np.ndarray]]:
    fingers = m.get(hand, "hand.F")
    fingers = [fingers] if hasattr(fingers, "_fieldnames") else list(np.atleast_1d(fingers))
    bases, dh = [], []
    for f, finger in enumerate(fingers, start=1):
        base = m.array(finger, f"hand.F({f}).base")
        rows = np.atleast_2d(m.array(finger, f"hand.F({f}).DHpars"))
        if base.shape != (4, 4):
            raise InputError(m.path, f"has shape {base.shape}, expected (4, 4)", field=f"hand.F({f}).base")
        if rows.shape[1] != 4:
            raise InputError(m.path, f"has shape {rows.shape}, expected n x 4", field=f"hand.F({f}).DHpars")
        bases.append(base)
        dh.append(np.ascontiguousarray(rows))
    return bases, dh


def mat_to_row(path: str) -> dict[str, Any]:
    """One grasp row (GRASP_SCHEMA) from a SynGrasp ``.mat`` file."""
    m = _Mat(path)
    hand, obj = m.struct("hand"), m.struct("obj")
    bases, dh = _fingers(m, hand)
    qin = np.atleast_1d(m.array(hand, "hand.qin", dtype=np.int64))
    qinf = np.atleast_1d(m.array(hand, "hand.qinf", dtype=np.int64))
    nq = len(qin)
    cp = m.array(hand, "hand.cp", rows=7)
    nc = cp.shape[1]
    normals = m.array(obj, "obj.normals", rows=3)
    center = np.atleast_1d(m.array(obj, "obj.center"))
    synergy = m.array(hand, "hand.S", rows=nq)
    kq = m.array(hand, "hand.Kq", rows=nq, required=False)
    finger, link = m.integers(cp[3], "hand.cp(4,:)"), m.integers(cp[4], "hand.cp(5,:)")
    points = np.ascontiguousarray(cp[:3].T)
    try:
        jacobian = _core.hand_jacobian(bases, dh, qin, qinf, points, finger, link)
    except ValueError as e:
        raise InputError(path, f"cannot compute the Jacobian: {getattr(e, 'message', e)}", field="hand.cp") from None
    return {
        "grasp_id": os.path.splitext(os.path.basename(path))[0],
        "points": points.tolist(),
        "normals": normals.T.tolist(),
        "center": center.tolist(),
        "jacobian": jacobian.tolist(),
        "synergy": synergy.tolist(),
        "kq": None if kq is None else kq.tolist(),
        "kz": np.eye(synergy.shape[1]).tolist(),
        "kc": np.ones(nc).tolist(),
        "mu": None,
        "fmin": None,
        "fmax": None,
        "wrench": None,
        "finger": finger.tolist(),
        "link": link.tolist(),
        "alpha": cp[5].tolist(),
        "source": os.path.basename(path),
    }


def iter_rows(files: list[str], advance: Callable[[], None] = lambda: None) -> Iterator[dict[str, Any]]:
    """Grasp rows of the files, each validated as ``pgr evaluate`` will (default mu/fmin/fmax)."""
    for path in files:
        row = mat_to_row(path)
        try:
            _, warnings = checked_grasp(row)
        except InputError as e:
            raise e.located(path) from None
        for w in warnings:
            log.warning("%s: %s", path, w)
        advance()
        yield row


def import_syngrasp(
    paths: Iterable[str | os.PathLike[str]],
    output: str | os.PathLike[str],
    advance: Callable[[], None] = lambda: None,
) -> int:
    """Convert ``.mat`` files / folders to one grasp Parquet file (written atomically).

    Returns the number of grasps. Raises InputError (nothing written) on any bad file, and
    OptionError for an output that may not be written (e.g. one of the inputs).
    """
    files = find_mat_files(paths)
    check_output(output, {f: "the input file" for f in files})
    count = 0
    with atomic_parquet_writer(output, GRASP_SCHEMA) as writer:
        for chunk in _chunks(iter_rows(files, advance), _BATCH):
            writer.write_table(pa.Table.from_pylist(chunk, schema=GRASP_SCHEMA))
            count += len(chunk)
    return count


def _chunks(items: Iterator[dict[str, Any]], size: int) -> Iterator[list[dict[str, Any]]]:
    chunk: list[dict[str, Any]] = []
    for item in items:
        chunk.append(item)
        if len(chunk) == size:
            yield chunk
            chunk = []
    if chunk:
        yield chunk
