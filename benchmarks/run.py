"""pgr benchmarks: heuristic/BF time ratios, totals against the reference MATLAB, throughput,
BF scaling with the number of contacts, peak memory and thread scaling.

    python benchmarks/run.py [--quick] [--out DIR] [--data DIR]

Writes DIR/bench.parquet (one row per method x grasp) and DIR/summary.md, and prints the
summary. ``--quick`` (CI) keeps it under two minutes. Timings are ratios against a baseline
measured in the same run; nothing here asserts a wall-clock limit. The extension is always
built in release mode (pyproject: maturin profile release).
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from pgr_cli import _core
from pgr_cli.config import load_hand
from pgr_cli.schema import row_to_grasp
from pgr_cli.syngrasp import find_mat_files, mat_to_row

VIZZY = Path(__file__).resolve().parents[1] / "grasps" / "hands" / "vizzy.yaml"

HEURISTICS = ["bf", "h1", "h2", "h3", "h4"]
# SPEC §6: reference MATLAB (parfor) seconds
MATLAB_132 = {"bf": 122.0, "h2": 12.0, "h3": 48.0, "h4": 32.0}
MATLAB_13 = {"bf": 6351.0, "h3": 1262.0, "h4": 57.08}
DRAWN_13 = ["LargeDiameter", "SmallDiameter", "Palmar"]

# Contact sites of the synthetic family (finger, link, alpha): the first nc are used.
SITES = [
    (1, 3, 0.5), (2, 3, 0.5), (3, 3, 0.5), (4, 3, 0.5), (1, 2, 0.5), (2, 2, 0.5),
    (3, 2, 0.5), (4, 2, 0.5), (2, 1, 0.5), (3, 1, 0.5), (4, 1, 0.5), (1, 1, 0.5),
    (1, 3, 0.2), (2, 3, 0.2), (3, 3, 0.2), (4, 3, 0.2),
]  # fmt: skip
MOTORS = (2.0, 1.6, 1.6)


def synthetic(nc: int) -> dict:
    """The synthetic family: the Vizzy hand at one pose, the first nc contact sites (object
    centre at their mean, normals towards it)."""
    run = _core.contact_grasps(load_hand(VIZZY).core(), np.array(MOTORS), [{"contacts": np.array(SITES[:nc], dtype=float)}], 0.8, 1.0, 30.0)[0]
    return {k: run[k] for k in ("points", "normals", "center", "jacobian", "synergy")} | {"mu": 0.8, "fmin": 1.0, "fmax": 30.0}


def mat_grasps(folder: Path, names: list[str] | None = None) -> list[tuple[str, dict]]:
    files = find_mat_files([folder]) if names is None else [str(folder / f"{n}.mat") for n in names]
    return [(Path(f).stem, row_to_grasp(mat_to_row(f))) for f in files]


def run(label: str, grasps: list[tuple[str, dict]], methods: list[str], objective: str = "syngrasp", threads: int = 0) -> list[dict]:
    out = _core.evaluate([g for _, g in grasps], methods, objective=objective, compat=True, threads=threads)
    rows = []
    for k in range(len(out["heuristic"])):
        gid = grasps[int(out["grasp_index"][k])][0]
        rows.append(
            {
                "set": label,
                "objective": objective,
                "method": out["heuristic"][k],
                "grasp": gid,
                "nc": int(out["n_contacts"][k]),
                "threads": threads or os.cpu_count(),
                "seconds": float(out["seconds"][k]),
                "combinations": int(out["n_combinations"][k]),
                "admissible": int(out["n_admissible"][k]),
                "pgr": float(out["pgr"][k]),
            }
        )
    return rows


def peak_rss_mb(nc: int) -> float:
    """Peak resident memory (MB) of a fresh process running BF on synthetic(nc)."""
    code = (
        "import resource, sys; sys.path.insert(0, %r); from run import synthetic; from pgr_cli import _core;"
        "_core.evaluate([synthetic(%d)], ['bf'], compat=True);"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)"
    ) % (str(Path(__file__).parent), nc)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(res.stdout.strip().splitlines()[-1])


def table(headers: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def fmt(x: float, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}" if abs(x) < 1000 else f"{x:,.0f}"


def summarise(rows: list[dict], extra: dict) -> str:
    t = pa.Table.from_pylist(rows)
    df = {c: np.array(t[c].to_pylist()) for c in t.column_names}
    out = ["# pgr benchmark summary", "", f"{extra['when']}, {extra['cores']} cores, mode {extra['mode']}", ""]

    def sel(**kw):
        m = np.ones(len(df["method"]), bool)
        for k, v in kw.items():
            m &= df[k] == v
        return m

    # 1. time ratio heuristic / BF per nc (syngrasp objective, every set)
    syn = sel(objective="syngrasp")
    ncs = sorted(set(df["nc"][syn & sel(method="bf")]))
    rat = []
    for nc in ncs:
        base = df["seconds"][syn & sel(method="bf") & (df["nc"] == nc)].sum()
        r = [nc, int((syn & sel(method="bf") & (df["nc"] == nc)).sum()), fmt(base, 3)]
        for h in HEURISTICS[1:]:
            s = df["seconds"][syn & sel(method=h) & (df["nc"] == nc)].sum()
            r.append(f"{100 * s / base:.1f} %" if base > 0 else "—")
        rat.append(r)
    out += ["## Time ratio heuristic / BF per number of contacts (syngrasp index; seed Fig. 3)", ""]
    out += [table(["nc", "grasps", "BF s", "H1", "H2", "H3", "H4"], rat), ""]

    # 2. totals vs the reference MATLAB
    tot = []
    for h in ["bf", "h2", "h3", "h4"]:
        s = df["seconds"][syn & sel(set="vizzy132", method=h)].sum()
        if s > 0:
            tot.append(["132 Vizzy grasps", h, fmt(s, 3), MATLAB_132[h], f"{MATLAB_132[h] / s:,.0f}x"])
    for h in ["bf", "h3", "h4"]:
        m = syn & sel(set="drawn13", method=h)
        if m.any():
            s = df["seconds"][m].mean()
            tot.append(["13 contacts (mean of %d)" % m.sum(), h, fmt(s, 3), MATLAB_13[h], f"{MATLAB_13[h] / s:,.0f}x"])
    out += ["## Totals against the reference MATLAB (SPEC §6)", ""]
    out += [table(["grasps", "method", "pgr s", "MATLAB s", "speed-up"], tot), ""]

    # 3. throughput
    thr = []
    for obj in ["syngrasp", "margin"]:
        m = sel(objective=obj, method="bf")
        if m.any():
            comb, secs = df["combinations"][m].sum(), df["seconds"][m].sum()
            adm = df["admissible"][m].sum()
            cores = df["threads"][m][0]
            thr.append([obj, f"{comb:,}", fmt(secs, 3), f"{comb / secs / cores:,.0f}", f"{1e6 * secs * cores / max(adm, 1):.2f}"])
    out += ["## Throughput (BF runs)", ""]
    out += [table(["objective", "combinations", "seconds", "combinations / s / core", "µs·core per admissible"], thr), ""]

    # 4. BF scaling with nc on the synthetic family
    m = syn & sel(set="synthetic", method="bf")
    if m.sum() >= 3:
        nc, s = df["nc"][m], df["seconds"][m]
        big = nc >= max(6, nc.min())
        growth = math.exp(np.polyfit(nc[big], np.log(s[big]), 1)[0]) if big.sum() >= 2 else float("nan")
        out += ["## BF scaling on the synthetic family", ""]
        out += [table(["nc", "combinations", "seconds"], [[int(a), f"{int(c):,}", fmt(b, 3)] for a, b, c in zip(nc, s, df["combinations"][m])]), ""]
        out += [f"Measured growth of BF time per added contact (nc ≥ 6): **{growth:.2f}x** (3^nc predicts 3x).", ""]

    if extra.get("memory"):
        out += ["## Peak memory of a BF run (fresh process)", ""]
        out += [table(["nc", "combinations", "peak RSS MB"], [[n, f"{3**n:,}", f"{v:.0f}"] for n, v in extra["memory"]]), ""]
    if extra.get("threads"):
        out += ["## Thread scaling", ""]
        out += [table(["run", "1 thread s", "2 threads s", "speed-up"], extra["threads"]), ""]
    if extra.get("margin_cost"):
        out += ["## Margin objective cost", "", extra["margin_cost"], ""]
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short CI version (< 2 min)")
    ap.add_argument("--out", default="benchmarks/out", help="output folder")
    ap.add_argument("--data", default=os.environ.get("PGR_REFERENCE_DATA", "../shared/data/syngrasp-vizzy"))
    args = ap.parse_args()
    data = Path(args.data)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.time()
    rows: list[dict] = []
    extra: dict = {"when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "cores": os.cpu_count(), "mode": "quick" if args.quick else "full"}

    vizzy = mat_grasps(data / "grasps")
    rows += run("vizzy132", vizzy, HEURISTICS)
    syn_max = 10 if args.quick else 14
    syn = [(f"syn{n:02d}", synthetic(n)) for n in range(3, syn_max + 1)]
    rows += run("synthetic", syn, HEURISTICS)
    drawn = mat_grasps(data / "drawn", DRAWN_13[:1] if args.quick else DRAWN_13)
    rows += run("drawn13", drawn, ["h4", "h3"] if args.quick else HEURISTICS)

    # margin objective: its cost per combination against the syngrasp one
    sample = vizzy[:: 13 if args.quick else 1]
    margin = run("vizzy132", sample, ["bf", "h4"], objective="margin")
    rows += margin
    syn_rows = [r for r in rows if r["set"] == "vizzy132" and r["objective"] == "syngrasp" and r["method"] in ("bf", "h4") and r["grasp"] in {g for g, _ in sample}]
    per = lambda rs: sum(r["seconds"] for r in rs) / max(1, sum(r["admissible"] for r in rs))  # noqa: E731
    extra["margin_cost"] = (
        f"On {len(sample)} Vizzy grasps (BF + H4): margin {1e6 * per(margin):.1f} µs per admissible combination, "
        f"syngrasp {1e6 * per(syn_rows):.2f} µs ({per(margin) / per(syn_rows):.0f}x)."
    )

    # thread scaling
    scal = [("synthetic nc=10 BF" if args.quick else "LargeDiameter BF", [synthetic(10)] if args.quick else [drawn[0][1]])]
    extra["threads"] = []
    for name, gs in scal:
        secs = []
        for th in (1, 2):
            t = time.perf_counter()
            _core.evaluate(gs, ["bf"], compat=True, threads=th)
            secs.append(time.perf_counter() - t)
        extra["threads"].append([name, fmt(secs[0]), fmt(secs[1]), f"{secs[0] / secs[1]:.2f}x"])

    if not args.quick:
        extra["memory"] = [(n, peak_rss_mb(n)) for n in (8, 11, 14)]
        # the 16-contact BF (43 M combinations)
        t = time.perf_counter()
        big = _core.evaluate([synthetic(16)], ["bf"], compat=True, max_combinations=3**16)
        extra["threads"].append(["synthetic nc=16 BF (43,046,721 combinations)", "", fmt(time.perf_counter() - t), f"PGR {big['pgr'][0]:.4f}"])

    pq.write_table(pa.Table.from_pylist(rows), out_dir / "bench.parquet")
    summary = summarise(rows, extra) + f"\nBenchmark wall time: {time.time() - t_start:.1f} s.\n"
    (out_dir / "summary.md").write_text(summary)
    print(summary)
    print(f"peak RSS of this process: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB", file=sys.stderr)


if __name__ == "__main__":
    main()
