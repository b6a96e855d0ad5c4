"""The one door to pgr's Rust core (``pgr_cli._core``, typed by ``_core.pyi``): the other
modules call the core through the names here, and here alone are the core's errors turned into
pgr's located errors.

The core locates an error by its input (``grasp``, ``object``, ``hand``, ``closing``,
``variation``, ``centers``, ``options``), the input's position in the call, the item inside it
(``("joint", 2, 1)``) and the field; only the caller knows where that input came from (a row of
a grasp file, a key of a config or hand file, an option). A call is made inside
:func:`errors_at` with a *place*, which maps each core error to the pgr error that names that
file, row, key or option::

    with core.errors_at(core.GraspRows(label, batch, settings.label)):
        core.evaluate(...)

The core's messages carry no position; :func:`text` puts the item in front of the message.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

from ._core import (
    CombinationLimitError,
    InternalError,
    check_grasp,
    check_options,
    check_posegrid,
    combination_basis,
    combination_quality,
    contact_grasps,
    count_combinations,
    defaults,
    evaluate,
    execute_grasps,
    hand_info,
    hand_jacobian,
    link_points,
    list_combinations,
    merge_ranges,
    names,
    pattern_fit,
    plan_combinations,
    pose_noise,
    posegrid,
    rank_combinations,
    search_range,
    version,
    weight_wrench,
)
from ._core import InputError as CoreInputError
from .errors import InputError, OptionError, PgrError
from .limits import MAX_COUNT

if TYPE_CHECKING:  # the stub's types of the core's dicts (they exist for the checker only)
    from ._core import AnyHand as AnyHand
    from ._core import ClosingDict as ClosingDict
    from ._core import ContactGraspDict as ContactGraspDict
    from ._core import EvaluateColumns as EvaluateColumns
    from ._core import ExecutionDict as ExecutionDict
    from ._core import FingerDictLinear as FingerDictLinear
    from ._core import HandInfo as HandInfo
    from ._core import HeuristicArg as HeuristicArg
    from ._core import HeuristicSpec as HeuristicSpec
    from ._core import MaxMass as MaxMass
    from ._core import MergedRanges as MergedRanges
    from ._core import NoiseDict as NoiseDict
    from ._core import ObjectDict as ObjectDict
    from ._core import TreeDict as TreeDict
    from ._core import UrdfHandDict as UrdfHandDict
    from ._core import WeightDict as WeightDict

__all__ = [
    "CombinationLimitError",
    "CoreInputError",
    "InternalError",
    "check_grasp",
    "check_options",
    "check_posegrid",
    "combination_basis",
    "combination_quality",
    "contact_grasps",
    "count_combinations",
    "defaults",
    "evaluate",
    "execute_grasps",
    "hand_info",
    "hand_jacobian",
    "link_points",
    "list_combinations",
    "merge_ranges",
    "names",
    "pattern_fit",
    "plan_combinations",
    "pose_noise",
    "posegrid",
    "rank_combinations",
    "search_range",
    "version",
    "weight_wrench",
]


def text(e: CoreInputError) -> str:
    """The core error's message with its item in front (``finger 2 joint 1: ...``)."""
    return f"{e.item}: {e.message}" if e.item else e.message


def option_flag(field: str) -> str:
    """The command-line flag of a core option (``max_combinations`` → ``--max-combinations``)."""
    return "--" + field.replace("_", "-")


class Place(Protocol):
    """Where the inputs of a core call came from: the pgr error of each core error."""

    def input_error(self, e: CoreInputError) -> PgrError: ...

    def limit_error(self, e: CombinationLimitError) -> PgrError: ...


@contextlib.contextmanager
def errors_at(place: Place) -> Iterator[None]:
    """Run a core call; raise its input and combination-limit errors as ``place`` locates them."""
    try:
        yield
    except CoreInputError as e:
        raise place.input_error(e) from None
    except CombinationLimitError as e:
        raise place.limit_error(e) from None


def _limit_message(e: CombinationLimitError, heuristic: str) -> str:
    shown = f"at least {e.count}" if e.count >= MAX_COUNT else str(e.count)
    return f"{heuristic} needs {shown} combinations, over --max-combinations {e.limit}; raise the option to run it"


class Options:
    """Every input of the call is an option: the error names the flag of its field (``flags``,
    else ``default``, else the field's own flag)."""

    def __init__(self, flags: Mapping[str, str] | None = None, default: str | None = None) -> None:
        self.flags, self.default = dict(flags or {}), default

    def input_error(self, e: CoreInputError) -> PgrError:
        return OptionError(self.flags.get(e.field) or self.default or option_flag(e.field), text(e))

    def limit_error(self, e: CombinationLimitError) -> PgrError:
        return OptionError("--max-combinations", _limit_message(e, e.heuristic))


class Field:
    """One grasp whose place the caller adds (:meth:`pgr_cli.errors.InputError.located`)."""

    def input_error(self, e: CoreInputError) -> PgrError:
        return InputError(None, text(e), field=e.field)

    def limit_error(self, e: CombinationLimitError) -> PgrError:
        return InputError(None, _limit_message(e, e.heuristic))


class FileField:
    """Every input of the call comes from one field of one file; ``prefix`` opens the message."""

    def __init__(self, file: str, field: str, prefix: str = "") -> None:
        self.file, self.field, self.prefix = file, field, prefix

    def input_error(self, e: CoreInputError) -> PgrError:
        return InputError(self.file, self.prefix + text(e), field=self.field)

    def limit_error(self, e: CombinationLimitError) -> PgrError:
        return InputError(self.file, self.prefix + _limit_message(e, e.heuristic), field=self.field)


class GraspRows:
    """The grasps of a call are rows of the grasp file ``label``: ``batch`` holds each one's
    (row, grasp id, grasp); ``heuristic(position)`` names the call's heuristics in messages."""

    def __init__(self, label: str, batch: Sequence[tuple[int, str, Any]], heuristic: Callable[[int], str]) -> None:
        self.label, self.batch, self.heuristic = label, batch, heuristic

    def input_error(self, e: CoreInputError) -> PgrError:
        if e.input == "options":
            return OptionError(option_flag(e.field), text(e))
        row, gid = (self.batch[e.index][0], self.batch[e.index][1]) if e.index is not None else (None, None)
        return InputError(self.label, text(e), row=row, field=e.field, grasp_id=gid)

    def limit_error(self, e: CombinationLimitError) -> PgrError:
        row, gid, _ = self.batch[e.index]
        return InputError(self.label, _limit_message(e, self.heuristic(e.position)), row=row, grasp_id=gid, code="combination_limit")


def hand_key(e: CoreInputError) -> tuple:
    """The hand-file key of a core error about the hand or its closing options."""
    if e.input == "closing":
        return ("closing", e.field)
    where: tuple[Any, ...] = e.where_ or ()
    if where and where[0] == "joint":
        return ("fingers", where[1] - 1, "joints", where[2] - 1) + ((e.field,) if e.field in ("dh", "motor", "segments", "linear", "synergies") else ())
    if where and where[0] == "finger":
        return ("fingers", where[1] - 1) + ((e.field,) if e.field == "base" else ())
    if e.field in ("couplings", "origins") and where and where[0] == "urdf_joint":
        return (e.field, where[1])
    if e.field in ("link_radius", "tip") and where and where[0] == "urdf_link":
        return (e.field, where[1])
    keys = ("palm_origin", "motors", "fingers", "palm", "tips", "synergies", "fixed", "base", "origins", "couplings", "link_radius", "tip")
    return (e.field,) if e.field in keys else ()


class HandFile:
    """The hand of the call is a hand file (a :class:`pgr_cli.handfile.HandSpec`): an error of
    its model file (URDF, MJCF) names that file, any other the hand file's key."""

    def __init__(self, hand: Any) -> None:
        self.hand = hand

    def input_error(self, e: CoreInputError) -> PgrError:
        if e.field == "urdf":
            return InputError(self.hand.model_path(), text(e))
        key = ("synergies",) if e.field == "motors" and self.hand.synergies is not None else hand_key(e)
        return self.hand.error(key, text(e))

    def limit_error(self, e: CombinationLimitError) -> PgrError:
        return self.hand.error((), _limit_message(e, e.heuristic))


# contact-grasp fields of the core -> the key of a contact_grasps entry that holds them
_CONTACT_KEYS = {"contacts": "contacts", "points": "contacts", "center": "center", "normals": "normals"}


def contact_key(index: int, field: str | None) -> tuple:
    """The config key of a field of the ``index``-th contact grasp of a ``pgr grasp`` config."""
    key = _CONTACT_KEYS.get(field or "")
    return ("contact_grasps", index) + ((key,) if key else ())


class StudyConfig:
    """The inputs of a ``pgr grasp`` / ``pgr posegrid`` call come from its config ``cfg`` and
    the hand file ``hand``: the hand and its closing options at their key of the hand file; the
    k-th object at ``objects + (k,)`` (a pose list) or ``objects`` (posegrid's one object);
    the variation, the options (mu, fmin, fmax), a contact grasp (named by its id) and the
    grid at their config keys; threads and max_combinations at their flags."""

    def __init__(self, cfg: Any, hand: Any, objects: tuple = ("object",)) -> None:
        self.cfg, self.hand, self.objects = cfg, hand, objects

    def input_error(self, e: CoreInputError) -> PgrError:
        if e.input in ("hand", "closing"):
            return HandFile(self.hand).input_error(e)
        if e.input == "options" and e.field in ("threads", "max_combinations"):
            return OptionError(option_flag(e.field), text(e))
        if e.input == "grasp" and e.index is not None and getattr(self.cfg, "contact_grasps", None) is not None:
            return self.cfg.error(contact_key(e.index, e.field), f"grasp '{self.cfg.contact_grasps[e.index].id}': {text(e)}")
        key = {
            "object": self.objects + ((e.index,) if self.objects != ("object",) and e.index is not None else ()),
            "variation": ("variation", e.field),
            "options": (e.field,),
            "grasp": contact_key(e.index or 0, e.field),
            "centers": ("grid",),
        }.get(e.input, ())
        return self.cfg.error(key, text(e))

    def limit_error(self, e: CombinationLimitError) -> PgrError:
        return self.cfg.error(
            ("heuristic",),
            f"grid cell {e.index + 1}: {e.heuristic} needs {e.count} combinations, more than {e.limit} are evaluated; choose a heuristic with a smaller set",
        )
