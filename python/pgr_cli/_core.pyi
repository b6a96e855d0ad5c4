"""Typed stub of the Rust extension ``pgr_cli._core`` (built from ``rust/`` by maturin).

The extension does all numerical work; this package only converts. Conventions:

* Arrays are ``float64`` (``int64`` for labels), C-contiguous; pass them through
  ``numpy.ascontiguousarray``.
* Units: millimetres, radians, newtons.
* A *grasp* is a mapping with the keys of :class:`GraspDict`.
* Errors never panic across the boundary: invalid grasp data raises
  :class:`GraspInputError`, a refused enumeration :class:`CombinationLimitError`,
  bad options ``ValueError``, Ctrl-C ``KeyboardInterrupt`` (within ~0.1 s); a panic inside
  the core is caught in every function and raised as :class:`InternalError` (a
  ``RuntimeError``: "internal error in pgr's core"), except inside one (grasp, heuristic) search of :func:`evaluate`, where it
  becomes that pair's ``error`` value. ``PGR_DEBUG`` set: panics are also printed to stderr.
  ``PGR_INJECT_PANIC=k`` (tests only): every search of grasp k of an :func:`evaluate` call
  panics.
"""

from typing import Callable, Mapping, Sequence, TypedDict

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]

class _GraspRequired(TypedDict):
    points: F64  # (nc, 3) contact points, world frame
    normals: F64  # (nc, 3) contact normals pointing into the object
    center: F64  # (3,) object reference point
    jacobian: F64  # (3*nc, nq) translational hand Jacobian
    synergy: F64  # (nq, nz) synergy / actuation matrix
    mu: float  # friction coefficient (> 0)
    fmin: float  # minimum normal force (>= 0)
    fmax: float  # maximum force magnitude (> fmin)

class GraspDict(_GraspRequired, total=False):
    kq: F64  # (nq, nq) joint stiffness, default identity
    kz: F64  # (nz, nz) synergy stiffness, default identity
    kc: F64  # (nc,) isotropic contact stiffness per contact, default ones
    wrench: F64  # (6,) external wrench on the object (force, moment), default zeros

class GraspInputError(ValueError):
    """``args == (index, field, message)``: grasp ``index`` of the call has a bad ``field``."""

    index: int
    field: str
    message: str

class CombinationLimitError(ValueError):
    """``args == (index, heuristic, count, limit)``: an enumeration larger than ``max_combinations``."""

    index: int
    heuristic: str
    count: int
    limit: int

class InternalError(RuntimeError):
    """A bug inside the core (a caught panic); the message says where it was caught."""

def version() -> str: ...
def check_grasp(grasp: Mapping[str, object]) -> list[str]:
    """Validate one grasp; return warnings (e.g. renormalised normals); raise GraspInputError(0, field, msg)."""

def count_combinations(heuristic: str, nc: int, kg: int = 3) -> int:
    """Size of the combination set of SPEC §5 (``bf``, ``h2``, ``h3``, ``h4``; ``h1`` depends on the grasp)."""

def list_combinations(
    heuristic: str, nc: int, kg: int = 3, start: int = 0, limit: int = 100_000
) -> list[str]:
    """The combinations ``start .. start+limit`` of a set, in enumeration order, as digit strings."""

def combination_quality(
    grasp: Mapping[str, object],
    states: str,
    objective: str = "syngrasp",
    compat: bool = False,
    solver: str = "newton",
) -> float | None:
    """Quality of one combination (SPEC §3-4); ``None`` when it is inadmissible or the solve failed."""

def combination_basis(
    grasp: Mapping[str, object], states: str, compat: bool = False
) -> tuple[F64, F64] | None:
    """``(lambda0 (m,), E (m, r))`` of one combination (SPEC §3 step 5-6), ``None`` if inadmissible.

    Rows are the kept force components in contact order: 3 world components for state 1,
    the single kept scalar for state 2."""

def evaluate(
    grasps: Sequence[Mapping[str, object]],
    heuristics: Sequence[str],
    objective: str = "syngrasp",
    compat: bool = False,
    kg: int = 3,
    solver: str = "newton",
    threads: int = 0,
    max_combinations: int = 20_000_000,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, object]:
    """PGR of every (grasp, heuristic) pair, grasp-major, heuristics in the given order.

    Returns columns (lists / 1-D arrays of equal length): ``grasp_index`` (int64, into
    ``grasps``), ``heuristic`` (str), ``pgr``, ``pcr`` (float64), ``best_states`` (str, digits
    1/2/3 in contact order, empty when no combination is admissible), ``n_contacts``,
    ``n_combinations``, ``n_admissible``, ``n_failed`` (int64), ``seconds`` (float64, wall time
    of that pair with all threads), ``error`` (str or None: the internal error that stopped that
    pair; its ``pgr`` is then NaN and ``best_states`` empty, and the other pairs go on). ``progress(done, total)`` counts combinations and is called
    from the calling thread about every 0.1 s. ``threads=0`` uses every core.
    """

def link_points(
    bases: Sequence[F64], dh: Sequence[F64], finger: I64, link: I64, alpha: F64
) -> F64:
    """Points at fraction ``alpha`` of link ``link`` (1-based) of finger ``finger`` (1-based).

    ``bases[f]`` is the 4x4 base of finger f+1, ``dh[f]`` its DH rows (alpha, a, theta, d) with
    the current joint angles as theta. A link is the segment between consecutive joint origins.
    """

def hand_jacobian(
    bases: Sequence[F64],
    dh: Sequence[F64],
    joint_finger: I64,
    joint_index: I64,
    points: F64,
    finger: I64,
    link: I64,
) -> F64:
    """Translational Jacobian (3*nc, nq) by the rule of SPEC §2.

    ``joint_finger[j]`` is the finger of joint j (0 = the virtual wrist about world z through the
    origin), ``joint_index[j]`` its 1-based index inside the finger. A contact on link 0 (palm)
    gets only the wrist column.
    """

# --- grasp execution and the pose-variation grid (issue 3) ----------------------------------

class FingerDict(TypedDict):
    base: F64  # (4, 4) base transform
    dh: F64  # (n, 4) rows (alpha, a, theta offset, d); theta = offset + joint angle
    motor: F64  # (n,) 0-based motor of each joint (integral values)
    segments: Sequence[F64]  # per joint (k, 4) rows (xmin, xmax, slope, b): q = slope*m + b on xmin < m < xmax

class FingerDictLinear(FingerDict, total=False):
    # per joint None, or [offset, slope per motor]: q = offset + Σ slope_i m_i (replaces motor/segments)
    linear: Sequence[F64 | None]

class _HandRequired(TypedDict):
    n_motors: int
    fingers: Sequence[FingerDict]

class HandDict(_HandRequired, total=False):
    palm_origin: Sequence[float]  # start of the palm-contact segments, default the world origin

class _ObjectRequired(TypedDict):
    type: str  # "cube" (dims), "sphere" (radius), "cylinder" (radius, height; axis = local z)

class ObjectDict(_ObjectRequired, total=False):
    dims: Sequence[float]
    radius: float
    height: float
    center: Sequence[float]  # mm, default 0
    rpy: Sequence[float]  # rad, R = Rx(roll) Ry(pitch) Rz(yaw), default 0
    matrix: F64  # (4, 4) pose [R c; 0 1], instead of center/rpy

class ClosingDict(TypedDict, total=False):
    """SPEC §8 closing procedure; missing keys keep the reference values shown."""

    start: F64  # motor angles, default zeros
    step: float  # 0.783
    stop_step: float  # 0.00875
    max_motor: float  # 3.14
    restart_step: float  # 0.0175
    max_rounds: int  # 1000
    slow_down: F64  # (k, 3) rows (motor, above, step); default [[0, 1.5, 0.0873]]
    quirk_previous_pose: bool  # True: a motor's later fingers (the ring) tested at the previous pose
    palm: bool  # True: palm contacts

class VariationDict(TypedDict, total=False):
    """SPEC §9 variation study; missing keys keep the defaults shown."""

    method: str  # "symmetric" (paper) or "window" (reference scripts)
    pos_step: float  # 3 mm
    rot_step: float  # 1.6 deg in rad
    kmax: int  # 10
    psi: float  # 3
    precision: bool  # False: power grasp, z not varied
    palm_lift: bool  # True
    window_pos_half: float  # 5 mm
    window_pos_step: float  # 1 mm
    window_rot_half: float  # 5 deg in rad
    window_rot_step: float  # 1 deg in rad

class ExecutionDict(TypedDict, total=False):
    points: F64  # (nc, 3)
    normals: F64  # (nc, 3) into the object
    center: F64  # (3,)
    finger: I64  # (nc,) 1-based
    link: I64  # (nc,) 1-based, 0 = palm
    alpha: F64  # (nc,) fraction of the link
    motors: F64  # final motor angles
    rounds: int
    origins: list[F64]  # per finger (n+1, 3) joint origins at the final pose
    jacobian: F64  # (3nc, nq), absent when nc = 0
    synergy: F64  # (nq, n_motors), absent when nc = 0

def execute_grasps(
    hand: HandDict,
    objects: Sequence[ObjectDict],
    closing: ClosingDict | None = None,
    mu: float = 0.8,
    fmin: float = 1.0,
    fmax: float = 30.0,
) -> list[ExecutionDict]:
    """Close the hand on each object (SPEC §8), in parallel; bad dicts raise GraspInputError."""

class ContactGraspDict(TypedDict, total=False):
    contacts: F64  # (nc, 3) rows (finger, link, alpha); link 0 = palm (required)
    center: F64  # (3,) object centre, default the mean of the contacts
    normals: F64  # (nc, 3) default from each contact towards the centre

def contact_grasps(
    hand: HandDict,
    motors: F64,
    grasps: Sequence[ContactGraspDict],
    mu: float,
    fmin: float,
    fmax: float,
) -> list[ExecutionDict]:
    """Grasps given by their contacts (SPEC §11), the hand at ``motors``; same keys as
    execute_grasps (less ``rounds`` and ``origins``). Bad input raises GraspInputError(index,
    field, message) with 1-based contact numbers in the message."""

def posegrid(
    hand: HandDict,
    object: ObjectDict,
    centers: F64,
    closing: ClosingDict | None = None,
    variation: VariationDict | None = None,
    heuristic: str = "bf",
    objective: str = "syngrasp",
    compat: bool = False,
    kg: int = 3,
    solver: str = "newton",
    mu: float = 0.8,
    fmin: float = 1.0,
    fmax: float = 30.0,
    threads: int = 0,
    progress: Callable[[int, int], object] | None = None,
) -> dict[str, np.ndarray | list[str]]:
    """PGR and pose variations (SPEC §9) of the grasps executed at ``centers`` (n, 3), the object
    at its ``rpy``; cells in parallel. Returns the GRID columns (``pgr_cli.posegrid.GRID_COLUMNS``):
    ``x_mm`` … ``seconds``. ``progress(done, total)`` counts cells, about every 0.1 s."""
