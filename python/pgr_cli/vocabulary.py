"""The option names and defaults of pgr, owned by the Rust core (``_core.names()``,
``_core.defaults()``) and read here once; every other module takes them from here.

The ``Literal`` aliases type the names for checkers; a test checks that they are exactly the
core's names, so they cannot drift.
"""

from __future__ import annotations

from typing import Any, Literal

from . import core

Heuristic = Literal["bf", "h1", "h2", "h3", "h4"]
Objective = Literal["syngrasp", "margin"]
Solver = Literal["newton", "clarabel"]
Compat = Literal["none", "syngrasp"]
Method = Literal["symmetric", "window", "per_side"]
ObjectType = Literal["cube", "sphere", "cylinder", "capsule", "mesh"]
Detection = Literal["surface", "reference"]

NAMES: dict[str, tuple[str, ...]] = {k: tuple(v) for k, v in core.names().items()}
DEFAULTS: dict[str, Any] = core.defaults()

HEURISTICS = NAMES["heuristic"]
OBJECTIVES = NAMES["objective"]
SOLVERS = NAMES["solver"]
COMPAT = NAMES["compat"]
METHODS = NAMES["method"]
OBJECT_TYPES = NAMES["object"]

DEFAULT_HEURISTIC: Heuristic = DEFAULTS["heuristic"]
DEFAULT_OBJECTIVE: Objective = DEFAULTS["objective"]
DEFAULT_SOLVER: Solver = DEFAULTS["solver"]
DEFAULT_MU: float = DEFAULTS["mu"]
DEFAULT_FMIN: float = DEFAULTS["fmin"]
DEFAULT_FMAX: float = DEFAULTS["fmax"]
DEFAULT_GRAVITY: tuple[float, float, float] = tuple(DEFAULTS["gravity"])  # m/s², world frame
DEFAULT_KG: int = DEFAULTS["kg"]
DEFAULT_MAX_COMBINATIONS: int = DEFAULTS["max_combinations"]
DEFAULT_MAX_MASS_CAP: float = DEFAULTS["max_mass_cap"]
# below this syngrasp quality no force distribution keeps every constraint (docs/method.md §4a)
FEASIBLE_FLOOR: float = DEFAULTS["syngrasp_feasible_floor"]  # kg, the largest mass --max-mass searches
MAX_THREADS: int = DEFAULTS["max_threads"]
MAX_THREADS_PER_CORE: int = DEFAULTS["max_threads_per_core"]
CLOSING_DEFAULTS: dict[str, Any] = DEFAULTS["closing"]
VARIATION_DEFAULTS: dict[str, Any] = DEFAULTS["variation"]
