"""The options of an evaluation and their one resolution: :class:`Settings` (frozen) holds
what ``pgr evaluate``, the Python API, the configs and the cluster units run with, after the
checks of each option (named by its command-line flag). Option names, defaults and the rules
of the options are the core's (:mod:`pgr_cli.vocabulary`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from . import core
from .errors import OptionError
from .limits import MAX_MAGNITUDE
from .vocabulary import (
    COMPAT,
    DEFAULT_GRAVITY,
    DEFAULT_HEURISTIC,
    DEFAULT_KG,
    DEFAULT_MAX_COMBINATIONS,
    DEFAULT_MAX_MASS_CAP,
    DEFAULT_OBJECTIVE,
    DEFAULT_SOLVER,
    Objective,
    Solver,
)

if TYPE_CHECKING:
    from .heuristicfile import LearnedHeuristic


def _choice(value: str, allowed: Sequence[str], option: str) -> str:
    if value not in allowed:
        raise OptionError(option, f"unknown value {value!r} (choose from {', '.join(allowed)})")
    return value


def _heuristics(heuristic: Any) -> tuple[tuple[str, ...], tuple[LearnedHeuristic, ...]]:
    """The heuristics' names (a learned one's ``learned:NAME@HASH``) and the learned heuristics
    (``learn.LearnedHeuristic``, in order): a value that is not bf/h1..h4 must name an existing
    heuristic file (``pgr learn``). A file given twice (same name and hash) runs once."""
    from .heuristicfile import LearnedHeuristic, UnknownHeuristic, resolve_heuristic

    values = (heuristic,) if isinstance(heuristic, (str, os.PathLike, LearnedHeuristic)) else tuple(heuristic)
    if not values:
        raise OptionError("--heuristic", "give at least one heuristic")
    names: list[str] = []
    learned: list[LearnedHeuristic] = []
    for value in values:
        try:
            h = resolve_heuristic(value)
        except UnknownHeuristic as e:
            raise OptionError("--heuristic", str(e)) from None
        if isinstance(h, str):
            names.append(h)
            continue
        if all(h.label != x.label for x in learned):
            learned.append(h)
        names.append(h.label)
    return tuple(dict.fromkeys(names)), tuple(learned)  # repeated names run once


def compat_flag(compat: bool | str | None) -> bool:
    """``True``/``"syngrasp"``: the reference's state-2 quirk; ``False``/``None``/``"none"``: off."""
    if isinstance(compat, str):
        return _choice(compat, COMPAT, "--compat") == "syngrasp"
    return bool(compat)


BOUND_OPTIONS = {"mu": "--mu", "fmin": "--fmin", "fmax": "--fmax"}

# The flag of each field of the core's option errors (the others are ``--`` + the field).
_FLAGS = {"profile": "--pattern-profile", "cap_kg": "--max-mass-cap", "search": "--max-mass", "heuristic": "--heuristic"}


def check_bounds(mu: float | None, fmin: float | None, fmax: float | None, names: dict[str, str] = BOUND_OPTIONS) -> None:
    """Reject out-of-range friction/force values (None = take them from the file).

    The core's rule for the options of ``evaluate`` and the keys of a ``grasp``/``posegrid``
    config; ``names`` says how the OptionError names them (the options, or a config's keys)."""
    with core.errors_at(core.Options(names)):
        core.check_options(["bf"], mu=mu, fmin=fmin, fmax=fmax)  # the bounds as an evaluation checks them


@dataclass(frozen=True)
class Settings:
    """Validated options of one evaluation run (see :func:`evaluate`)."""

    # one name (str), a heuristic file, or several; stored as a tuple of names (a heuristic
    # file's ``learned:NAME@HASH``), the files' heuristics in ``learned``
    heuristics: tuple[str, ...] = (DEFAULT_HEURISTIC,)
    objective: Objective = DEFAULT_OBJECTIVE  # checked: one of OBJECTIVES
    compat: bool = False  # given as a bool or a name of COMPAT
    kg: int = DEFAULT_KG
    solver: Solver = DEFAULT_SOLVER  # checked: one of SOLVERS
    mu: float | None = None
    fmin: float | None = None
    fmax: float | None = None
    threads: int = 0
    max_combinations: int = DEFAULT_MAX_COMBINATIONS
    wrench: Sequence[float] | None = None  # N, N·mm, world frame, about each grasp's centre
    mass: float | None = None  # kg: the wrench of its weight under ``gravity``
    gravity: Sequence[float] = DEFAULT_GRAVITY  # m/s², world frame
    # at most N combinations (int) or the fraction F (float in (0, 1]) of BF's 3^nc per pair
    budget: int | float | None = None
    # after each set but BF's, a local search of at most N combinations (int) or the fraction F
    # (float in (0, 1]) of BF's 3^nc from the set's best (docs/method.md, "Local search")
    local_search: int | float | None = None
    pattern_profile: bool = False  # bf rows carry ``pattern_pgr`` (one more bf per grasp)
    max_mass: bool = False  # every row carries ``max_mass_kg`` (along ``gravity``)
    max_mass_cap: float = DEFAULT_MAX_MASS_CAP  # kg
    learned: tuple[LearnedHeuristic, ...] = ()  # set from ``heuristics``: the LearnedHeuristic of each file

    if TYPE_CHECKING:  # what is given, before __post_init__ checks it and stores it as above

        def __init__(
            self,
            heuristics: str | os.PathLike[str] | LearnedHeuristic | Sequence[str | os.PathLike[str] | LearnedHeuristic] = (DEFAULT_HEURISTIC,),
            objective: str = DEFAULT_OBJECTIVE,
            compat: bool | str = False,
            kg: int = DEFAULT_KG,
            solver: str = DEFAULT_SOLVER,
            mu: float | None = None,
            fmin: float | None = None,
            fmax: float | None = None,
            threads: int = 0,
            max_combinations: int = DEFAULT_MAX_COMBINATIONS,
            wrench: Sequence[float] | None = None,
            mass: float | None = None,
            gravity: Sequence[float] = DEFAULT_GRAVITY,
            budget: int | float | None = None,
            local_search: int | float | None = None,
            pattern_profile: bool = False,
            max_mass: bool = False,
            max_mass_cap: float = DEFAULT_MAX_MASS_CAP,
            learned: tuple[LearnedHeuristic, ...] = (),
        ) -> None: ...

    def __post_init__(self) -> None:
        names, learned = _heuristics(self.heuristics)
        object.__setattr__(self, "heuristics", names)
        object.__setattr__(self, "learned", learned)
        object.__setattr__(self, "compat", compat_flag(self.compat))
        object.__setattr__(self, "wrench", _load(self.wrench, self.mass, self.gravity))
        if self.max_mass and self.mass is not None:
            raise OptionError("--max-mass", "searches the mass itself: drop --mass (a --wrench, or the rows' own, is the load it starts from)")
        # the core's rules of every option it takes (the budget's types, ranges, the profile's needs)
        with core.errors_at(core.Options(_FLAGS)):
            core.check_options(
                self.core_heuristics(),
                profile=self.pattern_profile,
                max_mass=self.core_max_mass,
                objective=self.objective,
                solver=self.solver,
                compat=self.compat,
                kg=self.kg,
                threads=self.threads,
                max_combinations=self.max_combinations,
                mu=self.mu,
                fmin=self.fmin,
                fmax=self.fmax,
                budget=self.budget,
                local_search=self.local_search,
            )

    @property
    def core_max_mass(self) -> core.MaxMass | None:
        """The ``max_mass`` argument of the core's evaluate."""
        return {"gravity": list(self.gravity), "cap_kg": self.max_mass_cap} if self.max_mass else None

    @property
    def core_budget(self) -> dict[str, Any]:
        """The budget options of the core's calls: the sets' and the local search's."""
        return {"budget": self.budget, "local_search": self.local_search}

    @property
    def bounds(self) -> dict[str, Any]:
        """What the options override in every grasp row: the bounds and the wrench."""
        return {"mu": self.mu, "fmin": self.fmin, "fmax": self.fmax, "wrench": self.wrench}

    def core_heuristics(self) -> list[core.HeuristicArg]:
        """The heuristics as the core's calls take them: a set's name, a learned heuristic's
        spec (its label and patterns); the core's rows and errors carry the labels."""
        return [self.core_heuristic(k) for k in range(len(self.heuristics))]

    def core_heuristic(self, position: int) -> core.HeuristicArg:
        """The heuristic at ``position`` as the core's calls take it."""
        by_label = {x.label: x for x in self.learned}
        h = self.heuristics[position]
        return by_label[h].core() if h in by_label else h  # type: ignore[return-value]

    def replaced(self, **changes: Any) -> Settings:
        """These settings with ``changes`` (validated again; learned heuristics kept)."""
        import dataclasses

        by_label = {x.label: x for x in self.learned}
        # the heuristics given again as names and files (checked again, as any given value)
        given: dict[str, Any] = {"heuristics": [by_label.get(h, h) for h in self.heuristics], "learned": ()}
        return dataclasses.replace(self, **given, **changes)

    @property
    def whole_pairs(self) -> bool:
        """Whether each (grasp, heuristic) pair must run in one core call: a budget, the local
        search, the pattern profile and the max-mass search are not split into index ranges."""
        return self.budget is not None or self.local_search is not None or self.pattern_profile or self.max_mass

    def label(self, position: int) -> str:
        """The results' heuristic name of the heuristic at ``position``."""
        return self.heuristics[position]


def _load(wrench: Sequence[float] | None, mass: float | None, gravity: Sequence[float]) -> tuple[float, ...] | None:
    """The wrench that replaces every grasp's: ``--wrench`` as given, or the weight of
    ``--mass`` under ``--gravity`` (the core's formula, ``core.weight_wrench``); None keeps
    each row's own."""
    if wrench is not None and mass is not None:
        raise OptionError("--wrench", "give the load as --wrench or as --mass, not both")
    if wrench is not None:
        w = tuple(float(v) for v in wrench)
        if len(w) != 6 or not all(math.isfinite(v) for v in w):
            raise OptionError("--wrench", f"six finite numbers fx,fy,fz (N),mx,my,mz (N mm), got {','.join(map(str, wrench))}")
        if max(abs(v) for v in w) > MAX_MAGNITUDE:
            raise OptionError("--wrench", f"{max(abs(v) for v in w):g} is over the {MAX_MAGNITUDE:g} that any number of a grasp may be")
        return w
    g = tuple(float(v) for v in gravity)
    if len(g) != 3:
        raise OptionError("--gravity", f"three numbers gx,gy,gz (m/s²), got {len(g)}")
    if mass is None:
        return None
    with core.errors_at(core.Options({"mass_kg": "--mass", "gravity": "--gravity"}, default="--mass")):
        w = tuple(core.weight_wrench(mass, g))
    big = max((abs(v) for v in w), default=0.0)
    if not big <= MAX_MAGNITUDE:
        raise OptionError(
            "--mass",
            f"{mass:g} kg under --gravity {','.join(f'{v:g}' for v in g)} weighs {big:g} N, over the {MAX_MAGNITUDE:g} that any number of a grasp may be",
        )
    return w
