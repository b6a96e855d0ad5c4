"""Every figure (matplotlib, Agg): ``pgr compare --plots DIR`` (the seed's Fig. 1-3), the pose
grid's heatmaps and grasp picture, and ``pgr hand show --plot``."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa

from .compare import Aligned, percent_error
from .io import atomic_output

if TYPE_CHECKING:
    from . import core

COMPARE_PLOT_FILES = ("pgr_per_grasp.png", "time_per_grasp.png", "time_ratio_vs_nc.png", "error_distribution.png")
# The same colour and marker for a heuristic in every plot.
_STYLES = {"bf": ("C0", "o"), "h1": ("C4", "D"), "h2": ("C1", "s"), "h3": ("C2", "^"), "h4": ("C3", "v")}


def _style(h: str) -> dict:
    color, marker = _STYLES.get(h, ("C7", "x"))
    return {"color": color, "marker": marker, "label": h.upper()}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str) -> None:
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=150, bbox_inches="tight")


def _per_grasp(plt, a: Aligned, values: dict[str, np.ndarray], ylabel: str, title: str, log: bool):
    """One series per heuristic over the grasps, grouped by number of contacts."""
    order = np.argsort(a.n_contacts, kind="stable")
    nc = a.n_contacts[order]
    x = np.arange(len(order))
    fig, ax = plt.subplots(figsize=(11, 4.8))
    for k, h in enumerate(a.heuristics):
        y = values[h][order]
        if log:
            y = np.where(y > 0, y, np.nan)
        ax.plot(x, y, markersize=4, linewidth=0.8, linestyle="-" if k == 0 else ":", alpha=0.9, **_style(h))
    bounds = np.flatnonzero(np.diff(nc)) + 0.5
    for b in bounds:
        ax.axvline(b, color="0.8", linewidth=0.8, zorder=0)
    edges = np.r_[-0.5, bounds, len(x) - 0.5]
    ax.set_xticks((edges[:-1] + edges[1:]) / 2, [str(int(n)) for n in np.unique(nc)])
    ax.set_xlim(-0.5, len(x) - 0.5)
    ax.set_xlabel("grasps, grouped by number of contacts")
    ax.set_ylabel(ylabel)
    ax.set_title(title, loc="left")
    if log and any(np.any(values[h] > 0) for h in a.heuristics):  # a log axis needs a positive value
        ax.set_yscale("log")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(ncol=len(a.heuristics), loc="lower right", bbox_to_anchor=(1.0, 1.0), fontsize="small", frameon=False)
    return fig


def _ratio_vs_nc(plt, a: Aligned, table: pa.Table):
    rows = [r for r in table.to_pylist() if r["n_contacts"] is not None and r["heuristic"] != a.baseline]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for h in a.heuristics[1:]:
        pts = sorted((r["n_contacts"], r["time_ratio"]) for r in rows if r["heuristic"] == h)
        ax.plot([p[0] for p in pts], [100.0 * p[1] for p in pts], **_style(h))
    ax.axhline(100.0, color="0.5", linewidth=0.8, linestyle="--", label=a.baseline.upper())
    ax.set_yscale("log")
    ax.set_xlabel("number of contacts")
    ax.set_ylabel(f"time / {a.baseline.upper()} time (%)")
    ax.set_title(f"Time ratio vs {a.baseline.upper()}")
    ax.set_xticks(np.unique(a.n_contacts))
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small")
    return fig


def _error_distribution(plt, a: Aligned, table: pa.Table):
    """One row per heuristic: a box plot of the per-grasp % error with every grasp as a point
    (left), and each grasp's time ratio with the overall one (right, log scale)."""
    others = a.heuristics[1:]
    base = a.baseline.upper()
    fig, (err_ax, time_ax) = plt.subplots(1, 2, sharey=True, figsize=(11, 1.5 + 0.9 * max(len(others), 1)), gridspec_kw={"width_ratios": (3, 2)})
    overall = {r["heuristic"]: r for r in table.to_pylist() if r["n_contacts"] is None}
    jitter = np.random.default_rng(0)  # the same picture on every run
    base_seconds = a.seconds[a.baseline]
    for row, h in enumerate(others):
        present = a.present[h]
        error = percent_error(a.pgr[h][present], a.pgr[a.baseline][present])
        y = row + jitter.uniform(-0.22, 0.22, len(error))
        style = _style(h)
        err_ax.boxplot(
            [error],
            positions=[row],
            orientation="horizontal",
            widths=0.6,
            showfliers=False,
            medianprops={"color": style["color"]},
            boxprops={"color": "0.4"},
            whiskerprops={"color": "0.4"},
            capprops={"color": "0.4"},
        )
        err_ax.scatter(error, y, s=14, alpha=0.6, color=style["color"], marker=style["marker"], zorder=3)
        err_ax.plot([overall[h]["mean_error_pct"]], [row], marker="D", color="k", markersize=5, linestyle="", zorder=4, label="mean" if row == 0 else None)
        seconds, base_s = a.seconds[h][present], base_seconds[present]
        ratio = np.divide(seconds, base_s, out=np.full(len(seconds), np.nan), where=base_s > 0) * 100.0
        keep = ratio > 0
        time_ax.scatter(ratio[keep], y[keep], s=14, alpha=0.6, color=style["color"], marker=style["marker"], zorder=3)
        if overall[h]["time_ratio"] > 0:
            time_ax.plot(
                [100.0 * overall[h]["time_ratio"]],
                [row],
                marker="|",
                color="k",
                markersize=18,
                markeredgewidth=2,
                linestyle="",
                zorder=4,
                label="all grasps" if row == 0 else None,
            )
    if not others:
        err_ax.text(0.5, 0.5, f"no heuristic besides {base}", ha="center", va="center", transform=err_ax.transAxes)
    time_ax.axvline(100.0, color="0.5", linewidth=0.8, linestyle="--", label=base)
    time_ax.set_xscale("log")
    err_ax.set_yticks(range(len(others)), [h.upper() for h in others])
    err_ax.set_ylim(len(others) - 0.5 if others else 0.5, -0.5)  # the first heuristic on top
    err_ax.set_xlabel(f"% error vs {base} per grasp")
    time_ax.set_xlabel(f"time / {base} time per grasp (%)")
    err_ax.set_title(f"% error and time vs {base} (box: quartiles, whiskers: 1.5 IQR)", loc="left")
    err_ax.grid(axis="x", alpha=0.3)
    time_ax.grid(axis="x", alpha=0.3, which="both")
    (err_handles, err_labels), (time_handles, time_labels) = err_ax.get_legend_handles_labels(), time_ax.get_legend_handles_labels()
    time_ax.legend(err_handles + time_handles, err_labels + time_labels, ncol=3, loc="lower right", bbox_to_anchor=(1.0, 1.0), fontsize="small", frameon=False)
    return fig


def write_plots(a: Aligned, table: pa.Table, folder: str | os.PathLike[str]) -> list[str]:
    """Write the PNGs of COMPARE_PLOT_FILES into ``folder``; ``table`` is the output of ``compare``."""
    plt = _pyplot()
    # extreme values (an error or time ratio against a value near 0) overflow in numpy and in
    # matplotlib's autoscaling: no numpy warning for them
    with np.errstate(over="ignore", invalid="ignore"):
        figures = (
            _per_grasp(plt, a, a.pgr, "PGR", "PGR per grasp", log=False),
            _per_grasp(plt, a, a.seconds, "seconds", "Time per grasp", log=True),
            _ratio_vs_nc(plt, a, table),
            _error_distribution(plt, a, table),
        )
        paths = []
        for fig, name in zip(figures, COMPARE_PLOT_FILES):
            path = os.path.join(os.fspath(folder), name)
            _save(fig, path)
            plt.close(fig)
            paths.append(path)
    return paths


# --- pgr learn --plots ----------------------------------------------------------------------

LEARN_PLOT_FILES = ("coverage_vs_cost.png",)


def write_learn_plot(learned: Any, results: pa.Table, folder: str | os.PathLike[str]) -> list[str]:
    """The coverage-vs-cost curve (whole families and anytime points) of a learned heuristic (``learn.Learned``) on its
    training grasps, the chosen family, its held-out folds, and the point of every fixed
    heuristic in the results file (% equal to BF against combinations as % of BF's)."""
    from .learn import fixed_points

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    xs = [100 * x for x, _ in learned.curve]
    ys = [100 * c for _, c in learned.curve]
    exact = learned.training.profile is not None
    ax.step(xs, ys, where="post", color="C0", label="learned families and their --budget cuts (training)" + ("" if exact else ", coverage"))
    s = learned.in_sample
    ax.plot([100 * s.combination_ratio], [s.equal_pct if exact else s.covered_pct], "*", ms=14, color="C0", label="learned family")
    for f in learned.folds:
        ax.plot([100 * f.combination_ratio], [f.equal_pct if exact else f.covered_pct], ".", color="C9")
    if learned.folds:
        ax.plot([], [], ".", color="C9", label="held-out folds")
    for h, (ratio, equal) in fixed_points(results, learned.training).items():
        ax.plot([100 * ratio], [equal], linestyle="none", ms=9, **_style(h))
    ax.set_xscale("log")
    ax.set_xlabel("combinations, % of BF's")
    ax.set_ylabel("% of grasps equal to BF" if exact else "% of BF optima covered")
    ax.set_ylim(0, 101)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8, frameon=False)  # below the axes, off the data
    ax.set_title("Coverage vs cost")
    path = os.path.join(os.fspath(folder), LEARN_PLOT_FILES[0])
    os.makedirs(os.fspath(folder), exist_ok=True)
    _save(fig, path)
    plt.close(fig)
    return [path]


# --- pgr load-curve ------------------------------------------------------------------------


def write_load_curve(curve: Any, settings: Any, path: str | os.PathLike[str]) -> None:
    """PGR against the mass (``loadcurve.LoadCurve``), one line per grasp, its max mass dashed."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for k, (gid, pgr) in enumerate(curve.pgr.items()):
        color = f"C{k}"
        ax.plot(curve.masses, pgr, "-", color=color, label=f"{gid} (max {curve.max_mass[gid]:.3f} kg)")
        ax.axvline(curve.max_mass[gid], color=color, linestyle="--", linewidth=0.8)
    if settings.objective == "margin":
        ax.axhline(0.0, color="k", linewidth=0.6)
        ax.set_ylabel("PGR, margin index (N)")
    else:
        ax.set_yscale("log")
        ax.set_ylabel("PGR, SynGrasp index")
    ax.set_xlabel("mass of the object (kg), weight along " + ",".join(f"{g:g}" for g in settings.gravity) + " m/s²")
    ax.set_title(f"PGR vs load ({settings.heuristics[0]}; dashed: max mass, margin < 0 beyond)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, os.fspath(path))
    plt.close(fig)


# --- the pose grid (pgr posegrid --plots) -----------------------------------------------------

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
    _save(fig, path)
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
    _save(fig, path)
    plt.close(fig)


def hand_picture(finger_names: list[str], info: core.HandInfo, title: str, path: str) -> None:
    """``pgr hand show --plot``: the hand in 3D at its motor values (``_core.hand_info``), equal
    axes: each finger's link segments (joint origins to the tip) and the geometry contact
    detection uses (its collision shapes, or the capsules of its link radius), a URDF hand's
    link frames (the tree, with each frame's z axis) and the palm origin."""
    plt = _pyplot()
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
    plt = _pyplot()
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
