"""Typed stub of the Rust extension ``pgr_cli._core`` (built from ``rust/`` by maturin).

The extension does all numerical work; this package only converts. Conventions:

* Arrays are ``float64`` (``int64`` for labels), C-contiguous; pass them through
  ``numpy.ascontiguousarray``.
* Units: millimetres, radians, newtons.
* A *grasp* is a mapping with the keys of :class:`GraspDict`.
* Option names and defaults are the core's: :func:`names`, :func:`defaults` (Python reads them
  through ``pgr_cli.vocabulary``). Scoring options are keyword arguments, refused when unknown.
* Errors never panic across the boundary: invalid input raises :class:`InputError` with its
  structured location, a refused enumeration :class:`CombinationLimitError`, Ctrl-C
  ``KeyboardInterrupt`` (within ~0.1 s); a panic inside the core is caught in every function
  and raised as :class:`InternalError` (a ``RuntimeError``: "internal error in pgr's core"),
  except inside one (grasp, heuristic) search of :func:`evaluate`, where it becomes that pair's
  ``error`` value. ``PGR_DEBUG`` set: panics are also printed to stderr. With the cargo
  feature ``fault-injection`` (test builds; ``defaults()["fault_injection"]``),
  ``PGR_INJECT_PANIC=k`` makes every search of grasp k (from 0) of an :func:`evaluate` call panic.
"""

from collections.abc import Callable, Mapping, Sequence
from typing import Literal, TypedDict, Unpack

import numpy as np
import numpy.typing as npt

from .vocabulary import Heuristic, Method, Objective, ObjectType, Solver

F64 = npt.NDArray[np.float64]
I64 = npt.NDArray[np.int64]
Progress = Callable[[int, int], object]
# A learned heuristic's pattern: (n1, n2, n3) contacts in states 1, 2, 3; at most one None,
# the rest (n1, n2, None: the rest detached; n1, None, n3: sliding; None, n2, n3: sticking).
Pattern = tuple[int | None, int | None, int | None]

class _SpecRequired(TypedDict):
    kind: Heuristic | Literal["learned"]

class HeuristicSpec(_SpecRequired, total=False):
    """A heuristic with its label: kind "learned" enumerates the combinations of ``patterns``
    (in their order, each pattern's state-1 subset then state-2 subset lexicographic, no
    duplicates; BF for a grasp that no pattern fits); its rows and errors carry ``label``
    (default: the kind)."""

    label: str
    patterns: Sequence[Pattern]

# a set's name, or a spec (a learned heuristic's, with its patterns)
HeuristicArg = Heuristic | HeuristicSpec
Heuristics = Sequence[HeuristicArg]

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

class InputError(ValueError):
    """An input of the call is invalid. ``args == (index or 0, field, message)``."""

    input: Literal["grasp", "object", "hand", "closing", "variation", "centers", "options"]
    index: int | None  # the grasp's or object's position in the call
    item: str | None  # e.g. "finger 2 joint 1", "contact 3" (args[2] has it in front of message)
    where_: (
        tuple[str, int] | tuple[str, int, int] | tuple[str, str] | None
    )  # ("finger", 2), ("joint", 2, 1), ("contact", 3), ("entry", 1), ("urdf_joint", "name")
    field: str
    message: str  # the core's message, no position in it (pgr_cli.core.text adds the item)

class CombinationLimitError(ValueError):
    """``args == (index, heuristic, count, limit)``: an enumeration larger than ``max_combinations``."""

    index: int
    position: int  # the heuristic's position in the call's list (0 for a call of one heuristic)
    heuristic: str
    count: int
    limit: int

class InternalError(RuntimeError):
    """A bug inside the core (a caught panic); the message says where it was caught."""

class ProbeOptions(TypedDict, total=False):
    objective: Objective  # "syngrasp"
    compat: bool  # False
    solver: Solver  # "newton"

class EvaluateOptions(ProbeOptions, total=False):
    kg: int  # 3
    threads: int  # 0 = one per core; at most defaults()["max_threads"]
    max_combinations: int  # 20_000_000
    # an int N: at most N combinations of each set; a float F in (0, 1]: at most the fraction F
    # of BF's 3^nc (rounded down, at least 1), in the set's order; None: the whole set
    budget: int | float | None
    # after each set but BF's: a tabu search from its best over at most N more combinations, or
    # the fraction F of BF's 3^nc (counted in n_combinations); None: none
    local_search: int | float | None

class PosegridOptions(EvaluateOptions, total=False):
    mu: float  # 0.8
    fmin: float  # 1
    fmax: float  # 30

class CheckOptions(EvaluateOptions, total=False):
    mu: float | None  # None: each grasp's own
    fmin: float | None
    fmax: float | None

class MaxMass(TypedDict, total=False):
    """The search of ``evaluate(max_mass=...)``: the weight grows from 0 along ``gravity``
    (m/s², world frame; default 0, 0, -9.81) with its centre of mass ``com_offset_mm`` from each
    grasp's centre (world frame), on top of the grasp's own wrench; the largest mass for which
    the heuristic's set still has a force distribution within the constraints (margin >= 0),
    by a march from 1 g (x1.25) and a bisection to 1 g, up to ``cap_kg`` (default 100)."""

    gravity: Sequence[float]
    com_offset_mm: Sequence[float]
    cap_kg: float

class BasisOptions(TypedDict, total=False):
    compat: bool

def version() -> str: ...
def names() -> dict[str, list[str]]:
    """Every accepted name: keys heuristic, objective, solver, compat, method, object."""

def defaults() -> dict[str, object]:
    """The defaults of the options, the bounds, ``closing`` and ``variation`` (mm, rad), and
    ``max_threads`` and ``fault_injection`` of this build."""

def weight_wrench(mass_kg: float, gravity: Sequence[float] = (0.0, 0.0, -9.81), com_offset_mm: Sequence[float] = (0.0, 0.0, 0.0)) -> list[float]:
    """The wrench (fx, fy, fz in N, mx, my, mz in N·mm about the object centre) of a mass (kg)
    under gravity (m/s²) whose centre of mass is ``com_offset_mm`` from the centre (world
    frame): ``(m g, r × m g)``. InputError (input "options") for a negative or non-finite mass."""

class WeightDict(TypedDict, total=False):
    mass_kg: float  # 0: no load
    gravity: Sequence[float]  # m/s², world frame, default (0, 0, -9.81)
    com_offset_mm: Sequence[float]  # centre of mass from the object centre, object frame

def check_grasp(grasp: Mapping[str, object]) -> list[str]:
    """Validate one grasp; return warnings (e.g. renormalised normals); raise InputError."""

def check_options(heuristics: Heuristics, *, profile: bool = False, max_mass: MaxMass | None = None, **options: Unpack[CheckOptions]) -> None:
    """Every check :func:`evaluate` makes of its options before any work, and nothing else:
    InputError (input "options", field the option, ``profile``, or of ``max_mass``:
    ``gravity``, ``com_offset_mm``, ``cap_kg``)."""

def pattern_fit(pattern: Pattern, nc: int) -> tuple[int, int, int] | None:
    """The pattern fitted to ``nc`` contacts: ``(n1, n2, count)``, its state-1 and state-2 counts
    and its C(nc, n1)·C(nc − n1, n2) combinations; None when it does not fit. InputError for a
    pattern with more than one None."""

def count_combinations(heuristic: HeuristicArg, nc: int, kg: int = 3) -> int:
    """Size of the combination set of SPEC §5 (``bf``, ``h2``, ``h3``, ``h4``; ``h1`` depends on the
    grasp); a learned spec: the set of its patterns (BF when none fits)."""

def list_combinations(heuristic: HeuristicArg, nc: int, kg: int = 3, start: int = 0, limit: int = 100_000) -> list[str]:
    """The combinations ``start .. start+limit`` of a set, in enumeration order, as digit strings;
    a learned spec: the set of its patterns (BF when none fits)."""

def rank_combinations(heuristic: HeuristicArg, nc: int, states: Sequence[str], kg: int = 3) -> list[int | None]:
    """Each combination's index in the set's enumeration order (``None``: not in the set); the
    inverse of :func:`list_combinations`."""

def plan_combinations(
    contacts: Sequence[int],
    heuristics: Heuristics,
    kg: int = 3,
    max_combinations: int = 20_000_000,
    *,
    budget: int | float | None = None,
    local_search: int | float | None = None,
) -> int:
    """Total combinations the grasp-independent sets of grasps with these contact counts
    enumerate (within the budget, as :func:`evaluate`'s options), with the local searches'
    budgets (``local_search``) after them;
    CombinationLimitError (index = position in ``contacts``) above ``max_combinations``,
    InputError (field ``kg``) when h2/h3 need more contacts than a grasp has."""

def combination_quality(grasp: Mapping[str, object], states: str, **options: Unpack[ProbeOptions]) -> float | None:
    """Quality of one combination (SPEC §3-4); ``None`` when it is inadmissible or the solve failed."""

def combination_basis(grasp: Mapping[str, object], states: str, **options: Unpack[BasisOptions]) -> tuple[F64, F64] | None:
    """``(lambda0 (m,), E (m, r))`` of one combination (SPEC §3 step 5-6), ``None`` if inadmissible.

    Rows are the kept force components in contact order: 3 world components for state 1,
    the single kept scalar for state 2."""

class EvaluateColumns(TypedDict):
    grasp_index: I64  # into ``grasps``
    heuristic: list[str]  # the heuristic's label (a name, or a spec's label)
    heuristic_index: I64  # into the call's ``heuristics`` (learned ones are told apart by it)
    pgr: F64
    pcr: F64
    best_states: list[str]  # digits 1/2/3 in contact order, empty when none is admissible
    n_contacts: I64
    n_combinations: I64
    n_admissible: I64
    n_failed: I64
    n_undetermined: I64  # rank 6 but not numerically determined: inadmissible, not in n_admissible
    seconds: F64  # wall time of that pair, all threads
    exhaustive: npt.NDArray[np.bool_]  # the whole set was enumerated (false: the budget stopped it)
    # with ``profile=True``, bf rows: the best quality of each pattern (n1, n2, nc-n1-n2), n1 =
    # 0..nc slowest, n2 = 0..nc-n1, NaN where none is admissible; other rows None
    pattern_pgr: list[F64 | None]
    max_mass_kg: F64  # with ``max_mass``: the largest mass the pair holds (the cap if it never fails), else NaN
    error: list[str | None]  # the internal error that stopped that pair (pgr NaN), else None

def evaluate(
    grasps: Sequence[Mapping[str, object]],
    heuristics: Heuristics,
    *,
    progress: Progress | None = None,
    profile: bool = False,
    max_mass: MaxMass | None = None,
    **options: Unpack[EvaluateOptions],
) -> EvaluateColumns:
    """PGR of every (grasp, heuristic) pair, grasp-major, heuristics in the given order.

    Each row and each CombinationLimitError names its heuristic by its label (and position).

    ``progress(done, total)`` counts combinations (the total grows when h1 sets become known)
    and is called from the calling thread about every 0.1 s."""

class RangeResult(TypedDict):
    best: float | None  # best quality of the range, None when none of it is admissible
    best_index: int | None  # its index in the set (the first best of the range)
    best_states: str  # its states, digits 1/2/3; empty with best None
    n_admissible: int
    n_failed: int
    n_undetermined: int
    n_combinations: int  # of the whole set
    pcr: float
    n_contacts: int
    seconds: float  # wall time of the call

def search_range(
    grasp: Mapping[str, object],
    heuristic: HeuristicArg,
    start: int,
    stop: int,
    *,
    progress: Progress | None = None,
    **options: Unpack[EvaluateOptions],
) -> RangeResult:
    """The search of combinations ``start..stop`` (clamped to the set) of the grasp's set of
    ``heuristic``: one unit of a split search. :func:`merge_ranges` of the results of ranges
    that cover the set gives :func:`evaluate`'s pgr, best_states and counts bit
    for bit, whatever the split (ties: the first best index). ``start == stop`` only sizes the
    set (h1's needs the grasp's PCR). A set over ``max_combinations`` raises
    CombinationLimitError (index 0). ``progress(done, total)`` is called from the calling thread
    about every 0.1 s; an exception it raises stops the search within milliseconds and is
    raised."""

class MergedRanges(TypedDict):
    pgr: float  # with no admissible combination 0 (syngrasp) or NaN (margin)
    best_states: str
    n_admissible: int
    n_failed: int
    n_undetermined: int

class ObjectiveOption(TypedDict, total=False):
    objective: Objective

def merge_ranges(ranges: Sequence[Mapping[str, object]], **options: Unpack[ObjectiveOption]) -> MergedRanges:
    """The merge of :func:`search_range` results (any order): the best value, the first best
    index's states, the counts added."""

def link_points(bases: Sequence[F64], dh: Sequence[F64], finger: I64, link: I64, alpha: F64) -> F64:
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

# --- grasp execution and the pose-variation grid ----------------------------------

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

class TreeDict(TypedDict):
    """A tree given link by link (an MJCF model as pgr reads it), in a URDF's units (m, rad);
    the joints' origins are the hand dict's "origins" (mm)."""

    links: Sequence[tuple[str, Sequence[tuple[str, Sequence[float], Sequence[float], Sequence[float], str]]]]  # (name, [(kind, sizes, xyz, rpy, mesh)])
    joints: Sequence[
        tuple[str, str, str, str, Sequence[float], float, float, tuple[str, float, float] | None]
    ]  # (name, kind, parent, child, axis, lower, upper, mimic)

class _UrdfHandRequired(TypedDict):
    palm: str  # the palm link: root of the fingers; the world frame is its frame (or base)

class UrdfHandDict(_UrdfHandRequired, total=False):
    """A tree hand: "urdf" (a URDF document) or "tree" (its links and joints). Joints (columns
    of J, rows of S): the palm subtree's movable joints in file order, mimic joints included,
    no wrist column. Metres become mm."""

    urdf: str  # the URDF document (text), parsed by urdf-rs in the core
    tree: TreeDict  # instead of urdf: the links and joints (an MJCF model)

    tips: Sequence[str] | None  # tip links, one finger each; default every leaf below the palm with a movable joint on its path
    motors: Sequence[tuple[str, Sequence[tuple[str, float]]]] | None  # (name, [(leader joint, weight)]); default one per leader joint
    fixed: Sequence[tuple[str, float]]  # leader joints held at a value (rad, mm)
    base: F64 | None  # (4, 4) the palm frame in the world, default identity
    origins: Sequence[tuple[str, F64 | Sequence[Sequence[float]]]]  # (joint, (4, 4) or (3, 4) mm): its origin verbatim, replacing the URDF's xyz/rpy
    palm_origin: Sequence[float]  # start of the palm-contact segments
    tables: Sequence[tuple[str, str, F64]]  # (joint, motor name, (k, 4) segments): a coupling table, overriding mimic
    wrist: bool  # SPEC §2's virtual wrist as joint 0 (a reference hand written as URDF), default False
    radius: float  # link radius of every finger for contact detection (mm), default 0
    radii: Sequence[tuple[str, float]]  # (tip link, radius) per finger
    tip_points: Sequence[tuple[str, Sequence[float]]]  # (tip link, [x, y, z] mm in its frame): the end of its finger's last link
    collision: bool  # links from the URDF's <collision> shapes (meshes: their convex hulls), default False
    meshes: Sequence[tuple[str, F64]]  # (mesh file name as the URDF spells it, (n, 3) vertices in the file's units)

AnyHand = HandDict | UrdfHandDict

class HandInfo(TypedDict, total=False):
    kind: Literal["dh", "urdf"]
    n_motors: int
    joints: list[str]  # joint names in column order ("wrist", "finger f joint j" for a DH hand)
    joint_kinds: list[str]  # "revolute", "continuous", "prismatic"
    mimic: list[tuple[str, float, float] | None]  # per joint: (the joint it mimics, multiplier, offset) in mm/rad
    lower: F64  # (nq,) joint limits (-inf/inf: none)
    upper: F64
    finger_joints: list[list[int]]  # per finger, the columns of its movable joints, palm to tip
    synergy: F64  # (nq, n_motors) S at the motors
    joint_angles: F64  # (nq,) q at the motors
    origins: list[F64]  # per finger (n+1, 3): its joints' origins and the tip, at the motors
    within_limits: bool
    # URDF hands only
    motors: list[str]  # motor names (the leader joints by default)
    tips: list[str]
    finger_links: list[list[str]]  # per finger, the link of each of its links (the child link of its joint)
    links: list[str]  # the palm subtree's links, palm first
    link_parents: list[int]  # index of each link's parent link (-1: the palm)
    link_frames: F64  # (n_links, 4, 4) world frames at the motors
    has_geometry: bool  # the URDF has visual/collision elements (ignored)
    link_radius: list[float]  # per finger, its links' radius for contact detection (mm)
    zero_length_tips: list[str]  # tips whose finger's last link has no length at rest (give a tip point)
    ignored_meshes: list[tuple[str, str]]  # with collision geometry: (finger link, mesh file) whose vertices the hand dict lacks
    link_shapes: list[tuple[int, int, str, list[float], F64, F64 | None]]  # collision parts posed: finger, link, kind, sizes mm, 4x4 world pose, hull vertices
    collision_parts: list[list[int]]  # per finger and link, its collision primitives (0: its capsule)

def hand_info(hand: AnyHand, motors: F64 | Sequence[float] | None = None) -> HandInfo:
    """What a hand is at ``motors`` (default zeros); builds and so checks a URDF hand (InputError,
    input "hand", item "joint 'name'" / "link 'name'", field "urdf" for a problem of the URDF)."""

class _ObjectRequired(TypedDict):
    type: ObjectType  # "cube" (dims), "sphere" (radius), "cylinder" (radius, height; axis = local z), "capsule" (radius, length; axis = local z), "mesh" (vertices, faces)

class ObjectDict(_ObjectRequired, total=False):
    dims: Sequence[float]
    radius: float
    height: float
    length: float  # capsule: its axis segment (local z), mm
    center: Sequence[float]  # mm, default 0
    rpy: Sequence[float]  # rad, R = Rx(roll) Ry(pitch) Rz(yaw), default 0
    matrix: F64  # (4, 4) pose [R c; 0 1], instead of center/rpy
    vertices: F64  # mesh: (n, 3) mm, object frame
    faces: F64 | I64  # mesh: (m, 3) vertex indices of its triangles

class ClosingDict(TypedDict, total=False):
    """Grasp closing; missing keys keep the defaults shown (``detection: "reference"`` starts
    from SPEC §8's values, quirks on)."""

    detection: Literal["surface", "reference"]  # "surface": capsule links on the exact object
    reference_quirks: bool  # False (reference detection: the ring tested at the previous pose, ...)
    direction: F64  # per motor +1 / -1 / 0 (0: from the joint limits), surface detection
    tolerance: float  # 1e-3 mm: a link this close touches (surface detection)
    merge_distance: float  # 1 mm: contacts closer than this are one (surface detection)
    start: F64  # motor angles, default zeros
    step: float  # 0.783
    stop_step: float  # 0.00875
    max_motor: float  # 3.14
    restart_step: float  # 0.0175
    max_rounds: int  # 1000
    slow_down: F64  # (k, 3) rows (motor, above, step); default none
    palm: bool  # True: palm contacts

class VariationDict(TypedDict, total=False):
    """SPEC §9 variation study; missing keys keep the defaults shown."""

    method: Method  # "symmetric" (paper), "window" (reference scripts), "per_side" (the paper's figures)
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
    joints: F64  # joint values at the final posture (the Jacobian's column order)
    status: str  # "ok", or why the pose has no grasp ("no contact: ...", "overlap: ...", "start: ...")
    rounds: int
    rotation: F64  # (3, 3) the object's orientation R (world from object)
    origins: list[F64]  # per finger (n+1, 3) joint origins at the final pose
    jacobian: F64  # (3nc, nq), absent when nc = 0
    synergy: F64  # (nq, n_motors), absent when nc = 0
    wrench: F64  # (6,) the weight's wrench, only with a weight of mass > 0

def execute_grasps(
    hand: AnyHand,
    objects: Sequence[ObjectDict],
    closing: ClosingDict | None = None,
    mu: float = 0.8,
    fmin: float = 1.0,
    fmax: float = 30.0,
    *,
    weight: WeightDict | None = None,
    threads: int = 0,
    progress: Progress | None = None,
) -> list[ExecutionDict]:
    """Close the hand on each object (SPEC §8), in parallel and interruptibly; every produced
    grasp passes ``check_grasp``'s rules. ``progress(done, total)`` counts objects."""

class ContactGraspDict(TypedDict, total=False):
    contacts: F64  # (nc, 3) rows (finger, link, alpha); link 0 = palm (required)
    center: F64  # (3,) object centre, default the mean of the contacts
    normals: F64  # (nc, 3) default from each contact towards the centre
    link_points: Sequence[tuple[int, str, Sequence[float]]]  # URDF hands: (contact index, link, point in its frame, mm); that row of contacts is ignored

def contact_grasps(
    hand: AnyHand,
    motors: F64,
    grasps: Sequence[ContactGraspDict],
    mu: float = 0.8,
    fmin: float = 1.0,
    fmax: float = 30.0,
) -> list[ExecutionDict]:
    """Grasps given by their contacts (SPEC §11), the hand at ``motors``; same keys as
    execute_grasps (less ``rounds`` and ``origins``). Bad input raises InputError (input
    "grasp", index, item "contact k")."""

class NoiseDict(TypedDict):
    pos_sigma_mm: Sequence[float]  # σ of x, y, z, mm
    rot_sigma: Sequence[float]  # σ of roll, pitch, yaw, rad
    samples: int  # 1 .. 100_000
    seed: int
    psi: float  # success: PGR >= PGR0 - psi

class _GridRequired(TypedDict):
    x_mm: F64
    y_mm: F64
    z_mm: F64
    n_contacts: I64
    pgr: F64
    best_states: list[str]
    pos_var_x_mm: F64
    pos_var_y_mm: F64
    pos_var_z_mm: F64
    pos_var_mm: F64
    roll_var_rad: F64
    pitch_var_rad: F64
    yaw_var_rad: F64
    rot_var_rad: F64
    pgr_pose_var: F64
    seconds: F64

class NoiseColumns(TypedDict):
    noise_pgr_mean: F64
    noise_pgr_q05: F64
    noise_pgr_q50: F64
    noise_pgr_q95: F64
    p_success: F64
    p_success_lo: F64
    p_success_hi: F64
    p_hold: F64
    p_hold_lo: F64
    p_hold_hi: F64

class GridColumns(_GridRequired, NoiseColumns, total=False):
    pass  # the NoiseColumns only with ``noise``

class PoseNoiseColumns(NoiseColumns):
    pgr: F64  # of the nominal pose
    best_states: list[str]
    n_contacts: I64

def posegrid(
    hand: AnyHand,
    object: ObjectDict,
    centers: F64,
    closing: ClosingDict | None = None,
    variation: VariationDict | None = None,
    heuristic: HeuristicArg | None = None,
    *,
    weight: WeightDict | None = None,
    noise: NoiseDict | None = None,
    progress: Progress | None = None,
    first_cell: int = 0,
    **options: Unpack[PosegridOptions],
) -> GridColumns:
    """PGR and pose variations (SPEC §9) of the grasps executed at ``centers`` (n, 3), the object
    at its ``rpy``; cells in parallel. Returns the GRID columns (``pgr_cli.posegrid.GRID_COLUMNS``).
    ``progress(done, total)`` counts cells, about every 0.1 s. A pose whose set exceeds
    ``max_combinations`` raises CombinationLimitError (index = the cell). ``first_cell``: the
    index of ``centers[0]`` in a larger grid cut into parts (noise draws and error indices
    follow it, so the parts give the cells of the whole)."""

def check_posegrid(
    hand: AnyHand,
    object: ObjectDict,
    closing: ClosingDict | None = None,
    variation: VariationDict | None = None,
    heuristic: HeuristicArg | None = None,
    *,
    weight: WeightDict | None = None,
    noise: NoiseDict | None = None,
    **options: Unpack[PosegridOptions],
) -> None:
    """Every check of :func:`posegrid`'s inputs but the centres (the same errors), without
    running a cell."""

def pose_noise(
    hand: AnyHand,
    objects: Sequence[ObjectDict],
    noise: NoiseDict,
    closing: ClosingDict | None = None,
    heuristic: HeuristicArg | None = None,
    *,
    weight: WeightDict | None = None,
    progress: Progress | None = None,
    **options: Unpack[PosegridOptions],
) -> PoseNoiseColumns:
    """Single poses under Monte Carlo noise (``pgr grasp`` with ``noise``): each object (shape,
    ``center``, ``rpy`` rad) grasped and scored, and ``noise["samples"]`` perturbed poses of it
    (the draws of pose k keyed by (seed, k), as grid cell k) grasped anew and scored; poses in
    parallel. ``progress`` counts poses; CombinationLimitError's index is the pose."""
