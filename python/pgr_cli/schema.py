"""Parquet schemas of the grasp and results files, and the row -> grasp conversion.

A grasp row becomes the ``GraspDict`` of ``_core.pyi`` (float64 C-contiguous arrays). This
module only checks what numpy cannot be trusted with (missing values, ragged or non-numeric
lists); shapes, finiteness and unit normals are checked by ``_core.check_grasp``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa

from .errors import InputError
from .vocabulary import DEFAULT_FMAX, DEFAULT_FMIN, DEFAULT_MU

_F64 = pa.float64()
_VEC = pa.list_(_F64)
_MAT = pa.list_(pa.list_(_F64))
_INTS = pa.list_(pa.int32())


@dataclass(frozen=True)
class Column:
    name: str
    type: pa.DataType
    required: bool
    shape: str
    unit: str
    doc: str

    def field(self) -> pa.Field:
        meta = {k: v for k, v in (("shape", self.shape), ("unit", self.unit), ("doc", self.doc)) if v}
        return pa.field(self.name, self.type, nullable=not self.required, metadata=meta)


GRASP_COLUMNS: tuple[Column, ...] = (
    Column("grasp_id", pa.string(), True, "", "", "name of the grasp (duplicates are kept, with a warning)"),
    Column("points", _MAT, True, "nc x 3", "mm", "contact points, world frame"),
    Column("normals", _MAT, True, "nc x 3", "unit", "contact normals pointing INTO the object"),
    Column("center", _VEC, True, "3", "mm", "object reference point (moments are taken about it)"),
    Column("jacobian", _MAT, True, "3nc x nq", "mm/rad", "translational hand Jacobian, world frame"),
    Column("synergy", _MAT, True, "nq x nz", "rad/rad", "synergy (actuation) matrix S"),
    Column("kq", _MAT, False, "nq x nq", "N mm/rad", "joint stiffness; null = identity"),
    Column("kz", _MAT, False, "nz x nz", "N mm/rad", "synergy stiffness; null = identity"),
    Column("kc", _VEC, False, "nc", "N/mm", "isotropic contact stiffness per contact; null = ones"),
    Column("mu", _F64, False, "", "", "friction coefficient; null = --mu or 0.8"),
    Column("fmin", _F64, False, "", "N", "minimum normal force; null = --fmin or 1"),
    Column("fmax", _F64, False, "", "N", "maximum force magnitude; null = --fmax or 30"),
    Column("wrench", _VEC, False, "6", "N, N mm", "external wrench on the object (force, moment); null = zeros"),
    Column("finger", _INTS, False, "nc", "", "contact label: finger, 1-based"),
    Column("link", _INTS, False, "nc", "", "contact label: link of the finger, 1-based; 0 = palm"),
    Column("alpha", _VEC, False, "nc", "", "contact label: fraction of the link, in [0, 1] (executed contacts: (0, 1])"),
    Column(
        "link_name",
        pa.list_(pa.string()),
        False,
        "nc",
        "",
        "contact label of a URDF hand: the link's name (the child link of its joint; palm contacts: the palm link); null for DH hands",
    ),
    Column("source", pa.string(), False, "", "", "where the grasp comes from (e.g. the .mat file name)"),
    Column("motors", _VEC, False, "nz", "rad or mm", "the hand's posture: motor (synergy) values at the grasp (pgr grasp)"),
    Column("joints", _VEC, False, "nq", "rad or mm", "the hand's posture: joint values at the grasp, the Jacobian's column order (pgr grasp)"),
)

RESULTS_COLUMNS: tuple[Column, ...] = (
    Column("grasp_id", pa.string(), True, "", "", "grasp_id of the input row"),
    Column(
        "heuristic",
        pa.string(),
        True,
        "",
        "",
        "combination set: bf, h1, h2, h3, h4, or learned:NAME@HASH (a heuristic file of pgr learn: its stem and the first 6 hex digits of its sha256)",
    ),
    Column("objective", pa.string(), True, "", "", "quality index: syngrasp or margin"),
    Column("pgr", _F64, True, "", "1 (syngrasp) / N (margin)", "Potential Grasp Robustness: best quality over the set (margin: NaN if none admissible)"),
    Column("pcr", _F64, True, "", "as pgr", "Potential Contact Robustness: quality of the all-state-1 combination"),
    Column("best_states", pa.string(), True, "", "", "arg-max states, digits 1/2/3 in contact order; empty if none admissible"),
    Column("n_contacts", pa.int64(), True, "", "", "number of contacts nc"),
    Column("n_combinations", pa.int64(), True, "", "", "combinations evaluated: the set's enumerated, then the local search's (--local-search)"),
    Column("n_admissible", pa.int64(), True, "", "", "combinations that passed the structural check"),
    Column(
        "seconds",
        _F64,
        True,
        "",
        "s",
        "wall time of the search of this (grasp, heuristic) pair, its threads working together; the --max-mass search is not in it",
    ),
    Column("n_failed", pa.int64(), True, "", "", "admissible combinations whose solve failed (scored as inadmissible)"),
    Column(
        "n_undetermined",
        pa.int64(),
        True,
        "",
        "",
        "combinations of rank 6 too ill-conditioned for their quality to be numerically determined (docs/method.md §3): inadmissible, not in n_admissible",
    ),
    Column("compat", pa.bool_(), True, "", "", "true: run with --compat syngrasp (state-2 world-z quirk)"),
    Column("solver", pa.string(), True, "", "", "newton or clarabel"),
    Column("mu", _F64, True, "", "", "friction coefficient used"),
    Column("fmin", _F64, True, "", "N", "minimum normal force used"),
    Column("fmax", _F64, True, "", "N", "maximum force used"),
    Column("kg", pa.int64(), True, "", "", "contacts in state 1 for h2/h3"),
    Column("exhaustive", pa.bool_(), True, "", "", "true: the whole set was enumerated; false: --budget stopped it (pgr is then a lower bound of the set's)"),
    Column(
        "pattern_pgr",
        _VEC,
        False,
        "(nc+1)(nc+2)/2",
        "as pgr",
        "bf rows of evaluate --pattern-profile: the best quality of each pattern (n1 in state 1, n2 in state 2, the rest detached) for n1 = 0..nc (slowest), n2 = 0..nc-n1; NaN where none is admissible; null otherwise",
    ),
    Column(
        "max_mass_kg",
        _F64,
        False,
        "",
        "kg",
        "evaluate --max-mass: the largest mass whose weight (along --gravity, on top of the grasp's wrench) the set still holds, to 1 g: some combination has forces within the constraints (margin >= 0); the cap (--max-mass-cap) when it never fails; null otherwise",
    ),
    Column(
        "error", pa.string(), False, "", "", "why this (grasp, heuristic) pair has no result (an internal error, the run exits with code 1); null when fine"
    ),
)

GRASP_SCHEMA = pa.schema([c.field() for c in GRASP_COLUMNS])

RESULTS_SCHEMA = pa.schema([c.field() for c in RESULTS_COLUMNS])

# pgr posegrid: one row per grid cell
GRID_COLUMNS: tuple[Column, ...] = (
    Column("x_mm", _F64, True, "", "mm", "object centre x of the cell"),
    Column("y_mm", _F64, True, "", "mm", "object centre y of the cell"),
    Column("z_mm", _F64, True, "", "mm", "object centre z of the cell"),
    Column("n_contacts", pa.int64(), True, "", "", "contacts of the grasp executed at the cell"),
    Column("pgr", _F64, True, "", "", "PGR of that grasp"),
    Column("best_states", pa.string(), True, "", "", "arg-max combination"),
    Column("pos_var_x_mm", _F64, True, "", "mm", "tolerated variation along x"),
    Column("pos_var_y_mm", _F64, True, "", "mm", "tolerated variation along y"),
    Column("pos_var_z_mm", _F64, True, "", "mm", "tolerated variation along z (0 for power grasps)"),
    Column("pos_var_mm", _F64, True, "", "mm", "PosVar = norm of the position variations"),
    Column("roll_var_rad", _F64, True, "", "rad", "tolerated roll variation"),
    Column("pitch_var_rad", _F64, True, "", "rad", "tolerated pitch variation"),
    Column("yaw_var_rad", _F64, True, "", "rad", "tolerated yaw variation"),
    Column("rot_var_rad", _F64, True, "", "rad", "RotVar = norm of the rotation variations"),
    Column("pgr_pose_var", _F64, True, "", "mm rad", "PGRPoseVar = PGR * PosVar * RotVar"),
    Column("seconds", _F64, True, "", "s", "wall time of the cell"),
    Column("status", pa.string(), False, "", "", "ok, or why the cell's pose gave no grasp (scored 0): no contact, overlap, start"),
    # pose noise (config section ``noise``; null without it)
    Column("noise_pgr_mean", _F64, False, "", "", "mean PGR of the noisy poses"),
    Column("noise_pgr_q05", _F64, False, "", "", "5 % quantile of their PGR (linear interpolation)"),
    Column("noise_pgr_q50", _F64, False, "", "", "median of their PGR"),
    Column("noise_pgr_q95", _F64, False, "", "", "95 % quantile of their PGR"),
    Column("p_success", _F64, False, "", "", "share of noisy poses with PGR >= PGR - psi (noise psi)"),
    Column("p_success_lo", _F64, False, "", "", "95 % Wilson interval of p_success, low end"),
    Column("p_success_hi", _F64, False, "", "", "95 % Wilson interval of p_success, high end"),
    Column("p_hold", _F64, False, "", "", "share of noisy poses with PGR > 0"),
    Column("p_hold_lo", _F64, False, "", "", "95 % Wilson interval of p_hold, low end"),
    Column("p_hold_hi", _F64, False, "", "", "95 % Wilson interval of p_hold, high end"),
)
GRID_SCHEMA = pa.schema([c.field() for c in GRID_COLUMNS])
NOISE_COLUMNS = tuple(c for c in GRID_COLUMNS if c.name.startswith(("noise_", "p_")))

# pgr grasp with a noise section: one row per pose
POSE_NOISE_COLUMNS: tuple[Column, ...] = (
    Column("grasp_id", pa.string(), True, "", "", "the pose's id"),
    Column("x_mm", _F64, True, "", "mm", "object centre x"),
    Column("y_mm", _F64, True, "", "mm", "object centre y"),
    Column("z_mm", _F64, True, "", "mm", "object centre z"),
    Column("roll_deg", _F64, True, "", "deg", "object roll"),
    Column("pitch_deg", _F64, True, "", "deg", "object pitch"),
    Column("yaw_deg", _F64, True, "", "deg", "object yaw"),
    Column("n_contacts", pa.int64(), True, "", "", "contacts of the grasp executed at the pose"),
    Column("pgr", _F64, True, "", "", "PGR of that grasp (PGR0)"),
    Column("best_states", pa.string(), True, "", "", "arg-max combination"),
    *(Column(c.name, c.type, True, c.shape, c.unit, c.doc) for c in NOISE_COLUMNS),
    Column("status", pa.string(), False, "", "", "ok, or why the pose gave no grasp (scored 0): no contact, overlap, start"),
)
POSE_NOISE_SCHEMA = pa.schema([c.field() for c in POSE_NOISE_COLUMNS])
REQUIRED_GRASP_COLUMNS = tuple(c.name for c in GRASP_COLUMNS if c.required)


def _kind(t: pa.DataType) -> tuple[int, str]:
    """(list depth, leaf kind) of an Arrow type; kinds: float, int, string, other."""
    depth = 0
    while pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t):
        t = t.value_type
        depth += 1
    if pa.types.is_integer(t):
        return depth, "int"
    if pa.types.is_floating(t):
        return depth, "float"
    if pa.types.is_string(t) or pa.types.is_large_string(t):
        return depth, "string"
    return depth, "other"


def check_grasp_schema(schema: pa.Schema, file: str) -> None:
    """Raise InputError for a missing required column or a column of the wrong type."""
    names = set(schema.names)
    for col in GRASP_COLUMNS:
        if col.name not in names:
            if col.required:
                raise InputError(file, "required column is missing", field=col.name)
            continue
        got_depth, got_kind = _kind(schema.field(col.name).type)
        want_depth, want_kind = _kind(col.type)
        # integers are accepted where floats are expected, not the other way round
        kind_ok = got_kind == want_kind or (want_kind == "float" and got_kind == "int")
        if got_depth != want_depth or not kind_ok:
            raise InputError(
                file,
                f"column has type {schema.field(col.name).type}, expected {col.type}",
                field=col.name,
            )


def _has_null(rows: list) -> bool:
    return any(x is None for r in rows for x in (r if isinstance(r, list) else [r]))


def _matrix(value: Any, name: str, width: int = 0) -> np.ndarray:
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise InputError(None, f"expected a list of lists, got {type(value).__name__}", field=name)
    rows = list(value)
    if not rows:
        return np.zeros((0, width))
    for i, r in enumerate(rows):
        if r is None:
            raise InputError(None, f"row {i} of the matrix is null", field=name)
        if not isinstance(r, (list, tuple, np.ndarray)):
            raise InputError(None, f"row {i} of the matrix is not a list", field=name)
    lengths = sorted({len(r) for r in rows})
    if len(lengths) > 1:
        raise InputError(None, f"ragged matrix: rows have lengths {lengths}", field=name)
    return _numeric(rows, name, (len(rows), lengths[0]))


def _vector(value: Any, name: str) -> np.ndarray:
    if not isinstance(value, (list, tuple, np.ndarray)):
        raise InputError(None, f"expected a list, got {type(value).__name__}", field=name)
    return _numeric(list(value), name, (len(value),))


def _numeric(values: list, name: str, shape: tuple[int, ...]) -> np.ndarray:
    try:
        a = np.array(values, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise InputError(None, f"not numeric ({e})", field=name) from None
    if a.shape != shape:  # e.g. a list of lists where numbers were expected
        raise InputError(None, f"expected shape {shape}, got {a.shape}", field=name)
    if np.isnan(a).any() and _has_null(values):
        raise InputError(None, "contains a null value", field=name)
    return np.ascontiguousarray(a)


def _bound(option: float | None, value: Any, default: float, name: str) -> float:
    if option is not None:
        return float(option)
    if value is None:
        return default
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(None, f"not a number: {value!r}", field=name) from None


def row_to_grasp(
    row: Mapping[str, Any],
    mu: float | None = None,
    fmin: float | None = None,
    fmax: float | None = None,
    wrench: Sequence[float] | None = None,
) -> dict[str, Any]:
    """Convert one grasp-file row (a ``to_pylist()`` dict) to the GraspDict of ``_core.pyi``.

    ``mu``/``fmin``/``fmax`` given here (CLI options) win over the row's values, which win
    over the defaults 0.8 / 1 / 30; likewise ``wrench`` (``--wrench``, ``--mass``) over the
    row's ``wrench``. Optional matrices that are null are left out (the core uses its
    defaults). Raises InputError (without file/row) naming the field.
    """
    for name in REQUIRED_GRASP_COLUMNS:
        if row.get(name) is None:
            raise InputError(None, "required value is null", field=name)
    grasp: dict[str, Any] = {
        "points": _matrix(row["points"], "points", 3),
        "normals": _matrix(row["normals"], "normals", 3),
        "center": _vector(row["center"], "center"),
        "jacobian": _matrix(row["jacobian"], "jacobian"),
        "synergy": _matrix(row["synergy"], "synergy"),
        "mu": _bound(mu, row.get("mu"), DEFAULT_MU, "mu"),
        "fmin": _bound(fmin, row.get("fmin"), DEFAULT_FMIN, "fmin"),
        "fmax": _bound(fmax, row.get("fmax"), DEFAULT_FMAX, "fmax"),
    }
    if grasp["points"].shape[0] == 0:
        raise InputError(None, "no contacts (at least one is required)", field="points")
    for name in ("kq", "kz"):
        if row.get(name) is not None:
            grasp[name] = _matrix(row[name], name)
    for name in ("kc", "wrench"):
        if row.get(name) is not None:
            grasp[name] = _vector(row[name], name)
    if wrench is not None:
        grasp["wrench"] = np.asarray(wrench, dtype=np.float64)
    return grasp


def columns_markdown(columns: tuple[Column, ...]) -> str:
    """A Markdown table of a schema (used to write docs/reference/files.md)."""
    lines = ["| column | type | required | shape | unit | meaning |", "|---|---|---|---|---|---|"]
    for c in columns:
        req = "yes" if c.required else "no"
        kind = str(c.type).replace("item: ", "")
        lines.append(f"| `{c.name}` | `{kind}` | {req} | {c.shape} | {c.unit} | {c.doc} |")
    return "\n".join(lines)
