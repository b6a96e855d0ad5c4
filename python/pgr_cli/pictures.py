"""The pictures of grasps in space (matplotlib, Agg): the pose grid's heatmaps and the 3D
picture of one cell's grasp (``pgr posegrid --plots``), and the hand in 3D (``pgr hand show
--plot``). The charts of results are :mod:`pgr_cli.plots`.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa

from .plots import pyplot, save_figure

if TYPE_CHECKING:
    from . import core

GRID_PLOT_FILES = ("pgr_pose_var.png", "pgr.png", "pos_var.png", "rot_var.png", "grasp3d.png")
NOISE_PLOT_FILE = "p_success.png"  # with pose noise


def heatmap(plt, grid: pa.Table, col: str, title: str, unit: str, path: str) -> None:
    """One value of a GRID table over the cells: ticks at the cells' centres, each cell's value
    written in it, the best cell outlined, cells without a value hatched and explained."""
    from matplotlib.patches import Rectangle

    xs, ys = np.unique(grid["x_mm"].to_numpy()), np.unique(grid["y_mm"].to_numpy())
    z = np.full((len(ys), len(xs)), np.nan)
    values = np.asarray(grid[col].to_numpy(zero_copy_only=False), dtype=float)
    for x, y, v in zip(grid["x_mm"].to_numpy(), grid["y_mm"].to_numpy(), values):
        z[np.searchsorted(ys, y), np.searchsorted(xs, x)] = v
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ex, ey = _edges(xs), _edges(ys)
    ax.add_patch(Rectangle((ex[0], ey[0]), ex[-1] - ex[0], ey[-1] - ey[0], facecolor="0.92", hatch="///", edgecolor="0.7", lw=0))
    im = ax.pcolormesh(ex, ey, np.ma.masked_invalid(z), cmap="viridis", shading="flat")
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            if np.isfinite(z[i, j]):
                ax.text(x, y, f"{z[i, j]:.3g}" if abs(z[i, j]) >= 0.01 else "0", ha="center", va="center", fontsize=6, color="w")
    handles = []
    if np.isfinite(z).any():
        bi, bj = np.unravel_index(np.nanargmax(z), z.shape)
        handles.append(
            ax.add_patch(
                Rectangle(
                    (ex[bj], ey[bi]), ex[bj + 1] - ex[bj], ey[bi + 1] - ey[bi], fill=False, edgecolor="r", lw=2, label=f"best: ({xs[bj]:g}, {ys[bi]:g}) mm"
                )
            )
        )
    if not np.isfinite(z).all():
        why = "PGR ≤ ψ: P(success) undefined" if col == "p_success" else "no value"
        handles.append(Rectangle((0, 0), 1, 1, facecolor="0.92", hatch="///", edgecolor="0.7", label=f"hatched: {why}"))
    fig.colorbar(im, ax=ax, label=f"{title.split(' P(')[0].split(',')[0]} ({unit})")
    ax.set_xticks(xs)
    ax.set_yticks(ys)
    ax.tick_params(labelsize=7)
    ax.set_xlabel("object x (mm), cell centres")
    ax.set_ylabel("object y (mm), cell centres")
    ax.set_title(title)
    if handles:
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=7, frameon=False)
    save_figure(fig, path)
    plt.close(fig)


def _edges(v: np.ndarray) -> np.ndarray:
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _cube_faces(dims, center, r):
    """The six faces of a box of edge lengths ``dims`` at ``center`` with orientation ``r``
    (the core's rotation of the object)."""
    from itertools import product

    h = np.asarray(dims) / 2
    corners = {s: r @ (np.array(s) * h) + center for s in product((-1, 1), repeat=3)}
    faces = []
    for axis in range(3):
        for sign in (-1, 1):
            quad = [s for s in product((-1, 1), repeat=3) if s[axis] == sign]
            quad = [quad[0], quad[1], quad[3], quad[2]]
            faces.append([corners[s] for s in quad])
    return faces


def grasp_picture(plt, finger_names: list[str], obj: core.ObjectDict, run: core.ExecutionDict, title: str, path: str) -> None:
    """3D picture of one executed grasp (``_core.execute_grasps``): hand links, object (posed by
    the run's ``center`` and ``rotation``), contacts and normals."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    for f, origins in enumerate(run["origins"]):
        o = np.vstack([[0.0, 0.0, 0.0], origins])  # palm (world origin) to the base, then the links
        ax.plot(o[:, 0], o[:, 1], o[:, 2], "-o", color=f"C{f}", ms=3, lw=2, label=finger_names[f])
    center, rot = np.asarray(run["center"], dtype=float), np.asarray(run["rotation"], dtype=float)
    if obj["type"] == "cube":
        ax.add_collection3d(Poly3DCollection(_cube_faces(obj["dims"], center, rot), alpha=0.15, facecolor="C7", edgecolor="k", lw=0.5))
    elif obj["type"] in ("mesh", "capsule"):
        vertices: np.ndarray
        triangles: np.ndarray
        if obj["type"] == "capsule":
            import trimesh

            m = trimesh.creation.capsule(height=obj["length"], radius=obj["radius"], count=[24, 12])
            vertices, triangles = m.vertices, m.faces
        else:
            vertices, triangles = obj["vertices"], obj["faces"]
        v, faces = np.asarray(vertices, dtype=float), np.asarray(triangles, dtype=int)
        faces = faces[:: max(1, len(faces) // 4000)]  # a picture needs no more triangles
        ax.add_collection3d(Poly3DCollection((v @ rot.T + center)[faces], alpha=0.15, facecolor="C7", edgecolor="none"))
    else:
        u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
        r = obj["radius"]
        if obj["type"] == "sphere":
            xyz = (r * np.cos(u) * np.sin(v), r * np.sin(u) * np.sin(v), r * np.cos(v))
        else:
            hgt = obj["height"]
            xyz = (r * np.cos(u), r * np.sin(u), hgt * (v / np.pi - 0.5))
        world = np.einsum("ij,j...->i...", rot, np.array(xyz))  # object frame (axis = local z) to world
        ax.plot_wireframe(world[0] + center[0], world[1] + center[1], world[2] + center[2], color="C7", lw=0.3)
    p, n = np.asarray(run["points"]), np.asarray(run["normals"])
    if len(p):
        ax.scatter(p[:, 0], p[:, 1], p[:, 2], color="r", s=25, label="contacts")
        ax.quiver(p[:, 0], p[:, 1], p[:, 2], n[:, 0], n[:, 1], n[:, 2], length=15, color="r", lw=1)
    _finish_3d(plt, fig, ax, np.vstack([np.vstack(run["origins"]), center[None, :], np.zeros((1, 3))]), 20, title, path)


def _finish_3d(plt, fig, ax, pts: np.ndarray, margin: float, title: str, path: str) -> None:
    """Equal axes around ``pts`` (mm) with ``margin``, labels, title and legend; save, close."""
    lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    span = (hi - lo).max() / 2
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.set_box_aspect((1, 1, 1))  # equal axes: a millimetre is as long along each
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=7)
    save_figure(fig, path)
    plt.close(fig)


def hand_picture(finger_names: list[str], info: core.HandInfo, title: str, path: str) -> None:
    """``pgr hand show --plot``: the hand in 3D at its motor values (``_core.hand_info``), equal
    axes: each finger's link segments (joint origins to the tip) and the geometry contact
    detection uses (its collision shapes, or the capsules of its link radius), a URDF hand's
    link frames (the tree, with each frame's z axis) and the palm origin."""
    plt = pyplot()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    pts = [np.zeros((1, 3))]
    if "link_frames" in info:
        frames = np.asarray(info["link_frames"])
        for child, parent in enumerate(info["link_parents"]):
            if parent >= 0:
                seg = frames[[parent, child], :3, 3]
                ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color="0.6", lw=0.8)
        o, z = frames[:, :3, 3], frames[:, :3, 2]
        ax.quiver(o[:, 0], o[:, 1], o[:, 2], z[:, 0], z[:, 1], z[:, 2], length=6, color="0.4", lw=0.6)
        pts.append(o)
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    shapes = info.get("link_shapes") or []
    radius = info.get("link_radius") or [0.0] * len(info["origins"])
    for f, origins in enumerate(info["origins"]):
        o = np.asarray(origins)
        ax.plot(o[:, 0], o[:, 1], o[:, 2], "-o", color=f"C{f}", ms=3, lw=2, label=finger_names[f])
        pts.append(o)
        own = {link for finger, link, *_ in shapes if finger == f}
        if radius[f] > 0:  # a link without collision shapes is its capsule
            for k, (a, b) in enumerate(zip(o[:-1], o[1:])):
                if k + 1 not in own:
                    v, faces = _link_surface("capsule", [radius[f], np.linalg.norm(b - a) / 2], _axis_frame(a, b), None)
                    ax.add_collection3d(Poly3DCollection(v[faces], alpha=0.18, facecolor=f"C{f}", edgecolor="none"))
    for finger, _, kind, sizes, pose, hull in shapes:
        v, faces = _link_surface(kind, sizes, np.asarray(pose), hull)
        ax.add_collection3d(Poly3DCollection(v[faces], alpha=0.25, facecolor=f"C{finger}", edgecolor=f"C{finger}", lw=0.2))
        pts.append(v)
    ax.scatter([0], [0], [0], color="k", s=20, label="palm origin")
    _finish_3d(plt, fig, ax, np.vstack(pts), 10, title, path)


def _axis_frame(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A frame at the midpoint of segment ``ab`` with its z axis along it."""
    z = b - a
    z = z / np.linalg.norm(z) if np.linalg.norm(z) > 0 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    frame = np.eye(4)
    frame[:3, :3] = np.c_[x, np.cross(z, x), z]
    frame[:3, 3] = (a + b) / 2
    return frame


def _link_surface(kind: str, sizes: list[float], pose: np.ndarray, hull: Any) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (world, mm) and triangles of a link's shape (``_core.hand_info``'s
    ``link_shapes``: box half edges, cylinder and capsule radius and half length along local
    z, sphere radius, a hull's vertices), made by trimesh."""
    import trimesh

    if kind == "box":
        m = trimesh.creation.box(extents=2 * np.asarray(sizes))
    elif kind == "cylinder":
        m = trimesh.creation.cylinder(radius=sizes[0], height=2 * sizes[1], sections=24)
    elif kind == "capsule":
        m = trimesh.creation.capsule(radius=sizes[0], height=2 * sizes[1], count=[12, 12])
    elif kind == "sphere":
        m = trimesh.creation.icosphere(subdivisions=2, radius=sizes[0])
    else:
        m = trimesh.convex.convex_hull(np.asarray(hull))
    return np.asarray(m.vertices) @ pose[:3, :3].T + pose[:3, 3], np.asarray(m.faces)


# The heatmaps of a GRID table: column -> (title, unit of its colorbar).
HEATMAPS = {
    "pgr_pose_var": ("PGRPoseVar", "PGR x mm x rad"),
    "pgr": ("PGR", "quality index, no unit"),
    "pos_var_mm": ("position variation", "mm"),
    "rot_var_rad": ("rotation variation", "rad"),
    "p_success": ("success probability P(PGR ≥ PGR₀ − ψ)", "0 to 1"),
}


def write_grid_plots(grid: pa.Table, folder: str | os.PathLike[str], picture: tuple[list[str], core.ObjectDict, core.ExecutionDict, str]) -> list[str]:
    """The seed's Figs. 4-7 (heatmaps of a GRID table) and a 3D picture of one cell's grasp:
    ``picture`` = (finger names, object dict, execution dict, title)."""
    plt = pyplot()
    paths = [os.path.join(folder, name) for name in GRID_PLOT_FILES]
    cols = ("pgr_pose_var", "pgr", "pos_var_mm", "rot_var_rad")
    for col, path in zip(cols, paths):
        heatmap(plt, grid, col, *HEATMAPS[col], path)
    if grid["p_success"].null_count < grid.num_rows:  # pose noise: the success probability too
        path = os.path.join(folder, NOISE_PLOT_FILE)
        heatmap(plt, grid, "p_success", *HEATMAPS["p_success"], path)
        paths.insert(len(cols), path)
    names, obj, run, title = picture
    grasp_picture(plt, names, obj, run, title, paths[-1])
    return paths
