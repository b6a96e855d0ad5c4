"""``pgr posegrid``: a grid config → the Rust core (locally or on a Dask cluster) → the grid
table, its best cells and the grasp of the picture. No numerical work here: grasp execution,
PGR and the variations run in ``_core``."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Optional

import numpy as np
import pyarrow as pa

from . import core
from .config import PosegridConfig
from .grasping import core_errors, execute
from .handfile import HandSpec
from .limits import DEFAULT_MAX_CELLS, DEFAULT_MAX_SAMPLES
from .schema import GRID_COLUMNS, GRID_SCHEMA


def grid_table(
    cfg: PosegridConfig,
    hand: HandSpec,
    threads: int = 0,
    progress: Optional[Callable[[int, int], None]] = None,
    max_cells: int = DEFAULT_MAX_CELLS,
    max_samples: int = DEFAULT_MAX_SAMPLES,
    client: Any = None,
) -> pa.Table:
    """Run the pose-variation study of a ``pgr posegrid`` config (sizes checked first); with a
    Dask ``client`` on its cluster (``pgr_cli.cluster.grid_on``: the same grid)."""
    cfg.check_limits(max_cells, max_samples)
    with core_errors(cfg, hand):
        study = {
            "hand": hand.core(),
            "object": cfg.object.core(),
            "closing": cfg.closing_core(hand),
            "variation": cfg.variation_core(),
            **cfg.scoring_core(),
            "noise": cfg.noise_core(),
        }
        cols: Mapping[str, Any]  # the grid's columns, of the core or gathered from the cluster
        if client is None:
            cols = core.posegrid(centers=cfg.centers(), threads=threads, progress=progress, **study)
        else:
            from .cluster import grid_on

            core.check_posegrid(threads=threads, **study)  # every check, before any unit
            cols = grid_on(client, {**study, "threads": threads or 1}, cfg.centers(), progress)
    n = len(cols["pgr"])
    return pa.table({c.name: cols.get(c.name, pa.nulls(n, c.type)) for c in GRID_COLUMNS}, schema=GRID_SCHEMA)


def best_rows(grid: pa.Table) -> dict[str, dict[str, Any]]:
    """The best cell by PGR, by PGRPoseVar and (with noise) by success probability (first on
    ties, NaN never wins)."""
    out = {}
    for col in ("pgr", "pgr_pose_var") + (("p_success",) if grid["p_success"].null_count < grid.num_rows else ()):
        v = np.nan_to_num(grid[col].to_numpy(), nan=-np.inf)
        out[col] = grid.slice(int(np.argmax(v)), 1).to_pylist()[0]
    return out


def cell_picture(cfg: PosegridConfig, hand: HandSpec, grid: pa.Table) -> tuple[list[str], core.ObjectDict, core.ExecutionDict, str]:
    """The grasp of the config's ``plot_cell`` (default: the best by PGRPoseVar), executed again
    for the 3D picture: (finger names, object dict, execution dict, title)."""
    if cfg.plot_cell is not None:
        x, y = cfg.plot_cell
    else:
        best = best_rows(grid)["pgr_pose_var"]
        x, y = best["x_mm"], best["y_mm"]
    obj = cfg.object.core((x, y, cfg.grid.z))
    run = execute(hand, [obj], cfg)[0]
    return hand.finger_names(), obj, run, f"grasp at ({x:g}, {y:g}, {cfg.grid.z:g}) mm"
