"""The charts of results (matplotlib, Agg): ``pgr compare --plots DIR`` (the seed's Fig. 1-3),
``pgr learn --plots`` and ``pgr load-curve``, and the helpers every figure uses; the pictures of
grasps in space are :mod:`pgr_cli.pictures`."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa

from .compare import Aligned, percent_error
from .io import atomic_output

if TYPE_CHECKING:
    pass

COMPARE_PLOT_FILES = ("pgr_per_grasp.png", "time_per_grasp.png", "time_ratio_vs_nc.png", "error_distribution.png")
# The same colour and marker for a heuristic in every plot.
_STYLES = {"bf": ("C0", "o"), "h1": ("C4", "D"), "h2": ("C1", "s"), "h3": ("C2", "^"), "h4": ("C3", "v")}


def _style(h: str) -> dict:
    color, marker = _STYLES.get(h, ("C7", "x"))
    return {"color": color, "marker": marker, "label": h.upper()}


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str) -> None:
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
    plt = pyplot()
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
            save_figure(fig, path)
            plt.close(fig)
            paths.append(path)
    return paths


# --- pgr learn --plots ----------------------------------------------------------------------

LEARN_PLOT_FILES = ("coverage_vs_cost.png",)


def write_learn_plot(learned: Any, results: pa.Table, folder: str | os.PathLike[str]) -> list[str]:
    """The coverage-vs-cost curve (whole families and anytime points) of a learned heuristic (``learn.Learned``) on its
    training grasps, the chosen family, its held-out folds, and the point of every fixed
    heuristic in the results file (% equal to BF against combinations as % of BF's)."""
    from .learn_choice import fixed_points

    plt = pyplot()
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
    save_figure(fig, path)
    plt.close(fig)
    return [path]


# --- pgr load-curve ------------------------------------------------------------------------


def write_load_curve(curve: Any, settings: Any, path: str | os.PathLike[str]) -> None:
    """PGR against the mass (``loadcurve.LoadCurve``), one line per grasp, its max mass dashed."""
    plt = pyplot()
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
    save_figure(fig, os.fspath(path))
    plt.close(fig)
