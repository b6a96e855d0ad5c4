"""``pgr compare --plots DIR``: the seed's Fig. 1-3 from a results file (matplotlib, Agg)."""

from __future__ import annotations

import os

import numpy as np
import pyarrow as pa

from .compare import Aligned
from .io import atomic_output

PLOT_FILES = ("pgr_per_grasp.png", "time_per_grasp.png", "time_ratio_vs_nc.png")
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
    if log:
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


def write_plots(a: Aligned, table: pa.Table, folder: str | os.PathLike[str]) -> list[str]:
    """Write the three PNGs into ``folder``; ``table`` is the output of ``compare``."""
    plt = _pyplot()
    figures = (
        _per_grasp(plt, a, a.pgr, "PGR", "PGR per grasp", log=False),
        _per_grasp(plt, a, a.seconds, "seconds", "Time per grasp", log=True),
        _ratio_vs_nc(plt, a, table),
    )
    paths = []
    for fig, name in zip(figures, PLOT_FILES):
        path = os.path.join(os.fspath(folder), name)
        _save(fig, path)
        plt.close(fig)
        paths.append(path)
    return paths
