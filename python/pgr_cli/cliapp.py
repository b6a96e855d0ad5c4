"""The ``pgr`` Typer application and its conventions: the app and its ``hand`` group, how a
command is registered (help from its docstring, examples as its epilog, the core's own
cancellation as a stop), the choices and help groups the commands share, and the options of
every command (``--version``, ``--quiet``, ``--no-progress``). The commands are in
:mod:`pgr_cli.cli` and :mod:`pgr_cli.cli_execution`."""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from enum import Enum
from typing import TYPE_CHECKING, Annotated, Any

import typer

from . import vocabulary
from .console import Output
from .errors import Stopped

app = typer.Typer(
    name="pgr",
    help="Potential Grasp Robustness (PGR) of robot grasps: brute force and heuristics.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
    rich_markup_mode="rich",
)


def examples(*lines: str) -> str:
    """A command's help epilog: example command lines."""
    return "[b]Examples[/b]\n\n" + "\n\n".join(f"  [cyan]{line}[/cyan]" for line in lines)


def command(name: str, *lines: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    def register(func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            try:
                return func(*args, **kwargs)
            except KeyboardInterrupt:  # the core's own cancellation; Typer would swallow it
                raise Stopped() from None

        paragraphs = [" ".join(p.split()) for p in inspect.cleandoc(func.__doc__ or "").split("\n\n")]
        short = paragraphs[0].split(". ")[0].rstrip(".")
        return app.command(name, help="\n\n".join(paragraphs), short_help=short, epilog=examples(*lines) if lines else None)(wrapper)

    return register


# The choices of the options, from the core's vocabulary (``pgr_cli.vocabulary``).
if TYPE_CHECKING:  # str enums (Enum(..., type=str), not StrEnum) whose members, the core's names, are known at run time only

    class Objective(str, Enum): ...  # noqa: UP042

    class Solver(str, Enum): ...  # noqa: UP042

    class Compat(str, Enum): ...  # noqa: UP042

else:
    Objective = Enum("Objective", [(n, n) for n in vocabulary.OBJECTIVES], type=str)
    Solver = Enum("Solver", [(n, n) for n in vocabulary.SOLVERS], type=str)
    Compat = Enum("Compat", [(n, n) for n in vocabulary.COMPAT], type=str)


class ErrorFormat(str, Enum):  # noqa: UP042 (a str enum, as the others)
    text = "text"
    json = "json"


# pgr learn's (pgr_cli.learn_choice.REST_STATES and pgr_cli.learn.CV_BY, kept here so the CLI loads without numpy)
class LearnRest(str, Enum):  # noqa: UP042
    detached = "detached"
    sliding = "sliding"
    sticking = "sticking"
    any = "any"


class CvBy(str, Enum):  # noqa: UP042
    grasp = "grasp"
    contacts = "contacts"


# option groups of the help
SETS, CONTACT, LOAD, RUN = "Combination sets and quality index", "Contact model", "Load on the object", "Output and run"
HEURISTIC_METAVAR = "NAME|FILE"
HEURISTIC_HELP = f"combination set: {', '.join(vocabulary.HEURISTICS)} or a heuristic file of pgr learn"


def combinations_option(help: str) -> Any:
    """An option that takes a number of combinations N or a fraction F of BF's (``parse_budget``)."""
    return typer.Option(metavar="F|N", help=help, rich_help_panel=SETS)


def split_heuristics(values: list[str]) -> list[str]:
    """``-H bf -H h4`` and ``-H bf,h4`` alike."""
    return [h.strip() for v in values for h in v.split(",") if h.strip()]


hand_app = typer.Typer(help="Hand files: what a hand is.", no_args_is_help=True, rich_markup_mode="rich")
app.add_typer(hand_app, name="hand")


def _version(value: bool) -> None:
    if value:
        from . import __version__, core

        typer.echo(f"pgr {__version__} (core {core.version()})")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[bool, typer.Option("--version", metavar="", callback=_version, is_eager=True, help="show the version and exit")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", metavar="", help="print only warnings and errors (no summary, no progress)")] = False,
    no_progress: Annotated[bool, typer.Option("--no-progress", metavar="", help="no progress bar (shown only on a terminal)")] = False,
    error_format: Annotated[
        ErrorFormat, typer.Option("--error-format", help="text: one 'pgr: error:' line; json: one JSON object (code, location, message, text) per error")
    ] = ErrorFormat.text,
) -> None:
    """Potential Grasp Robustness (PGR) of robot grasps: brute force and heuristics."""
    Output.quiet, Output.progress, Output.error_format = quiet, not no_progress, error_format.value
