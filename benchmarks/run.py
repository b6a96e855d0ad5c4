"""pgr benchmarks: heuristic/BF time ratios, totals against the reference MATLAB, throughput,
BF scaling with the number of contacts, peak memory of a BF call, thread scaling, the largest
BF, the human-hand study, the pose grid and the shipped examples.

    python benchmarks/run.py [--quick] [--out DIR] [--data DIR] [--update-docs]

Writes DIR/bench.parquet (one row per set x objective x method x grasp) and DIR/summary.md (one
markdown table per figure), and prints the summary. ``--update-docs`` (full mode only; the
old name ``--update-readme`` is an alias) also rewrites the measured-results block of
docs/results.md, between ``<!-- bench:begin -->`` and ``<!-- bench:end -->``, with summary.md
(and the pose-noise maps of docs/figures/): every timing the docs state comes from there.
``--quick`` (CI, a few seconds) runs smaller instances of the same tables.

Every core call gets an explicit thread count, THREADS (the CPUs this process may run on), and
the per-thread figures divide by it. Timings are wall-clock seconds of this run; on a machine
shared with other jobs they are noisy. Nothing here asserts a time limit. The extension is
always built in release mode (pyproject: maturin profile release).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

import pgr_cli
from pgr_cli import _core, vocabulary
from pgr_cli.compare import equal_pgr, percent_error
from pgr_cli.config import NoiseSpec, load_grasp_config, load_hand, load_posegrid_config
from pgr_cli.grasping import grasp_table
from pgr_cli.heuristicfile import heuristic_text, load_heuristic, pattern_label
from pgr_cli.learn import held_out, learn, mean_figures
from pgr_cli.learn_choice import choose, coverage_at, fixed_points, training_data
from pgr_cli.posegrid import best_rows, grid_table
from pgr_cli.schema import row_to_grasp
from pgr_cli.syngrasp import find_mat_files, mat_to_row

REPO = Path(__file__).resolve().parents[1]
VIZZY = REPO / "grasps" / "hands" / "vizzy.yaml"
HUMAN_STUDY = REPO / "grasps" / "human_study.yaml"
CUBE60 = REPO / "grasps" / "cube60.yaml"
EXAMPLES = REPO / "grasps" / "example.parquet"
RESULTS = REPO / "docs" / "results.md"  # the measured-results blocks (--update-docs)
FIGURES = REPO / "docs" / "figures"  # maps the docs show (full mode with --update-docs)
BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"

THREADS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)

HEURISTICS = list(vocabulary.HEURISTICS)
# SPEC §6: reference MATLAB (parfor) seconds
MATLAB_132 = {"bf": 122.0, "h2": 12.0, "h3": 48.0, "h4": 32.0}
MATLAB_13 = {"bf": 6351.0, "h3": 1262.0, "h4": 57.08}
# SPEC §11: reference MATLAB BF seconds of the human study (visible sizes and the 12-contact BF)
MATLAB_HUMAN_BF = {3: 0.58, 4: 0.47, 6: 2.27, 9: 68.9, 12: 2637.0}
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
    run = _core.contact_grasps(load_hand(VIZZY).core(), np.array(MOTORS), [{"contacts": np.array(SITES[:nc], dtype=float)}])[0]
    return {k: run[k] for k in ("points", "normals", "center", "jacobian", "synergy")} | {
        "mu": vocabulary.DEFAULT_MU,
        "fmin": vocabulary.DEFAULT_FMIN,
        "fmax": vocabulary.DEFAULT_FMAX,
    }


def mat_grasps(folder: Path, names: list[str] | None = None) -> list[tuple[str, dict]]:
    files = find_mat_files([folder]) if names is None else [str(folder / f"{n}.mat") for n in names]
    return [(Path(f).stem, row_to_grasp(mat_to_row(f))) for f in files]


def table_grasps(table: pa.Table) -> list[tuple[str, dict]]:
    return [(r["grasp_id"], row_to_grasp(r)) for r in table.to_pylist()]


def run(
    label: str,
    grasps: list[tuple[str, dict]],
    methods: list[str],
    objective: str = "syngrasp",
    compat: bool = True,
    max_combinations: int = 20_000_000,
    patterns: list | None = None,
) -> list[dict]:
    """One ``_core.evaluate`` call on THREADS threads; one row per (grasp, method); a learned
    heuristic is the method "learned" with its ``patterns``."""
    out = _core.evaluate(
        [g for _, g in grasps],
        [{"kind": "learned", "patterns": patterns or []} if m == "learned" else m for m in methods],
        objective=objective,
        compat=compat,
        threads=THREADS,
        max_combinations=max_combinations,
    )
    return [
        {
            "set": label,
            "objective": objective,
            "compat": compat,
            "method": out["heuristic"][k],
            "grasp": grasps[int(out["grasp_index"][k])][0],
            "nc": int(out["n_contacts"][k]),
            "threads": THREADS,
            "seconds": float(out["seconds"][k]),
            "combinations": int(out["n_combinations"][k]),
            "admissible": int(out["n_admissible"][k]),
            "pgr": float(out["pgr"][k]),
        }
        for k in range(len(out["heuristic"]))
    ]


# The child process of peak_memory: imports and the grasp first, then the resident set (VmRSS)
# as the baseline, the high-water mark (VmHWM) reset to it (Linux /proc/self/clear_refs, 5),
# the call, and VmHWM again: the peak during the call.
PEAK_CHILD = """
import json, re, sys
sys.path.insert(0, {bench!r})
from run import synthetic
from pgr_cli import _core
status = lambda key: int(re.search(key + r":\\s+(\\d+) kB", open("/proc/self/status").read()).group(1))
grasp = synthetic({nc})
before = status("VmRSS")
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")
_core.evaluate([grasp], ["bf"], compat=True, threads={threads})
print(json.dumps([before, status("VmHWM")]))
"""


# one BF on one thread, started when the parent says so (a line on stdin); prints its seconds
CEILING_CHILD = """
import pickle, sys, time
from pgr_cli import _core
grasp = pickle.loads(bytes.fromhex(sys.stdin.readline().strip()))
print("ready", flush=True)
sys.stdin.readline()
start = time.perf_counter()
_core.evaluate([grasp], ["bf"], compat=True, threads=1)
print(time.perf_counter() - start, flush=True)
"""


def processes_seconds(grasp: dict, n: int) -> float:
    """Wall seconds of n processes running the same one-thread BF at once (each started when
    all have loaded): n processes share no memory or pool, so n x (one-thread seconds) / this is
    the speed-up the machine itself gives n busy cores."""
    import pickle

    kids = [subprocess.Popen([sys.executable, "-c", CEILING_CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) for _ in range(n)]
    pipes = [(k.stdin, k.stdout) for k in kids if k.stdin is not None and k.stdout is not None]

    def tell(line: str) -> None:
        for to, _ in pipes:
            to.write(line + "\n")
            to.flush()

    tell(pickle.dumps(grasp).hex())
    if any(out.readline().strip() != "ready" for _, out in pipes):
        raise RuntimeError("a one-thread BF process did not start")
    tell("go")
    outs = [k.communicate()[0] for k in kids]
    if any(k.returncode != 0 for k in kids):
        raise RuntimeError("a one-thread BF process failed")
    return max(float(out.split()[-1]) for out in outs)


def scaling_run(grasp: dict) -> tuple[float, float, float]:
    """Seconds of one BF of `grasp` on 1 thread, on THREADS threads, and of THREADS one-thread
    processes at once."""
    secs = [timed(lambda: _core.evaluate([grasp], ["bf"], compat=True, threads=th))[1] for th in (1, THREADS)]
    return secs[0], secs[1], processes_seconds(grasp, THREADS)


def peak_memory(nc: int) -> tuple[float, float]:
    """(resident set before, peak resident set during) one BF call on synthetic(nc), in MiB, in
    a fresh process: the difference is the memory the call itself touched (Linux only)."""
    code = PEAK_CHILD.format(bench=str(Path(__file__).parent), nc=nc, threads=THREADS)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, peak = json.loads(res.stdout.strip().splitlines()[-1])
    return before / 1024, peak / 1024


def timed(call):
    start = time.perf_counter()
    out = call()
    return out, time.perf_counter() - start


def table(headers: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def fmt(x: float | None, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}" if abs(x) < 1000 else f"{x:,.0f}"


def pct(a: float, b: float) -> str:
    return f"{100 * a / b:.1f} %" if b > 0 else "—"


def as_table(grasps: list[tuple[str, dict]]) -> pa.Table:
    """Grasp dicts (numpy arrays) as a grasp table."""
    return pa.Table.from_pylist([{"grasp_id": g, **{k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in d.items()}} for g, d in grasps])


def learned_heuristic(grasps: list[tuple[str, dict]], compat: bool, out_dir: Path) -> tuple[object, list, float, dict]:
    """``pgr evaluate -H bf --pattern-profile`` (and h1..h4) then ``pgr learn --coverage 0.9``
    (5 folds) on ``grasps``: the Learned result, the heuristic's core patterns (file in
    ``out_dir``), the seconds learning took and, per fixed heuristic, (its combinations % of
    BF's, its % equal, the learned curve's coverage % at that cost)."""
    frame = "syngrasp" if compat else "none"
    results = out_dir / f"learn_bf_{frame}.parquet"
    table = pgr_cli.evaluate(as_table(grasps), heuristic=["bf", "h1", "h2", "h3", "h4"], compat=compat, threads=THREADS, pattern_profile=True)
    pq.write_table(table, results)
    started = time.perf_counter()
    learned = learn(results, 0.9, folds=5, seed=0)
    seconds = time.perf_counter() - started
    path = out_dir / f"learned_{frame}.yaml"
    path.write_text(heuristic_text(learned.document, path))
    curve = {h: (100 * cost, equal, 100 * coverage_at(learned.curve, cost)) for h, (cost, equal) in fixed_points(table, learned.training).items()}
    return learned, list(load_heuristic(path).patterns), seconds, curve


def leave_one_out(grasps: list[tuple[str, dict]], compat: bool) -> list[list]:
    """The human study, leave one grasp (size) out: learn at 90 % coverage on the others (from
    bf with the pattern profile), score the left-out one from its profile."""
    table = pgr_cli.evaluate(as_table(grasps), heuristic=["bf"], compat=compat, threads=THREADS, pattern_profile=True)
    t, _, _ = training_data(table, "human")
    out = []
    every = np.arange(len(t.best))
    for i in every:
        family = choose(t, np.delete(every, i), 0.9).patterns
        h = held_out(t, np.array([i]), family)
        out.append(
            [
                "syngrasp" if compat else "none",
                t.ids[i],
                int(t.contacts[i]),
                " ".join(pattern_label(p) for p in family),
                "yes" if h.equal_pct == 100 else "no",
                fmt(h.mean_error_pct, 2),
                f"{100 * h.combination_ratio:.2f} %",
            ]
        )
    return out


def summarise(rows: list[dict], extra: dict) -> str:
    t = pa.Table.from_pylist(rows)
    df = {c: np.array(t[c].to_pylist()) for c in t.column_names}
    sections: list[tuple[str, str]] = []

    def sel(**kw) -> np.ndarray:
        m = np.ones(len(df["method"]), bool)
        for k, v in kw.items():
            m &= np.isin(df[k], v) if isinstance(v, list) else df[k] == v
        return m

    def seconds(m: np.ndarray) -> float:
        return float(df["seconds"][m].sum())

    vizzy_sets = ["vizzy132", "synthetic", "drawn13"]
    syn = sel(objective="syngrasp", set=vizzy_sets)

    # 1. time ratio heuristic / BF per nc (the Vizzy hand, syngrasp index)
    rat = []
    for nc in sorted(set(df["nc"][syn & sel(method="bf")])):
        at = syn & (df["nc"] == nc)
        base = seconds(at & sel(method="bf"))
        rat.append([nc, int((at & sel(method="bf")).sum()), fmt(base)] + [pct(seconds(at & sel(method=h)), base) for h in HEURISTICS[1:] + ["learned"]])
    sections.append(
        (
            "Time ratio heuristic / BF per number of contacts (Vizzy hand, syngrasp index; seed Fig. 3; learned: pgr learn at 90 % on the 132 grasps)",
            table(["nc", "grasps", "BF s", "H1", "H2", "H3", "H4", "learned"], rat),
        )
    )

    # 2. totals vs the reference MATLAB
    tot = []
    for h in ["bf", "h2", "h3", "h4"]:
        s = seconds(syn & sel(set="vizzy132", method=h))
        tot.append(["132 Vizzy grasps", h, fmt(s), MATLAB_132[h], f"{MATLAB_132[h] / s:,.0f}x"])
    for h in ["bf", "h3", "h4"]:
        m = syn & sel(set="drawn13", method=h)
        if m.any():
            s = seconds(m) / m.sum()
            tot.append([f"13 contacts (mean of {m.sum()})", h, fmt(s), MATLAB_13[h], f"{MATLAB_13[h] / s:,.0f}x"])
    sections.append(("Totals against the reference MATLAB (§6)", table(["grasps", "method", "pgr s", "MATLAB s", "speed-up"], tot)))

    # 3. the 13-contact grasps: quality and time of H3 and H4 against BF
    d13 = []
    for g in dict.fromkeys(df["grasp"][sel(set="drawn13")]):
        val = {h: (df["pgr"][m][0], seconds(m)) if (m := sel(set="drawn13", grasp=g, method=h)).any() else (None, None) for h in ("bf", "h3", "h4")}
        bf_pgr, bf_s = val["bf"]
        d13.append(
            [g, fmt(bf_pgr, 6)]
            + [pct(val[h][0], bf_pgr) if bf_pgr else "—" for h in ("h3", "h4")]
            + [pct(val[h][1], bf_s) if bf_s else "—" for h in ("h3", "h4")]
        )
    sections.append(
        ("13-contact grasps of drawn/ (syngrasp index)", table(["grasp", "BF PGR", "H3 PGR / BF", "H4 PGR / BF", "H3 time / BF", "H4 time / BF"], d13))
    )

    # 3b. learned heuristics: cross-validation, in-sample time, cost per combination
    sections.append(
        (
            "pgr learn on the 132 Vizzy grasps (--coverage 0.9; 5-fold cross-validation by grasp, held-out figures; time: in-sample seconds)",
            table(
                [
                    "frame",
                    "learned patterns (n1, n2)",
                    "CV % equal",
                    "CV mean % error",
                    "CV combinations % of BF",
                    "learned time / BF",
                    "H4 % equal",
                    "H4 mean % error",
                    "H4 time / BF",
                    "µs·thread per combination: learned, H4",
                    "pgr learn s (CV included)",
                ],
                extra["learned"],
            ),
        )
    )
    sections.append(
        (
            "The learned coverage-vs-cost curve at each fixed heuristic's cost (132 Vizzy grasps; the curve: whole learned families and their evaluate --budget cuts, see pgr learn)",
            table(["frame", "heuristic", "its combinations % of BF", "its % equal", "curve's coverage % at that cost", "curve above"], extra["curve"]),
        )
    )
    sections.append(
        (
            "Transfer: the heuristic learned on the 132 Vizzy grasps (3–8 contacts) on larger grasps (syngrasp index)",
            table(["frame", "set", "grasp", "nc", "learned PGR / BF", "H4 PGR / BF", "learned time / BF", "H4 time / BF"], extra["transfer"]),
        )
    )
    sections.append(
        (
            "Human hand, leave one size out (grasps/human_study.yaml; learned on the other sizes at 90 %, bf with the pattern profile)",
            table(["frame", "left out", "nc", "patterns learned on the others", "equal to BF", "% error", "combinations % of BF"], extra["loso"]),
        )
    )

    # 4. throughput per thread
    thr = []
    for obj, sets in (("syngrasp", vizzy_sets), ("margin", ["vizzy132"])):
        m = sel(objective=obj, method="bf", set=sets)
        threads = set(df["threads"][m])
        assert len(threads) == 1, threads
        n = threads.pop()
        comb, secs, adm = int(df["combinations"][m].sum()), seconds(m), int(df["admissible"][m].sum())
        thr.append([obj, n, f"{comb:,}", fmt(secs), f"{comb / secs / n:,.0f}", f"{1e6 * secs * n / max(adm, 1):.2f}"])
    sections.append(
        (
            "Throughput of BF (Vizzy hand)",
            table(["objective", "threads", "combinations", "seconds", "combinations / s / thread", "µs·thread per admissible"], thr),
        )
    )

    # 5. the margin objective's cost per combination
    mc = extra["margin_cost"]
    sections.append(
        (
            "Cost of the margin objective (Vizzy grasps, BF + H4)",
            table(
                ["grasps", "margin µs per admissible", "syngrasp µs per admissible", "ratio"],
                [[mc["grasps"], f"{mc['margin']:.1f}", f"{mc['syngrasp']:.2f}", f"{mc['margin'] / mc['syngrasp']:.0f}x"]],
            ),
        )
    )

    # 6. BF scaling with nc on the synthetic family
    m = syn & sel(set="synthetic", method="bf")
    nc, s = df["nc"][m], df["seconds"][m]
    sections.append(
        (
            "BF time on the synthetic family (Vizzy hand, one pose, nc contacts)",
            table(["nc", "combinations", "seconds"], [[int(a), f"{int(c):,}", fmt(b)] for a, b, c in zip(nc, s, df["combinations"][m])]),
        )
    )
    big = nc >= 6
    growth = math.exp(np.polyfit(nc[big], np.log(s[big]), 1)[0])
    sections.append(
        (
            "BF time growth per added contact (synthetic family, least-squares fit of log time)",
            table(["fitted nc", "growth per contact", "3^nc predicts"], [[f"{nc[big].min()}–{nc[big].max()}", f"{growth:.2f}x", "3x"]]),
        )
    )

    # 7. peak memory of one BF call
    sections.append(
        (
            "Peak memory of one BF call (fresh process; peak resident set during the call, /proc VmHWM reset before it)",
            table(
                ["nc", "combinations", "threads", "RSS before MiB", "peak RSS during the call MiB", "added by the call MiB"],
                [[n, f"{3**n:,}", THREADS, f"{a:.1f}", f"{b:.1f}", f"{b - a:.1f}"] for n, a, b in extra["memory"]],
            ),
        )
    )
    # 8. thread scaling
    sections.append(
        (
            "Thread scaling of one BF call",
            table(
                ["run", "combinations", "1 thread s", "threads", "all threads s", "speed-up", "as many 1-thread processes at once s", "the machine's speed-up"],
                extra["threads"],
            ),
        )
    )

    # 9. the largest brute force
    sections.append(("Largest brute force of the run (synthetic family)", table(["run", "combinations", "threads", "seconds", "PGR"], extra["largest"])))

    # 10. the human-hand study
    hum = []
    for g in dict.fromkeys(df["grasp"][sel(set="human")]):
        at = sel(set="human", grasp=g)
        n = int(df["nc"][at][0])
        hum.append(
            [g, n, f"{int(df['combinations'][at & sel(method='bf')][0]):,}"]
            + [fmt(seconds(at & sel(method=h))) for h in ("bf", "h2", "h3", "h4")]
            + [fmt(MATLAB_HUMAN_BF.get(n))]
        )
    sections.append(
        (
            "Human-hand study (grasps/human_study.yaml, --compat syngrasp)",
            table(["grasp", "nc", "BF combinations", "BF s", "H2 s", "H3 s", "H4 s", "MATLAB BF s (§11)"], hum),
        )
    )

    # 11. pose grid: best cells
    sections.append(
        (
            "Pose grid grasps/cube60.yaml (BF, --compat syngrasp): best cells",
            table(["variation", "cells", "best by PGR: cell, PGR", "best by PGRPoseVar: cell, PGR, PosVar mm, RotVar rad"], extra["grid_best"]),
        )
    )

    # 11b. the three criteria under pose noise, both frames
    sections.append(
        (
            "Pose grid grasps/cube60.yaml with pose noise (BF): the best cell by PGR, by PGRPoseVar and by success probability",
            table(
                ["frame", "cells", "samples per cell", "by PGR: cell, PGR", "by PGRPoseVar: cell, value", "by success: cell, P [95 % Wilson]", "same pose?"],
                extra["criteria"],
            ),
        )
    )

    # 12. shipped examples: BF PGR in both frames
    from urdf import COLUMNS as URDF_COLUMNS
    from urdf import TITLE as URDF_TITLE

    sections.append((URDF_TITLE + " (wall-clock medians, runs interleaved)", table(URDF_COLUMNS, extra["urdf"])))
    from closing import COLUMNS as CLOSING_COLUMNS
    from closing import CONVERGENCE_COLUMNS, CONVERGENCE_TITLE
    from closing import TITLE as CLOSING_TITLE

    sections.append((CLOSING_TITLE + " (one thread, wall-clock medians, runs interleaved)", table(CLOSING_COLUMNS, extra["closing"])))
    sections.append((CONVERGENCE_TITLE, table(CONVERGENCE_COLUMNS, extra["convergence"])))
    sections.append(
        ("Shipped examples (grasps/example.parquet): BF PGR, syngrasp index", table(["grasp", "nc", "default frame", "--compat syngrasp"], extra["examples"]))
    )

    # 13. wall time of whole runs
    sections.append(("Wall time of whole runs", table(["run", "size", "threads", "seconds"], extra["wall"])))

    head = (
        f"<!-- generated by benchmarks/run.py ({extra['mode']} mode): do not edit here; "
        "regenerate with `python benchmarks/run.py --update-docs` -->\n"
        f"Measured {extra['when']}, {extra['mode']} mode, {THREADS} threads on {extra['cpus']} logical CPUs "
        "(shared with other jobs: times are noisy), release build."
    )
    return head + "\n\n" + "\n\n".join(f"#### {title}\n\n{body}" for title, body in sections) + "\n"


def update_docs(summary: str, page: Path = RESULTS) -> None:
    """Replace the block of docs/results.md between BEGIN and END with ``summary``."""
    update_block(summary, BEGIN, END, page)


CLUSTER_BEGIN, CLUSTER_END = "<!-- cluster-bench:begin -->", "<!-- cluster-bench:end -->"


def cluster_bench(data: Path, quick: bool) -> str:
    """Issue 14: one BF on a LocalCluster of THREADS worker processes (1 thread each) against
    the same BF on THREADS local threads, in this run (alternated, the fastest of 3 kept: the
    machine is shared); the per-unit scheduling cost (no-op units
    through the scheduler); the projected time of 18- and 20-contact BFs on 10 and 100 workers.
    Full: the 13-contact LargeDiameter (in the ranges of cluster.range_size); quick: the
    largest Vizzy grasp in ranges of 512."""
    import distributed

    from pgr_cli import cluster, cluster_client, cluster_units
    from pgr_cli.schema import GRASP_SCHEMA

    if quick:
        rows = [mat_to_row(f) for f in find_mat_files([data / "grasps"])]
        row, range_size = max(rows, key=lambda r: len(r["points"])), 512
    else:
        row, range_size = mat_to_row(str(data / "drawn" / "LargeDiameter.mat")), None
    grasps = pa.Table.from_pylist([row], schema=GRASP_SCHEMA)
    settings = pgr_cli.Settings(heuristics=("bf",), compat=True)
    repeats = 1 if quick else 3  # alternated, the fastest of each kept (the machine is shared)
    t_local = t_cluster = math.inf
    with (
        distributed.LocalCluster(n_workers=THREADS, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40) as lc,
        distributed.Client(lc) as client,
    ):
        cluster_client.check_workers(client)
        pgr_cli.evaluate(EXAMPLES, heuristic="h4", client=client)  # warm: every worker has imported pgr
        for _ in range(repeats):
            local, t = timed(lambda: pgr_cli.evaluate(grasps, heuristic="bf", compat=True, threads=THREADS))
            t_local = min(t_local, t)
            on, t = timed(lambda: list(cluster.iter_evaluate_on(client, grasps, settings, range_size=range_size)))
            t_cluster = min(t_cluster, t)
        n = local["n_combinations"][0].as_py()
        units = 200 if quick else 2000
        _, t_units = timed(lambda: client.gather(client.map(cluster_units.identity, range(units), pure=False)))
    same = on[0].column("pgr")[0].as_py() == local["pgr"][0].as_py() and on[0].column("best_states")[0].as_py() == local["best_states"][0].as_py()
    ranges = math.ceil(n / (range_size or cluster.range_size(n)))
    # seconds per combination and thread: the larger of the cluster's (engine overhead included) and the local threads'
    per_comb = max(t_cluster, t_local) * THREADS / n
    per_unit = t_units / units
    overhead = t_cluster / t_local - 1
    title = f"{row['grasp_id']} BF ({len(row['points'])} contacts)"
    out = [
        f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {'quick' if quick else 'full'} mode, "
        f"{THREADS} logical CPUs (shared with other jobs: times are noisy), release build.\n",
        f"#### One BF on a LocalCluster against local threads (same run, the fastest of {repeats} alternated)\n",
        table(
            ["run", "combinations", "ranges", "local threads", "local s", "workers x threads", "cluster s", "overhead", "same result"],
            [[title, f"{n:,}", ranges, THREADS, fmt(t_local), f"{THREADS} x 1", fmt(t_cluster), f"{100 * overhead:+.1f} %", "yes" if same else "NO"]],
        )
        + "\n",
        f"#### Scheduling cost per unit (no-op units through the scheduler, {THREADS} workers)\n",
        table(["units", "seconds", "ms per unit"], [[units, fmt(t_units), f"{1000 * per_unit:.2f}"]]) + "\n",
        f"#### Projected BF time on a cluster ({1e6 * per_comb:.2f} µs per combination and thread: the slower of the two runs above)\n",
        table(
            ["nc", "combinations", "ranges", "10 workers x 1 thread", "100 workers x 1 thread"],
            [
                [
                    nc,
                    f"{3**nc:,}",
                    f"{math.ceil(3**nc / cluster.range_size(3**nc)):,}",
                    *(_duration(max(3**nc * per_comb / w, math.ceil(3**nc / cluster.range_size(3**nc)) * per_unit)) for w in (10, 100)),
                ]
                for nc in (16, 18, 20)
            ],
        )
        + "\n",
    ]
    return "\n".join(out)


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def update_block(text: str, begin: str, end: str, page: Path = RESULTS) -> None:
    """Replace the block of ``page`` (docs/results.md) between ``begin`` and ``end`` with ``text``."""
    content = page.read_text()
    if content.count(begin) != 1 or content.count(end) != 1:
        raise SystemExit(f"{page}: needs exactly one {begin} ... {end} block")
    pattern = re.compile(re.escape(begin) + ".*?" + re.escape(end), re.S)
    page.write_text(pattern.sub(lambda _: f"{begin}\n{text}{end}", content))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="short CI version (a few seconds)")
    ap.add_argument("--out", default="benchmarks/out", help="output folder")
    ap.add_argument("--data", default=os.environ.get("PGR_REFERENCE_DATA", "../shared/data/syngrasp-vizzy"))
    ap.add_argument(
        "--update-docs", "--update-readme", dest="update_docs", action="store_true", help="rewrite the measured-results block of docs/results.md (full mode)"
    )
    ap.add_argument("--cluster", action="store_true", help="only the Dask cluster figures (cluster.md; the cluster block of docs/results.md)")
    args = ap.parse_args()
    if args.update_docs and args.quick:
        ap.error("--update-docs: the docs' figures come from the full mode")
    data, quick = Path(args.data), args.quick
    write_maps = args.update_docs
    if write_maps:
        FIGURES.mkdir(parents=True, exist_ok=True)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    if args.cluster:
        text = cluster_bench(data, quick)
        (out_dir / "cluster.md").write_text(text)
        print(text)
        if args.update_docs:
            update_block(text, CLUSTER_BEGIN, CLUSTER_END)
            print(f"rewrote the {CLUSTER_BEGIN} block of {RESULTS}", file=sys.stderr)
        return
    t_start = time.perf_counter()
    rows: list[dict] = []
    extra: dict = {"when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "cpus": os.cpu_count(), "mode": "quick" if quick else "full", "wall": []}

    vizzy = mat_grasps(data / "grasps")
    rows += run("vizzy132", vizzy, HEURISTICS)
    syn_max = 10 if quick else 14
    rows += run("synthetic", [(f"syn{n:02d}", synthetic(n)) for n in range(3, syn_max + 1)], HEURISTICS)
    drawn = mat_grasps(data / "drawn", DRAWN_13[:1] if quick else DRAWN_13)
    rows += run("drawn13", drawn, ["h4", "h3"] if quick else HEURISTICS)

    # pgr learn: a heuristic per frame from the 132 grasps; the syngrasp-frame one in the
    # time-ratio table; cross-validation, in-sample time and transfer to larger grasps
    extra["learned"], extra["transfer"], extra["curve"] = [], [], []
    larger = [("synthetic", "syn10", synthetic(10))] if quick else [("drawn", g, d) for g, d in drawn]
    for compat in (True, False):
        learned, patterns, learn_seconds, curve = learned_heuristic(vizzy, compat, out_dir)
        frame = "syngrasp" if compat else "none"
        extra["curve"] += [[frame, h, f"{c:.2f}", f"{e:.1f}", f"{v:.1f}", "yes" if v >= e - 1e-9 else "no"] for h, (c, e, v) in sorted(curve.items())]
        timing = run("vizzy132", vizzy, ["bf", "learned", "h4"], compat=compat, patterns=patterns)
        if compat:
            rows += [r for r in timing if r["method"] == "learned"]
            rows += run("synthetic", [(f"syn{n:02d}", synthetic(n)) for n in range(3, syn_max + 1)], ["learned"], patterns=patterns)
            rows += run("drawn13", drawn, ["learned"], patterns=patterns)
        secs = {m: sum(r["seconds"] for r in timing if r["method"] == m) for m in ("bf", "learned", "h4")}
        combos = {m: sum(r["combinations"] for r in timing if r["method"] == m) for m in ("bf", "learned", "h4")}
        bf_pgr = np.array([r["pgr"] for r in timing if r["method"] == "bf"])
        h4_pgr = np.array([r["pgr"] for r in timing if r["method"] == "h4"])
        m = mean_figures(learned.folds)
        extra["learned"].append(
            [
                frame,
                " ".join(pattern_label(p) for p, _ in learned.chosen),
                f"{m['equal_pct']:.1f}",
                f"{m['mean_error_pct']:.2f}",
                f"{m['combination_pct']:.1f}",
                pct(secs["learned"], secs["bf"]),
                f"{100 * equal_pgr(h4_pgr, bf_pgr).mean():.1f}",
                f"{percent_error(h4_pgr, bf_pgr).mean():.2f}",
                pct(secs["h4"], secs["bf"]),
                f"{1e6 * THREADS * secs['learned'] / combos['learned']:.2f}, {1e6 * THREADS * secs['h4'] / combos['h4']:.2f}",
                fmt(learn_seconds),
            ]
        )
        for label, g, d in larger:
            rs = {r["method"]: r for r in run(label, [(g, d)], ["bf", "learned", "h4"], compat=compat, patterns=patterns)}
            b = rs["bf"]
            extra["transfer"].append(
                [frame, label, g, b["nc"]]
                + [pct(rs[h]["pgr"], b["pgr"]) for h in ("learned", "h4")]
                + [pct(rs[h]["seconds"], b["seconds"]) for h in ("learned", "h4")]
            )

    # margin objective: its cost per combination against the syngrasp one
    sample = vizzy[:: 13 if quick else 1]
    margin = run("vizzy132", sample, ["bf", "h4"], objective="margin")
    rows += margin
    names = {g for g, _ in sample}
    syn_rows = [r for r in rows if r["set"] == "vizzy132" and r["objective"] == "syngrasp" and r["method"] in ("bf", "h4") and r["grasp"] in names]
    per = lambda rs: 1e6 * sum(r["seconds"] for r in rs) / max(1, sum(r["admissible"] for r in rs))  # noqa: E731
    extra["margin_cost"] = {"grasps": len(sample), "margin": per(margin), "syngrasp": per(syn_rows)}

    # thread scaling: one BF call on 1 thread, on THREADS, and THREADS one-thread processes at
    # once (the machine's own ceiling); alternated, the fastest of each kept
    name, grasp = ("synthetic nc=9 BF", synthetic(9)) if quick else ("LargeDiameter BF", drawn[0][1])
    one, pool, procs = (min(ts) for ts in zip(*(scaling_run(grasp) for _ in range(1 if quick else 3))))
    extra["threads"] = [
        [name, f"{3 ** len(grasp['points']):,}", fmt(one), THREADS, fmt(pool), f"{one / pool:.2f}x", fmt(procs), f"{THREADS * one / procs:.2f}x"]
    ]

    extra["memory"] = [(n, *peak_memory(n)) for n in ((9,) if quick else (8, 11, 14))]

    # the largest brute force: above the default --max-combinations in full mode
    nc = 9 if quick else 16
    big = run("largest", [(f"syn{nc}", synthetic(nc))], ["bf"], max_combinations=3**nc)[0]
    extra["largest"] = [[f"synthetic nc={nc} BF", f"{big['combinations']:,}", THREADS, fmt(big["seconds"]), f"{big['pgr']:.4f}"]]

    # the human-hand study: grasp table, then BF, H2, H3, H4 (the 12-contact BF in full mode)
    cfg, hand = load_grasp_config(HUMAN_STUDY)
    human = table_grasps(grasp_table(cfg, hand))
    if quick:
        human = [(g, d) for g, d in human if len(d["points"]) <= 9]
    hum_rows, wall = timed(lambda: run("human", human, ["bf", "h2", "h3", "h4"]))
    rows += hum_rows
    extra["loso"] = leave_one_out(human, True) + leave_one_out(human, False)
    extra["wall"].append(["human study, BF + H2 + H3 + H4", f"{len(human)} grasps, nc ≤ {max(len(d['points']) for _, d in human)}", THREADS, fmt(wall)])

    # the pose grid, as shipped (per_side, kmax 5) and SPEC §9's symmetric count (kmax 10)
    grid_cfg, grid_hand = load_posegrid_config(CUBE60)
    if quick:  # the first row of cells (y = -25)
        grid_cfg = grid_cfg.model_copy(
            update={"grid": grid_cfg.grid.model_copy(update={"y": grid_cfg.grid.y.model_copy(update={"stop": grid_cfg.grid.y.start})})}
        )
    extra["grid_best"] = []
    for label, variation in (("per_side, kmax 5 (as shipped)", {}), ("symmetric, kmax 10 (§9)", {"method": "symmetric", "kmax": 10})):
        cfg_v = grid_cfg.model_copy(update={"variation": grid_cfg.variation.model_copy(update=variation)})
        grid, wall = timed(lambda: grid_table(cfg_v, grid_hand, threads=THREADS))
        cells = f"{grid.num_rows} of 56" if quick else str(grid.num_rows)
        extra["wall"].append([f"cube60.yaml grid, {label}", f"{cells} cells", THREADS, fmt(wall)])
        b = best_rows(grid)
        at = lambda r: f"({r['x_mm']:g}, {r['y_mm']:g})"  # noqa: E731
        extra["grid_best"].append(
            [
                label,
                cells,
                f"{at(b['pgr'])}, {b['pgr']['pgr']:.2f}",
                f"{at(b['pgr_pose_var'])}, {b['pgr_pose_var']['pgr']:.2f}, {b['pgr_pose_var']['pos_var_mm']:.2f}, {b['pgr_pose_var']['rot_var_rad']:.2f}",
            ]
        )

    # the pose grid with Monte Carlo pose noise, both frames: do PGR, PGRPoseVar and the
    # success probability pick the same pose? (full mode, --update-docs: the maps too)
    samples = 10 if quick else 200
    extra["criteria"] = []
    for frame, compat in (("syngrasp (as shipped)", "syngrasp"), ("none", None)):
        cfg_n = grid_cfg.model_copy(update={"noise": NoiseSpec(samples=samples, seed=1), "compat": compat})
        grid, wall = timed(lambda: grid_table(cfg_n, grid_hand, threads=THREADS))
        extra["wall"].append(
            [f"cube60.yaml grid with pose noise, {samples} samples per cell, --compat {compat or 'none'}", f"{grid.num_rows} cells", THREADS, fmt(wall)]
        )
        b = best_rows(grid)
        at = lambda r: f"({r['x_mm']:g}, {r['y_mm']:g})"  # noqa: E731
        picks = [at(b[c]) for c in ("pgr", "pgr_pose_var", "p_success")]
        s = b["p_success"]
        extra["criteria"].append(
            [
                frame,
                f"{grid.num_rows}",
                samples,
                f"{picks[0]}, {b['pgr']['pgr']:.2f}",
                f"{picks[1]}, {b['pgr_pose_var']['pgr_pose_var']:.1f}",
                f"{picks[2]}, {s['p_success']:.3f} [{s['p_success_lo']:.3f}, {s['p_success_hi']:.3f}]",
                "all three" if len(set(picks)) == 1 else ("PGRPoseVar = success" if picks[1] == picks[2] else "no"),
            ]
        )
        if write_maps:
            from pgr_cli.pictures import HEATMAPS, heatmap
            from pgr_cli.plots import pyplot

            for col in ("p_success", "pgr_pose_var"):
                title, unit = HEATMAPS[col]
                heatmap(pyplot(), grid, col, f"{title}, --compat {compat or 'none'}", unit, str(FIGURES / f"cube60_{col}_{compat or 'none'}.png"))

    # URDF hands: the Vizzy hand as URDF against its DH file (benchmarks/urdf.py)
    from urdf import urdf_rows

    extra["urdf"] = urdf_rows(3 if quick else 11)

    # grasp execution: surface detection on analytic shapes and meshes (benchmarks/closing.py)
    from closing import closing_rows, convergence_rows

    extra["closing"] = closing_rows(1 if quick else 5)
    extra["convergence"] = convergence_rows(2 if quick else 6)

    # the shipped examples: BF in both frames, and the whole pgr_cli.evaluate of the file
    examples = pq.read_table(EXAMPLES)
    ex = table_grasps(examples)
    pgr_by = {c: {r["grasp"]: r["pgr"] for r in run("examples", ex, ["bf"], compat=c)} for c in (False, True)}
    extra["examples"] = [[g, len(d["points"]), f"{pgr_by[False][g]:.2f}", f"{pgr_by[True][g]:.2f}"] for g, d in ex]
    _, wall = timed(lambda: pgr_cli.evaluate(EXAMPLES, heuristic=["bf", "h2", "h3", "h4"], threads=THREADS))
    extra["wall"].append(["pgr_cli.evaluate(grasps/example.parquet), BF + H2 + H3 + H4", f"{examples.num_rows} grasps", THREADS, fmt(wall)])

    extra["wall"].append(["this benchmark", extra["mode"] + " mode", THREADS, fmt(time.perf_counter() - t_start)])
    pq.write_table(pa.Table.from_pylist(rows), out_dir / "bench.parquet")
    summary = summarise(rows, extra)
    (out_dir / "summary.md").write_text(summary)
    print(summary)
    if args.update_docs:
        update_docs(summary)
        print(f"rewrote the {BEGIN} block of {RESULTS}", file=sys.stderr)


if __name__ == "__main__":
    main()
