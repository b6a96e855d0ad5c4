"""PGR: Potential Grasp Robustness of robot grasps (Python front of a Rust core).

Python API::

    import pgr_cli
    results = pgr_cli.evaluate("grasps.parquet", heuristic=["bf", "h4"])  # -> pyarrow.Table

The names below are imported on first use, so that ``pgr`` starts (and installs its signal
handlers) before numpy and pyarrow are loaded.
"""

import sys
import types
from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    __version__: str  # given by __getattr__ on first use

_EXPORTS = {
    "GRASP_SCHEMA": "schema",
    "RESULTS_SCHEMA": "schema",
    "row_to_grasp": "schema",
    "InputError": "errors",
    "OptionError": "errors",
    "PgrError": "errors",
    "Settings": "api",
    "evaluate": "api",
    "iter_evaluate": "api",
    "compare": "compare",
    "read_grasps": "io",
}

__all__ = sorted(_EXPORTS)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pgr")
    except PackageNotFoundError:  # running from a source tree
        return "0+unknown"


def __getattr__(name: str) -> object:
    if name == "__version__":
        value = _version()
    elif name in _EXPORTS:
        value = getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS, "__version__"])


class _Package(types.ModuleType):
    def __setattr__(self, name: str, value: object) -> None:
        # Importing the submodule pgr_cli.compare binds it as the package attribute 'compare'
        # (an eager ``from .compare import compare`` used to bind the function over it): keep
        # the exported function instead.
        if name in _EXPORTS and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
