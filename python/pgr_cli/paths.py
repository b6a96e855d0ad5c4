"""Which files a run may read and which it may replace: the one place every command asks.

* :func:`check_input`: an input must be a regular file (a FIFO would block the read, a
  directory or a device is not data).
* :func:`check_output`: before any work, an output must be a regular file or a new name, must
  not be any input of the run (compared by identity, ``st_dev``/``st_ino``: the same file through
  a symlink or a hard link is refused too), and its folder must exist or be creatable, be a
  folder, be writable, and hold the name with the temporary suffix of :func:`temp_name`.
* :func:`make_folders`: the folders :func:`check_output` allowed to be created, created at write
  time only (the atomic writer of ``io.py`` removes them again when the write fails).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Mapping
from typing import Union

from .errors import InputError, OptionError

PathLike = Union[str, "os.PathLike[str]"]
Roles = Mapping[PathLike, str]  # path -> its role in the run, e.g. {"g.yaml": "the config"}

TEMP_MARK = ".tmp"  # temporary outputs are NAME.tmpXXXXXXXX, beside NAME
_TEMP_RANDOM_BYTES = 4  # 8 hex digits
_DEFAULT_NAME_MAX = 255
_DEFAULT_PATH_MAX = 4096


def temp_name(name: str) -> str:
    """The name of a fresh temporary file for the output ``name`` (same folder)."""
    return f"{name}{TEMP_MARK}{secrets.token_hex(_TEMP_RANDOM_BYTES)}"


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _stat(path: PathLike) -> os.stat_result | None:
    """``os.stat`` (symlinks followed), None when it cannot be had (no such file, a name too
    long...: what that means for an output is found out by the checks that follow)."""
    try:
        return os.stat(path)
    except (OSError, ValueError):
        return None


def check_input(path: PathLike) -> os.stat_result:
    """Refuse a missing or non-regular input (InputError naming it); return its stat."""
    label = os.fspath(path)
    try:
        st = os.stat(label)
    except (FileNotFoundError, NotADirectoryError):
        raise InputError(label, "no such file") from None
    except OSError as e:
        raise InputError(label, f"cannot read: {e.strerror or e}") from None
    except ValueError as e:  # a NUL byte in the name
        raise InputError(label, f"not a usable file name ({e})") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(label, f"is {_kind(st.st_mode)}, not a regular file")
    return st


def _same(a: PathLike, b: PathLike) -> bool:
    """The same file: by identity when both exist, else by resolved path (two new names)."""
    sa, sb = _stat(a), _stat(b)
    if sa is not None and sb is not None:
        return (sa.st_dev, sa.st_ino) == (sb.st_dev, sb.st_ino)
    return os.path.realpath(a) == os.path.realpath(b)


def _name_max(folder: str) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return _DEFAULT_NAME_MAX


def _path_max(folder: str) -> int:
    try:
        return os.pathconf(folder, "PC_PATH_MAX")
    except (OSError, ValueError):
        return _DEFAULT_PATH_MAX


def _existing_ancestor(folder: str) -> tuple[str, list[str]]:
    """The nearest existing ancestor of ``folder`` (itself included) and the names below it
    that do not exist yet, outermost first."""
    missing: list[str] = []
    while not os.path.lexists(folder):
        folder, name = os.path.split(folder)
        missing.insert(0, name)
    return folder, missing


def check_output(path: PathLike, inputs: Roles | None = None, option: str = "-o") -> None:
    """Refuse (OptionError naming ``option`` and the path) an output that cannot or must not
    be written; nothing is created. ``inputs``: every file the run reads, and the outputs
    checked before this one, with their roles (``{path: "the hand file"}``)."""
    label = os.fspath(path)

    def fail(message: str) -> None:
        raise OptionError(option, f"{label}: {message}")

    target = os.path.abspath(label)
    if not os.path.basename(target) or label.endswith(os.sep):
        fail("names a folder; give a file name")
    st = _stat(target)
    if st is not None and not stat.S_ISREG(st.st_mode):
        fail(f"is {_kind(st.st_mode)}; an output must be a regular file or a new name")
    for other, role in (inputs or {}).items():
        if _same(target, other):
            fail(f"is the same file as {role} {os.fspath(other)}; choose another output")
    folder, missing = _existing_ancestor(os.path.dirname(target))
    if not os.path.isdir(folder):
        fail(f"{folder} is not a directory" if os.path.exists(folder) else f"{folder} is a broken symbolic link")
    name_max = _name_max(folder)
    for name in missing:
        if len(os.fsencode(name)) > name_max:
            fail(f"a folder name of {len(os.fsencode(name))} bytes, over the file system's {name_max}")
    name_bytes, extra = os.fsencode(os.path.basename(target)), len(temp_name(""))
    path_max = _path_max(folder)
    if len(os.fsencode(target)) + extra >= path_max:
        fail(
            f"the path is {len(os.fsencode(target))} bytes (as an absolute path): with the {extra}-byte suffix of the temporary "
            f"file written first it reaches the system's limit of {path_max} on a path"
        )
    if len(name_bytes) + extra > name_max:
        fail(f"the name is {len(name_bytes)} bytes: with the {extra}-byte suffix of the temporary file written first it passes the file system's {name_max}")
    probe = os.path.join(folder, temp_name(os.path.basename(target) if not missing else ".pgr-probe"))
    try:
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
        os.unlink(probe)
    except OSError as e:
        fail(f"cannot write in {folder} ({e.strerror or e})")


def check_plots(folder: PathLike, names: tuple[str, ...], inputs: Roles, option: str = "--plots") -> list[str]:
    """:func:`check_output` for the files ``names`` of the plot folder; returns their paths."""
    label = os.fspath(folder)
    if os.path.lexists(label) and not os.path.isdir(label):
        st = _stat(label)
        kind = _kind(st.st_mode) if st is not None and not stat.S_ISREG(st.st_mode) else "a file"
        raise OptionError(option, f"{label}: is {kind}, not a folder")
    paths = [os.path.join(label, n) for n in names]
    for p in paths:
        check_output(p, inputs, option)
    return paths


def make_folders(folder: PathLike) -> list[str]:
    """Create ``folder`` and its missing parents; return the folders created, innermost first."""
    top, missing = _existing_ancestor(os.path.abspath(os.fspath(folder)))
    created: list[str] = []
    for name in missing:
        top = os.path.join(top, name)
        try:
            os.mkdir(top)
        except FileExistsError:  # made meanwhile by someone else: not ours to remove
            continue
        except OSError:
            remove_folders(created)
            raise
        created.insert(0, top)
    return created


def remove_folders(created: list[str]) -> None:
    """Remove the (empty) folders of :func:`make_folders`, innermost first."""
    for folder in created:
        with contextlib.suppress(OSError):
            os.rmdir(folder)
