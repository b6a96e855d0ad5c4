"""``pgr import-syngrasp``: SynGrasp ``.mat`` grasps (SPEC §10) to a grasp Parquet file.

The Jacobian is recomputed from the fingers' DH data by the rule of SPEC §2
(``_core.hand_jacobian``); the ``hand.J`` stored in the file is never used.
"""

from __future__ import annotations

import logging
import os
import warnings
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np
import pyarrow as pa

from . import core
from .errors import InputError
from .io import atomic_parquet_writer, checked_grasp
from .limits import MAX_JOINTS, MAX_MAGNITUDE
from .paths import check_input, check_output
from .schema import GRASP_SCHEMA

log = logging.getLogger("pgr")
_BATCH = 256
_ROTATION_TOL = 1e-2  # |R'R - I| of a finger's base (the reference's bases: 9e-5)
# the .mat field each grasp-schema field comes from (a refusal of checked_grasp names it)
_MAT_FIELD = {
    "points": "hand.cp",
    "normals": "obj.normals",
    "center": "obj.center",
    "synergy": "hand.S",
    "kq": "hand.Kq",
    "finger": "hand.cp(4,:)",
    "link": "hand.cp(5,:)",
    "alpha": "hand.cp(6,:)",
}
_NOT_REAL = {"b": "logical values", "U": "text", "S": "text", "O": "a cell or struct array"}
_MAX_SPARSE_ENTRIES = 10**7  # a sparse matrix of a .mat file is read as its full matrix up to this size


def _is_sparse(value: Any) -> bool:
    import scipy.sparse

    return bool(scipy.sparse.issparse(value))


def find_mat_files(paths: Iterable[str | os.PathLike[str]]) -> list[str]:
    """The ``.mat`` files of ``paths``, folders expanded (their files sorted by name)."""
    files: list[str] = []
    for p in (os.fspath(x) for x in paths):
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


def _load(path: str, mat_dtype: bool = False) -> dict[str, Any]:
    import scipy.io

    try:
        return scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False, mat_dtype=mat_dtype)
    except NotImplementedError:
        raise InputError(path, "MATLAB v7.3 (HDF5) files are not supported; re-save it with save(..., '-v7')") from None
    except Exception as e:  # scipy raises ValueError, TypeError, OSError... on non-MATLAB content
        raise InputError(path, f"not a readable MATLAB .mat file ({type(e).__name__}: {e})") from None


def _logical_fields(variables: dict[str, Any]) -> set[str]:
    """The fields of ``hand`` / ``obj`` / ``hand.F(f)`` that are MATLAB logical arrays, from a
    load with ``mat_dtype=True``: only that load tells a logical (bool) from a uint8 (a plain
    load gives uint8 for both, and a double saved compactly is uint8 too); it also drops
    imaginary parts, so the values are taken from the plain load."""
    found: set[str] = set()

    def walk(struct: Any, name: str) -> None:
        for key in getattr(struct, "_fieldnames", None) or ():
            value = getattr(struct, key)
            if isinstance(value, (bool, np.bool_)) or getattr(value, "dtype", None) == np.bool_:
                found.add(f"{name}.{key}")

    for name in ("hand", "obj"):
        walk(variables.get(name), name)
    fingers = getattr(variables.get("hand"), "F", None)
    if isinstance(fingers, np.ndarray) and fingers.dtype == object:
        for f, finger in enumerate(fingers.ravel(), start=1):
            walk(finger, f"hand.F({f})")
    else:
        walk(fingers, "hand.F(1)")
    return found


def _shape(a: np.ndarray) -> str:
    """The shape of a loaded (squeezed) array, in words."""
    if a.ndim == 0:
        return "a scalar"
    if a.ndim == 1:
        return f"a vector of {a.shape[0]}"
    return " x ".join(map(str, a.shape))


def _entry(a: np.ndarray, i: int) -> str:
    """Flat index ``i`` of ``a`` as a 1-based MATLAB subscript, e.g. ``(2, 5)``."""
    return "(" + ", ".join(str(k + 1) for k in np.unravel_index(i, a.shape)) + ")" if a.ndim else "(1)"


class _Mat:
    """Field access on the loaded structs, with errors naming the file and the field.

    Every field is checked before use: a real numeric array (no complex, logical, text, cell or
    struct values), not empty, of the expected shape (loadmat squeezes 1 x n and n x 1 to
    vectors), finite and at most 1e100 in magnitude, whole numbers where it labels or indexes."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.vars = _load(path)
        with warnings.catch_warnings():  # its casts warn (complex to real); the plain load has said the rest
            warnings.simplefilter("ignore")
            self.logical = _logical_fields(_load(path, mat_dtype=True))

    def error(self, field: str, message: str) -> InputError:
        return InputError(self.path, message, field=field)

    def struct(self, name: str) -> Any:
        if name not in self.vars:
            raise InputError(self.path, f"no variable {name!r} in the file", field=name)
        value = self.vars[name]
        if isinstance(value, np.ndarray) and value.dtype == object and value.size != 1:
            raise self.error(name, f"is a struct array of {value.size} elements, expected one struct")
        return value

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

    def numeric(self, value: Any, field: str) -> np.ndarray:
        """``value`` as a non-empty float64 array; InputError unless it holds real numbers."""
        if hasattr(value, "_fieldnames"):
            raise self.error(field, "not a numeric array (a struct)")
        if _is_sparse(value):  # MATLAB's sparse(...): its full matrix, when that is of a grasp's size
            rows, cols = value.shape
            if rows * cols > _MAX_SPARSE_ENTRIES:
                raise self.error(field, f"a sparse {rows}x{cols} matrix, over the {_MAX_SPARSE_ENTRIES:,} entries a grasp's matrix may have")
            value = value.toarray()
        a = np.asarray(value)
        kind = "b" if field in self.logical else a.dtype.kind
        if kind not in "iuf":
            if kind == "c":
                raise self.error(field, "has complex values; only real numbers are accepted")
            raise self.error(field, f"not a numeric array ({_NOT_REAL.get(kind, f'dtype {a.dtype}')})")
        if a.size == 0:
            raise self.error(field, "is empty")
        return a.astype(np.float64)

    def real(self, a: np.ndarray, field: str) -> np.ndarray:
        """``a``; InputError unless every entry is finite and at most MAX_MAGNITUDE in magnitude."""
        bad = ~(np.abs(a) <= MAX_MAGNITUDE)  # NaN too
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            v = a.flat[i]
            why = "expected a finite number" if not np.isfinite(v) else f"magnitudes above {MAX_MAGNITUDE:g} are not supported"
            raise self.error(field, f"entry {_entry(a, i)} is {v}, {why}")
        return np.ascontiguousarray(a)

    def integers(self, a: np.ndarray, field: str) -> np.ndarray:
        """``a`` as int64; InputError unless every entry is a finite whole number."""
        bad = ~(np.isfinite(a) & (a == np.round(a)) & (np.abs(a) < 2.0**53))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise self.error(field, f"entry {_entry(a, i)} is {a.flat[i]}, expected a whole number")
        return a.astype(np.int64)

    def optional_matrix(self, struct: Any, field: str, rows: int, cols: int, expect: str) -> np.ndarray | None:
        """:meth:`matrix`, or None when the field is missing."""
        if self.get(struct, field, required=False) is None:
            return None
        return self.matrix(struct, field, rows, cols, expect)

    def matrix(self, struct: Any, field: str, rows: int | None, cols: int | None, expect: str, real: bool = True) -> np.ndarray:
        """A ``rows`` x ``cols`` matrix (None: any size), from a squeezed array; its entries
        checked by :meth:`real` unless ``real`` is false (the caller checks them)."""
        a = self.numeric(self.get(struct, field), field)
        if a.ndim == 0:
            candidates = [(1, 1)]
        elif a.ndim == 1:
            candidates = [(a.shape[0], 1), (1, a.shape[0])]
        elif a.ndim == 2:
            candidates = [a.shape]
        else:
            candidates = []
        for r, c in candidates:
            if (rows is None or r == rows) and (cols is None or c == cols):
                a = a.reshape(r, c)
                return self.real(a, field) if real else a
        raise self.error(field, f"is {_shape(a)}, expected {expect}")

    def vector(self, struct: Any, field: str, length: int | None = None, expect: str = "a vector", integer: bool = False) -> np.ndarray:
        """A real vector (int64 with ``integer``) of ``length`` entries (None: any)."""
        a = self.numeric(self.get(struct, field), field)
        a = np.atleast_1d(a)
        if a.ndim != 1 or (length is not None and a.shape[0] != length):
            raise self.error(field, f"is {_shape(a)}, expected {expect}")
        return self.integers(a, field) if integer else self.real(a, field)


def _fingers(m: _Mat, hand: Any) -> tuple[list[np.ndarray], list[np.ndarray]]:
    fingers = m.get(hand, "hand.F")
    if hasattr(fingers, "_fieldnames"):
        fingers = [fingers]
    elif isinstance(fingers, np.ndarray) and fingers.dtype == object:  # a struct (or cell) array
        if fingers.ndim > 1:
            raise m.error("hand.F", f"is a {_shape(fingers)} struct array, expected 1 x nf (one struct per finger)")
        fingers = list(fingers.ravel())  # each element is checked to be a struct by m.get
    else:
        raise m.error("hand.F", "is not a struct array (expected one struct per finger)")
    if not fingers:
        raise m.error("hand.F", "holds no fingers")
    bases, dh = [], []
    for f, finger in enumerate(fingers, start=1):
        field = f"hand.F({f}).base"
        base = m.matrix(finger, field, 4, 4, "4 x 4 (a homogeneous transform)")
        if np.abs(base[3] - (0, 0, 0, 1)).max() > 1e-9:
            raise m.error(field, f"bottom row is {base[3].tolist()}, expected [0, 0, 0, 1] (a homogeneous transform)")
        rot = base[:3, :3]
        with np.errstate(all="ignore"):
            off, det = np.abs(rot.T @ rot - np.eye(3)).max(), np.linalg.det(rot)
        if not (off <= _ROTATION_TOL and det > 0):
            raise m.error(field, f"its upper-left 3 x 3 block R is not a rotation (|R'R - I| = {off:.3g}, det R = {det:.3g})")
        rows = m.matrix(finger, f"hand.F({f}).DHpars", None, 4, "n x 4 (alpha, a, theta, d per joint)")
        bases.append(base)
        dh.append(rows)
    return bases, dh


def _check_joints(m: _Mat, qin: np.ndarray, qinf: np.ndarray, joints: list[int]) -> None:
    """Each joint names the wrist (finger 0) or a joint of a finger (1 ≤ qinf ≤ the rows of
    its DHpars), none twice, and every joint of every finger is listed."""
    nf = len(joints)
    seen: dict[tuple[int, int], int] = {}
    for j, (f, k) in enumerate(zip(qin.tolist(), qinf.tolist()), start=1):
        if not 0 <= f <= nf:
            raise m.error("hand.qin", f"joint {j} is on finger {f}; the hand has fingers 1..{nf} (0 = the wrist)")
        if f and not 1 <= k <= joints[f - 1]:
            raise m.error("hand.qinf", f"joint {j} is joint {k} of finger {f}, which has joints 1..{joints[f - 1]}")
        key = (f, k if f else 0)
        if key in seen:
            what = "the wrist (finger 0)" if not f else f"joint {k} of finger {f}"
            raise m.error("hand.qin" if not f else "hand.qinf", f"joints {seen[key]} and {j} are both {what}")
        seen[key] = j
    for f, n in enumerate(joints, start=1):
        for k in range(1, n + 1):
            if (f, k) not in seen:
                raise m.error("hand.qin", f"joint {k} of finger {f} (row {k} of hand.F({f}).DHpars) is not listed")


def _check_contacts(m: _Mat, cp: np.ndarray, joints: list[int]) -> tuple[np.ndarray, ...]:
    """(points nc x 3, finger, link, alpha) of ``hand.cp`` (7 x nc), every row checked."""
    points = np.ascontiguousarray(m.real(cp[:3], "hand.cp(1:3,:)").T)
    finger = m.integers(cp[3], "hand.cp(4,:)")
    link = m.integers(cp[4], "hand.cp(5,:)")
    alpha = m.real(cp[5], "hand.cp(6,:)")
    kind = m.integers(cp[6], "hand.cp(7,:)")
    nf = len(joints)
    for i in range(cp.shape[1]):
        f, l, a = int(finger[i]), int(link[i]), float(alpha[i])
        if not 1 <= f <= nf:
            raise m.error("hand.cp(4,:)", f"contact {i + 1} is on finger {f}; the hand has fingers 1..{nf}")
        if not 0 <= l <= joints[f - 1]:
            raise m.error("hand.cp(5,:)", f"contact {i + 1} is on link {l} of finger {f}, which has links 0..{joints[f - 1]} (0 = palm)")
        if not 0.0 <= a <= 1.0:
            raise m.error("hand.cp(6,:)", f"contact {i + 1} has alpha {a}, expected a fraction of the link in [0, 1]")
        if kind[i] != 1:
            raise m.error("hand.cp(7,:)", f"contact {i + 1} has type {int(kind[i])}; only hard-finger contacts (type 1) are supported")
    return points, finger, link, alpha


def mat_to_row(path: str) -> dict[str, Any]:
    """One grasp row (GRASP_SCHEMA) from a SynGrasp ``.mat`` file."""
    m = _Mat(path)
    hand, obj = m.struct("hand"), m.struct("obj")
    bases, dh = _fingers(m, hand)
    joints = [len(rows) for rows in dh]
    qin = m.vector(hand, "hand.qin", expect="a vector (the finger of each joint)", integer=True)
    nq = len(qin)
    if nq > MAX_JOINTS:
        raise m.error("hand.qin", f"{nq} joints; at most {MAX_JOINTS} are supported")
    qinf = m.vector(hand, "hand.qinf", nq, f"a vector of {nq} (one entry per joint, as hand.qin)", integer=True)
    _check_joints(m, qin, qinf, joints)
    cp = m.matrix(hand, "hand.cp", 7, None, "7 x nc (x, y, z, finger, link, alpha, type per contact)", real=False)
    nc = cp.shape[1]
    points, finger, link, alpha = _check_contacts(m, cp, joints)
    normals = m.matrix(obj, "obj.normals", 3, nc, f"3 x {nc} (one column per contact of hand.cp)")
    center = m.vector(obj, "obj.center", 3, "a vector of 3")
    synergy = m.matrix(hand, "hand.S", nq, None, f"{nq} x nz (one row per joint of hand.qin)")
    if synergy.shape[1] > MAX_JOINTS:
        raise m.error("hand.S", f"{synergy.shape[1]} synergies; at most {MAX_JOINTS} are supported")
    kq = m.optional_matrix(hand, "hand.Kq", nq, nq, f"{nq} x {nq} (nq x nq)")
    with core.errors_at(core.FileField(path, "hand.cp", "cannot compute the Jacobian: ")):
        jacobian = core.hand_jacobian(bases, dh, qin, qinf, points, finger, link)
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
        "alpha": alpha.tolist(),
        "source": os.path.basename(path),
    }


def iter_rows(files: list[str], advance: Callable[[], None] = lambda: None) -> Iterator[dict[str, Any]]:
    """Grasp rows of the files, each validated as ``pgr evaluate`` will (default mu/fmin/fmax)."""
    for path in files:
        row = mat_to_row(path)
        try:
            _, notes = checked_grasp(row)
        except InputError as e:  # named by the .mat field the grasp field comes from
            raise InputError(path, e.message, field=_MAT_FIELD.get(e.field or "", e.field)) from None
        for w in notes:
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
