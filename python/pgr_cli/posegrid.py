"""``pgr grasp`` and ``pgr posegrid``: configs → the Rust core → Parquet tables, plus the grid's
plots. No numerical work here: grasp execution, PGR and the variations run in ``_core``."""

from __future__ import annotations

import logging
import os
from typing import Any, Callable, Optional

import numpy as np
import pyarrow as pa

from . import _core
from .config import GraspConfig, HandSpec, PosegridConfig
from .errors import InputError
from .io import checked_grasp
from .limits import DEFAULT_MAX_CELLS, DEFAULT_MAX_POSES, DEFAULT_MAX_SAMPLES
from .schema import GRASP_SCHEMA, Column

log = logging.getLogger("pgr")
_F64 = pa.float64()

GRID_COLUMNS: tuple[Column, ...] = (
    Column("x_mm", _F64, True, "", "mm", "object centre x of the cell"),
    Column("y_mm", _F64, True, "", "mm", "object centre y of the cell"),
    Column("z_mm", _F64, True, "", "mm", "object centre z of the cell"),
    Column("n_contacts", pa.int64(), True, "", "", "contacts of the grasp executed at the cell"),
    Column("pgr", _F64, True, "", "", "PGR of that grasp"),
    Column("best_states", pa.string(), True, "", "", "arg-max combination"),
    Column("pos_var_x_mm", _F64, True, "", "mm", "tolerated variation along x"),
    Column("pos_var_y_mm", _F64, True, "", "mm", "tolerated variation along y"),
    Column("pos_var_z_mm", _F64, True, "", "mm", "tolerated variation along z (0 for power grasps)"),
    Column("pos_var_mm", _F64, True, "", "mm", "PosVar = norm of the position variations"),
    Column("roll_var_rad", _F64, True, "", "rad", "tolerated roll variation"),
    Column("pitch_var_rad", _F64, True, "", "rad", "tolerated pitch variation"),
    Column("yaw_var_rad", _F64, True, "", "rad", "tolerated yaw variation"),
    Column("rot_var_rad", _F64, True, "", "rad", "RotVar = norm of the rotation variations"),
    Column("pgr_pose_var", _F64, True, "", "mm rad", "PGRPoseVar = PGR * PosVar * RotVar"),
    Column("seconds", _F64, True, "", "s", "wall time of the cell"),
)
GRID_SCHEMA = pa.schema([c.field() for c in GRID_COLUMNS])


def _mat(a: np.ndarray) -> list:
    return np.asarray(a, dtype=np.float64).tolist()


def execute(hand: HandSpec, objects: list[dict[str, Any]], reference_quirks: bool = True,
            mu: float = 0.8, fmin: float = 1.0, fmax: float = 30.0) -> list[dict[str, Any]]:
    """Close the hand on each object (``_core.execute_grasps``)."""
    return _core.execute_grasps(hand.core(), objects, hand.closing_core(reference_quirks), mu, fmin, fmax)


def _grasp_row(gid: str, run: dict[str, Any], nq: int, nz: int, cfg: GraspConfig, source: str) -> dict[str, Any]:
    nc = len(run["points"])
    return {
        "grasp_id": gid,
        "points": _mat(run["points"]),
        "normals": _mat(run["normals"]),
        "center": _mat(run["center"]),
        "jacobian": _mat(run["jacobian"]),
        "synergy": _mat(run["synergy"]),
        "kq": np.eye(nq).tolist(),
        "kz": np.eye(nz).tolist(),
        "kc": np.ones(nc).tolist(),
        "mu": cfg.mu,
        "fmin": cfg.fmin,
        "fmax": cfg.fmax,
        "finger": run["finger"].tolist(),
        "link": run["link"].tolist(),
        "alpha": run["alpha"].tolist(),
        "source": source,
    }


# contact-grasp fields of the core -> the key of a contact_grasps entry that holds them
_CONTACT_KEYS = {"contacts": "contacts", "points": "contacts", "center": "center", "normals": "normals"}


def _contact_loc(index: int, field: str | None) -> tuple:
    key = _CONTACT_KEYS.get(field or "")
    return ("contact_grasps", index) + ((key,) if key else ())


def _checked_row(cfg: GraspConfig, loc: tuple, row: dict[str, Any]) -> dict[str, Any]:
    """``row`` after the very check ``pgr evaluate`` makes of every grasp-file row
    (``io.checked_grasp``): what ``pgr grasp`` writes, ``pgr evaluate`` accepts."""
    try:
        _, warnings = checked_grasp(row)
    except InputError as e:
        where = _contact_loc(loc[1], e.field) if loc[0] == "contact_grasps" else loc
        raise cfg.error(where, f"grasp '{row['grasp_id']}': field '{e.field}': {e.message}") from None
    for w in warnings:
        log.warning("%s", cfg.error(loc, f"grasp '{row['grasp_id']}': {w}"))
    return row


def _contact_rows(cfg: GraspConfig, hand: HandSpec) -> list[tuple[str, dict[str, Any], str]]:
    """(id, run, source) of the contact grasps of a config (``_core.contact_grasps``)."""
    motors = cfg.motors if cfg.motors is not None else (hand.closing.start or [0.0] * len(hand.motors))
    if len(motors) != len(hand.motors):
        raise cfg.error(("motors",), f"needs {len(hand.motors)} motor angles, one per motor ({', '.join(hand.motors)})")
    grasps = []
    for g in cfg.contact_grasps:
        d: dict[str, Any] = {"contacts": np.array(g.contacts, dtype=np.float64).reshape(-1, 3)}
        if g.center is not None:
            d["center"] = np.array(g.center, dtype=np.float64)
        if g.normals is not None:
            d["normals"] = np.array(g.normals, dtype=np.float64)
        grasps.append(d)
    try:
        runs = _core.contact_grasps(hand.core(), np.array(motors, dtype=np.float64), grasps, cfg.mu, cfg.fmin, cfg.fmax)
    except _core.GraspInputError as e:
        raise cfg.error(_contact_loc(e.index, e.field), f"grasp '{cfg.contact_grasps[e.index].id}': {e.message}") from None
    pose = "({})".format(", ".join(f"{m:g}" for m in motors))
    return [(g.id, run, f"pgr grasp: {hand.name} hand at motors {pose}, contacts given") for g, run in zip(cfg.contact_grasps, runs)]


def grasp_table(cfg: GraspConfig, hand: HandSpec, max_poses: int = DEFAULT_MAX_POSES) -> pa.Table:
    """Execute every pose of a ``pgr grasp`` config (or build its contact grasps); rows in the
    grasp schema, each checked as ``pgr evaluate`` checks it."""
    cfg.check_limits(max_poses)
    nq = 1 + sum(len(f.joints) for f in hand.fingers)
    if cfg.contact_grasps is not None:
        rows = [_checked_row(cfg, ("contact_grasps", i), _grasp_row(gid, run, nq, len(hand.motors), cfg, src))
                for i, (gid, run, src) in enumerate(_contact_rows(cfg, hand))]
        return pa.Table.from_pylist(rows, schema=GRASP_SCHEMA)
    objects = [(p.object or cfg.object).core(p.center, p.rpy_deg) for p in cfg.poses]
    runs = execute(hand, objects, cfg.reference_quirks, cfg.mu, cfg.fmin, cfg.fmax)
    rows = []
    for i, (pose, run) in enumerate(zip(cfg.poses, runs)):
        nc = len(run["points"])
        if nc == 0:
            raise cfg.error(("poses", i), f"pose '{pose.id}': the hand closed without touching the object")
        obj = pose.object or cfg.object
        src = "pgr grasp: {} hand closed on a {} at ({:g}, {:g}, {:g}) mm, rpy ({:g}, {:g}, {:g}) deg".format(
            hand.name, obj.type, *pose.center, *pose.rpy_deg)
        rows.append(_checked_row(cfg, ("poses", i), _grasp_row(pose.id, run, nq, len(hand.motors), cfg, src)))
    return pa.Table.from_pylist(rows, schema=GRASP_SCHEMA)


def grid_table(cfg: PosegridConfig, hand: HandSpec, threads: int = 0,
               progress: Optional[Callable[[int, int], None]] = None,
               max_cells: int = DEFAULT_MAX_CELLS, max_samples: int = DEFAULT_MAX_SAMPLES) -> pa.Table:
    """Run the pose-variation study of a ``pgr posegrid`` config (sizes checked first)."""
    cfg.check_limits(max_cells, max_samples)
    cols = _core.posegrid(
        hand.core(),
        cfg.object.core(),
        cfg.centers(),
        hand.closing_core(cfg.reference_quirks),
        cfg.variation_core(),
        heuristic=cfg.heuristic,
        objective=cfg.objective,
        compat=cfg.compat is not None,
        mu=cfg.mu,
        fmin=cfg.fmin,
        fmax=cfg.fmax,
        threads=threads,
        progress=progress,
    )
    return pa.table({c.name: cols[c.name] for c in GRID_COLUMNS}, schema=GRID_SCHEMA)


def best_rows(grid: pa.Table) -> dict[str, dict[str, Any]]:
    """The best cell by PGR and by PGRPoseVar (first on ties, NaN never wins)."""
    out = {}
    for col in ("pgr", "pgr_pose_var"):
        v = np.nan_to_num(grid[col].to_numpy(), nan=-np.inf)
        out[col] = grid.slice(int(np.argmax(v)), 1).to_pylist()[0]
    return out


# --- plots ------------------------------------------------------------------------------------

PLOT_FILES = ("pgr_pose_var.png", "pgr.png", "pos_var.png", "rot_var.png", "grasp3d.png")


def _heatmap(plt, grid: pa.Table, col: str, title: str, unit: str, path: str) -> None:
    from .plots import _save

    xs, ys = np.unique(grid["x_mm"].to_numpy()), np.unique(grid["y_mm"].to_numpy())
    z = np.full((len(ys), len(xs)), np.nan)
    for x, y, v in zip(grid["x_mm"].to_numpy(), grid["y_mm"].to_numpy(), grid[col].to_numpy()):
        z[np.searchsorted(ys, y), np.searchsorted(xs, x)] = v
    fig, ax = plt.subplots(figsize=(6, 4.5))
    im = ax.pcolormesh(_edges(xs), _edges(ys), z, cmap="viridis", shading="flat")
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            if np.isfinite(z[i, j]):
                ax.text(x, y, f"{z[i, j]:.3g}" if abs(z[i, j]) >= 0.01 else "0", ha="center", va="center", fontsize=6, color="w")
    fig.colorbar(im, ax=ax, label=f"{title} ({unit})" if unit else title)
    ax.set_xlabel("object x (mm)")
    ax.set_ylabel("object y (mm)")
    ax.set_title(title)
    _save(fig, path)
    plt.close(fig)


def _edges(v: np.ndarray) -> np.ndarray:
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _cube_faces(dims, center, rpy_rad):
    from itertools import product

    cr, sr = np.cos(rpy_rad), np.sin(rpy_rad)
    rx = np.array([[1, 0, 0], [0, cr[0], -sr[0]], [0, sr[0], cr[0]]])
    ry = np.array([[cr[1], 0, sr[1]], [0, 1, 0], [-sr[1], 0, cr[1]]])
    rz = np.array([[cr[2], -sr[2], 0], [sr[2], cr[2], 0], [0, 0, 1]])
    r = rx @ ry @ rz
    h = np.asarray(dims) / 2
    corners = {s: r @ (np.array(s) * h) + center for s in product((-1, 1), repeat=3)}
    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            quad = [s for s in product((-1, 1), repeat=3) if s[axis] == sign]
            quad = [quad[0], quad[1], quad[3], quad[2]]
            faces.append([corners[s] for s in quad])
    return faces


def grasp_picture(plt, hand: HandSpec, obj: dict[str, Any], run: dict[str, Any], title: str, path: str) -> None:
    """3D picture of one executed grasp: hand links, object, contacts and normals."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from .plots import _save

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    for f, origins in enumerate(run["origins"]):
        o = np.vstack([[0.0, 0.0, 0.0], origins])  # palm (world origin) to the base, then the links
        ax.plot(o[:, 0], o[:, 1], o[:, 2], "-o", color=f"C{f}", ms=3, lw=2, label=hand.fingers[f].name)
    center = np.asarray(obj["center"], dtype=float)
    if obj["type"] == "cube":
        ax.add_collection3d(Poly3DCollection(_cube_faces(obj["dims"], center, np.asarray(obj["rpy"])),
                                             alpha=0.15, facecolor="C7", edgecolor="k", lw=0.5))
    else:
        u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
        r = obj["radius"]
        if obj["type"] == "sphere":
            xyz = (r * np.cos(u) * np.sin(v), r * np.sin(u) * np.sin(v), r * np.cos(v))
        else:
            hgt = obj["height"]
            xyz = (r * np.cos(u), r * np.sin(u), hgt * (v / np.pi - 0.5))
        ax.plot_wireframe(xyz[0] + center[0], xyz[1] + center[1], xyz[2] + center[2], color="C7", lw=0.3)
    p, n = np.asarray(run["points"]), np.asarray(run["normals"])
    if len(p):
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], color="r", s=25, label="contacts")
        ax.quiver(p[:, 0], p[:, 1], p[:, 2], n[:, 0], n[:, 1], n[:, 2], length=15, color="r", lw=1)
    pts = np.vstack([np.vstack(run["origins"]), center[None, :], np.zeros((1, 3))])
    lo, hi = pts.min(axis=0) - 20, pts.max(axis=0) + 20
    span = (hi - lo).max() / 2
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=7)
    _save(fig, path)
    plt.close(fig)


def write_grid_plots(cfg: PosegridConfig, hand: HandSpec, grid: pa.Table, folder: str | os.PathLike[str]) -> list[str]:
    """The seed's Figs. 4-7 (heatmaps) and a 3D picture of the chosen cell's grasp."""
    from .plots import _pyplot

    plt = _pyplot()
    paths = [os.path.join(folder, name) for name in PLOT_FILES]
    specs = (("pgr_pose_var", "PGRPoseVar", "mm rad"), ("pgr", "PGR", ""), ("pos_var_mm", "position variation", "mm"),
             ("rot_var_rad", "rotation variation", "rad"))
    for (col, title, unit), path in zip(specs, paths):
        _heatmap(plt, grid, col, title, unit, path)
    if cfg.plot_cell is not None:
        x, y = cfg.plot_cell
    else:
        best = best_rows(grid)["pgr_pose_var"]
        x, y = best["x_mm"], best["y_mm"]
    obj = cfg.object.core((x, y, cfg.grid.z))
    run = execute(hand, [obj], cfg.reference_quirks, cfg.mu, cfg.fmin, cfg.fmax)[0]
    grasp_picture(plt, hand, obj, run, f"grasp at ({x:g}, {y:g}, {cfg.grid.z:g}) mm", paths[-1])
    return paths
