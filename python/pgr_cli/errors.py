"""User-facing errors: one line each, mapped to exit code 2 by the CLI."""

from __future__ import annotations

import os


class PgrError(Exception):
    """Base of the errors caused by the user's input or options (exit code 2)."""

    exit_code = 2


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
    ) -> None:
        self.file = None if file is None else os.fspath(file)
        self.row = row
        self.field = field
        self.grasp_id = grasp_id
        self.message = message
        super().__init__(str(self))

    def located(self, file: str | os.PathLike[str] | None, row: int | None = None, grasp_id: str | None = None) -> "InputError":
        """The same error, placed in ``file`` (and ``row``/``grasp_id``)."""
        return InputError(file, self.message, row=row, field=self.field, grasp_id=grasp_id)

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


class OptionError(PgrError):
    """An option value that is out of range, e.g. ``--mu 0``."""

    def __init__(self, option: str, message: str) -> None:
        self.option = option
        self.message = message
        super().__init__(f"option {option}: {message}")


class EvaluationFailed(PgrError):
    """Some (grasp, heuristic) pairs failed inside the core; their rows carry an ``error``
    (exit code 1, after the results file has been written)."""

    exit_code = 1
