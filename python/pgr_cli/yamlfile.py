"""YAML files with line numbers, for configs and hand files: the one loader (duplicate keys,
complex keys, recursive aliases and alias bombs, non-UTF-8 bytes and oversized files refused),
pydantic validation, and errors located at ``FILE: line N: key 'a.b.c': message`` (an
InputError, exit code 2). Also the base of every model (``Strict``) and the bounded field types.
"""

from __future__ import annotations

import codecs
import os
from typing import Annotated, Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .errors import InputError
from .limits import MAX_ALIAS_VALUES, MAX_YAML_BYTES
from .paths import check_input

Path3 = tuple[float, float, float]


# --- YAML with line numbers -------------------------------------------------------------------

_MAP_TAG, _SEQ_TAG = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"


class _YamlProblem(Exception):
    def __init__(self, line: int, message: str) -> None:
        super().__init__(f"line {line}: {message}")


class _Builder:
    """The Python value of a composed YAML node graph, with the line of every key path.

    PyYAML's SafeLoader parses (and constructs the scalars); the collections are built here,
    so that a duplicate key (refused, naming both lines), a non-scalar key, a collection that
    contains itself (a recursive alias) and an alias bomb (aliases repeating more than
    MAX_ALIAS_VALUES values) stop with one located line instead of silently or by exhaustion.
    """

    def __init__(self, loader: yaml.SafeLoader) -> None:
        self.loader = loader
        self.lines: dict[tuple, int] = {}
        self.seen: set[int] = set()  # nodes built at least once
        self.open: set[int] = set()  # collections being built (the current branch)
        self.built = 0  # values built, alias repeats included

    def build(self, node: yaml.Node, path: tuple = ()) -> Any:
        line = node.start_mark.line + 1
        self.lines.setdefault(path, line)
        self.built += 1
        self.seen.add(id(node))
        if self.built - len(self.seen) > MAX_ALIAS_VALUES:
            raise _YamlProblem(line, f"aliases repeat more than {MAX_ALIAS_VALUES:,} values (an alias bomb?); refused")
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node)
        if id(node) in self.open:
            raise _YamlProblem(line, "recursive alias: a list or mapping contains itself")
        if node.tag not in (_MAP_TAG, _SEQ_TAG):
            raise _YamlProblem(line, f"tag {node.tag!r} is not supported here")
        self.open.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return [self.build(v, path + (i,)) for i, v in enumerate(node.value)]
            out: dict[Any, Any] = {}
            first: dict[Any, int] = {}
            for k, v in node.value:
                key_line = k.start_mark.line + 1
                if not isinstance(k, yaml.ScalarNode):
                    raise _YamlProblem(key_line, "a key must be a plain value (a name or a number), not a list or mapping")
                key = self.scalar(k)
                if key in first:
                    raise _YamlProblem(key_line, f"key {key!r} is repeated (first at line {first[key]})")
                first[key] = key_line
                self.lines[path + (key,)] = key_line
                out[key] = self.build(v, path + (key,))
            return out
        finally:
            self.open.discard(id(node))

    def scalar(self, node: yaml.ScalarNode) -> Any:
        try:
            return self.loader.construct_object(node, deep=True)
        except (ValueError, OverflowError) as e:  # e.g. the date 2001-13-01
            raise _YamlProblem(node.start_mark.line + 1, f"cannot read the value {node.value!r}: {e}") from None


def read_text(path: str | os.PathLike[str]) -> str:
    check_input(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_YAML_BYTES + 1)
    except OSError as e:
        raise InputError(path, f"cannot read: {e.strerror or e}") from None
    if len(data) > MAX_YAML_BYTES:
        raise InputError(path, f"larger than {MAX_YAML_BYTES // 2**20} MiB: refused (not a config or hand file?)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        utf16 = data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE))
        hint = "the file is UTF-16: save it as UTF-8" if utf16 else "save the file as UTF-8"
        raise InputError(path, f"line {line}: not UTF-8 text (byte 0x{data[e.start]:02x}); {hint}") from None


def _yaml_problem(e: yaml.YAMLError, text: str) -> str:
    mark = getattr(e, "problem_mark", None)
    if mark is not None:
        context, where = getattr(e, "context", None), getattr(e, "context_mark", None)
        if context and where is not None:
            context += f" (line {where.line + 1})"
        problem = ", ".join(p for p in (context, getattr(e, "problem", None)) if p) or str(e)
        return f"line {mark.line + 1}: not valid YAML: {problem}"
    if isinstance(e, yaml.reader.ReaderError):
        line = text.count("\n", 0, e.position) + 1
        return f"line {line}: character {e.character:#06x} is not allowed in YAML"
    return f"not valid YAML: {e}"


def load_yaml(path: str | os.PathLike[str]) -> tuple[Any, dict[tuple, int]]:
    """The document of ``path`` and the line of every key path in it (InputError otherwise)."""
    text = read_text(path)
    loader = None
    try:
        loader = yaml.SafeLoader(text)
        node = loader.get_single_node()
        if node is None:
            raise InputError(path, "line 1: the file is empty")
        builder = _Builder(loader)
        return builder.build(node), builder.lines
    except yaml.YAMLError as e:
        raise InputError(path, _yaml_problem(e, text)) from None
    except _YamlProblem as e:
        raise InputError(path, str(e)) from None
    except RecursionError:
        raise InputError(path, "lists or mappings nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()


def config_error(file: str | os.PathLike[str], lines: dict[tuple, int], loc: tuple, message: str) -> InputError:
    prefix = tuple(loc)
    while prefix and prefix not in lines:
        prefix = prefix[:-1]
    line = lines.get(prefix, 1)
    key = ".".join(str(k) for k in loc) or "(document)"
    return InputError(file, f"line {line}: key {key!r}: {message}", line=line, loc=tuple(loc), detail=message)


def validate_file(model: type[BaseModel], file: str | os.PathLike[str]) -> tuple[Any, dict[tuple, int]]:
    data, lines = load_yaml(file)
    try:
        return model.model_validate(data), lines
    except ValidationError as e:
        err = e.errors()[0]
        loc = tuple(k for k in err["loc"] if not (isinstance(k, str) and k.startswith(("function-", "tagged-union"))))
        msg = err["msg"].removeprefix("Value error, ")
        raise config_error(file, lines, loc, msg) from None


MAX_INT = 2**31 - 1  # every integer key is bounded (the core takes 32-bit counts and labels)
Count = Annotated[int, Field(ge=1, le=MAX_INT)]
Label = Annotated[int, Field(ge=0, le=MAX_INT)]
Alpha = Annotated[float, Field(ge=0, le=1, description="fraction of a link in [0, 1]; SPEC §11 puts contacts at 0, a link's start")]


class Strict(BaseModel):
    """Base of every config and hand-file model: unknown keys are refused, and so is a
    non-finite number (.nan, .inf) in any float, at any depth."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
