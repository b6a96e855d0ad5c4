"""PGR: Potential Grasp Robustness of robot grasps (Python front of a Rust core).

Python API::

    import pgr_cli
    results = pgr_cli.evaluate("grasps.parquet", heuristic=["bf", "h4"])  # -> pyarrow.Table
"""

from importlib.metadata import PackageNotFoundError, version as _version

from .api import Settings, evaluate, iter_evaluate
from .compare import compare
from .errors import InputError, OptionError, PgrError
from .io import read_grasps
from .schema import GRASP_SCHEMA, RESULTS_SCHEMA, row_to_grasp

try:
    __version__ = _version("pgr")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "GRASP_SCHEMA",
    "RESULTS_SCHEMA",
    "InputError",
    "OptionError",
    "PgrError",
    "Settings",
    "compare",
    "evaluate",
    "iter_evaluate",
    "read_grasps",
    "row_to_grasp",
]
