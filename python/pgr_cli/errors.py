"""User-facing errors: one line each, mapped to exit code 2 by the CLI; each has an error
``code`` and a location (:meth:`PgrError.details`, what ``pgr --error-format json`` prints)."""

from __future__ import annotations

import os
import signal
import sys


class PgrError(Exception):
    """Base of the errors caused by the user's input or options (exit code 2)."""

    exit_code = 2
    code = "error"

    def details(self) -> dict[str, object]:
        """The error as a record for tools: ``code``, where it is (the keys that apply of
        ``file``, ``line``, ``loc``, ``row``, ``grasp_id``, ``field``, ``option``), ``message``
        (without the location) and ``text`` (the one line the CLI prints)."""
        return {"code": self.code, "message": getattr(self, "message", str(self)), "text": " ".join(str(self).split())}


class InputError(PgrError):
    """Bad input data, located as precisely as known.

    ``str()`` gives one line, e.g.
    ``grasps.parquet: row 3 (grasp 'Cube1'): field 'normals': normal 2 has length 0.01 (< 0.5)``.
    ``row`` is 0-based, as in the file.
    """

    def __init__(
        self,
        file: str | os.PathLike[str] | None,
        message: str,
        *,
        row: int | None = None,
        field: str | None = None,
        grasp_id: str | None = None,
        code: str = "input",
        line: int | None = None,
        loc: tuple | None = None,
        detail: str | None = None,
    ) -> None:
        self.file = None if file is None else os.fspath(file)
        self.row = row
        self.field = field
        self.grasp_id = grasp_id
        self.message = message
        self.code = code
        self.line = line  # a YAML file's line (the message starts with it)
        self.loc = loc  # a YAML file's key path (the message names it)
        self.detail = message if detail is None else detail  # the message without line and key
        super().__init__(str(self))

    def __reduce__(self):  # picklable (an error raised on a Dask worker reaches the client whole)
        return _input_error, (self.file, self.message, self.row, self.field, self.grasp_id, self.code, self.line, self.loc, self.detail)

    def located(self, file: str | os.PathLike[str] | None, row: int | None = None, grasp_id: str | None = None) -> InputError:
        """The same error, placed in ``file`` (and ``row``/``grasp_id``)."""
        return InputError(file, self.message, row=row, field=self.field, grasp_id=grasp_id, code=self.code, line=self.line, loc=self.loc, detail=self.detail)

    def details(self) -> dict[str, object]:
        where = {"file": self.file, "line": self.line, "loc": None if self.loc is None else list(self.loc), "row": self.row}
        where |= {"grasp_id": self.grasp_id, "field": self.field}
        return {**super().details(), "message": self.detail, **{k: v for k, v in where.items() if v is not None}}

    def __str__(self) -> str:
        parts = []
        if self.file is not None:
            parts.append(self.file)
        if self.row is not None:
            where = f"row {self.row}"
            if self.grasp_id is not None:
                where += f" (grasp {self.grasp_id!r})"
            parts.append(where)
        if self.field is not None:
            parts.append(f"field {self.field!r}")
        parts.append(" ".join(self.message.split()))  # always a single line
        return ": ".join(parts)


def _input_error(
    file: str | None,
    message: str,
    row: int | None,
    field: str | None,
    grasp_id: str | None,
    code: str = "input",
    line: int | None = None,
    loc: tuple | None = None,
    detail: str | None = None,
) -> InputError:
    return InputError(file, message, row=row, field=field, grasp_id=grasp_id, code=code, line=line, loc=loc, detail=detail)


class OptionError(PgrError):
    """An option value that is out of range, e.g. ``--mu 0``."""

    code = "option"

    def __init__(self, option: str, message: str) -> None:
        self.option = option
        self.message = message
        super().__init__(f"option {option}: {message}")

    def __reduce__(self):
        return OptionError, (self.option, self.message)

    def details(self) -> dict[str, object]:
        return {**super().details(), "option": self.option}


class OutputError(PgrError):
    """An output that could not be written, e.g. ``results.parquet: cannot write (No space left on device)``."""

    code = "output"

    def __init__(self, file: str | os.PathLike[str], message: str) -> None:
        self.file = os.fspath(file)
        self.message = message
        super().__init__(f"{self.file}: {' '.join(message.split())}")

    def details(self) -> dict[str, object]:
        return {**super().details(), "file": self.file}


class EvaluationFailed(PgrError):
    """Some (grasp, heuristic) pairs failed inside the core; their rows carry an ``error``
    (exit code 1, after the results file has been written)."""

    exit_code = 1
    code = "evaluation_failed"


# --- signals --------------------------------------------------------------------------------------

STOP_SIGNALS: dict[int, str] = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}


class Stopped(BaseException):
    """SIGINT or SIGTERM, raised from the signal handler: outputs are cleaned up as the exception
    unwinds (a BaseException, so no ``except Exception`` swallows it, and unlike
    KeyboardInterrupt no library turns it into something else)."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        self.signum = signum
        super().__init__(STOP_SIGNALS.get(signum, "stopped"))

    @property
    def exit_code(self) -> int:
        return 128 + int(self.signum)


_raised: list[int] = []  # the stop signals of this run whose Stopped was raised


def _raise_stopped(signum: int, frame: object) -> None:
    _raised.append(signum)
    raise Stopped(signum)


def raise_lost_stop() -> None:
    """Raise Stopped again for a signal whose Stopped was raised but lost, until the stop is
    reported (:func:`report_stop`). CPython drops the exception of a signal handler that runs
    inside ``compile()`` (a module imported without its ``.pyc``, e.g. under
    PYTHONDONTWRITEBYTECODE) or inside a callback whose errors it only prints (a weakref
    callback of the import machinery, ``Exception ignored in ...``), and the run would go on.
    Checked when ``cli.run`` starts (a stop lost during the start-up imports), in the progress
    reports of the long calls (every 0.1 s) and before any output replaces its file."""
    if _raised:
        raise Stopped(_raised[0])


def _unraisable(hook: object) -> object:
    """``sys.unraisablehook`` that keeps quiet about a Stopped CPython could not raise (it is
    pending in ``_raised`` and reported as the one line) and passes anything else on."""

    def quiet_about_stops(unraisable: object) -> None:
        if not isinstance(getattr(unraisable, "exc_value", None), Stopped):
            hook(unraisable)  # type: ignore[operator]

    quiet_about_stops.passes_to = hook  # type: ignore[attr-defined]
    return quiet_about_stops


def catch_stop_signals() -> dict[int, object]:
    """Make SIGINT and SIGTERM raise :class:`Stopped`; return the previous handlers (nothing
    is changed outside the main thread, or for a signal the parent set to be ignored). A stop
    already raised and not yet reported stays pending (``cli.run`` installs the handlers again
    after the program's start-up did). A Stopped that CPython drops inside a callback is not
    printed as ``Exception ignored in ...`` with a traceback: it stays pending and is reported
    as the one line (:func:`raise_lost_stop`)."""
    previous: dict[int, object] = {}
    for signum in STOP_SIGNALS:
        try:
            if signal.getsignal(signum) is not signal.SIG_IGN:
                previous[signum] = signal.signal(signum, _raise_stopped)
        except ValueError:  # not the main thread
            break
    if previous and not hasattr(sys.unraisablehook, "passes_to"):
        previous[_UNRAISABLE] = sys.unraisablehook
        sys.unraisablehook = _unraisable(sys.unraisablehook)  # type: ignore[assignment]
    return previous


_UNRAISABLE = 0  # the key of the previous sys.unraisablehook among the previous handlers


def restore_signals(previous: dict[int, object]) -> None:
    for signum, handler in previous.items():
        if signum == _UNRAISABLE:
            sys.unraisablehook = handler  # type: ignore[assignment]
        else:
            signal.signal(signum, handler)  # type: ignore[arg-type]


def report_stop(exc: BaseException) -> int:
    """Print ``pgr: interrupted`` / ``pgr: terminated`` for a Stopped (or KeyboardInterrupt)
    and return the exit code, 130 / 143. Further signals are ignored from here on."""
    for signum in STOP_SIGNALS:
        try:
            signal.signal(signum, signal.SIG_IGN)
        except ValueError:
            break
    _raised.clear()  # reported: the next run in this process starts clean
    stop = exc if isinstance(exc, Stopped) else Stopped(signal.SIGINT)
    sys.stderr.write(f"pgr: {stop}\n")
    return stop.exit_code
