"""Instructions per admissible combination, counted by callgrind, against an
analytic count of the arithmetic the kernel does (the physical reference).

    python benchmarks/instructions.py [--core PATH/_core.abi3.so] [--data DIR]

Needs valgrind (callgrind and callgrind_annotate); not part of CI (a few minutes: callgrind runs
the core about 50 times slower). Each case is one ``_core.evaluate`` call on one thread, in a
child process under callgrind; the counts are the inclusive instructions of the search
(``pgr::search::search_prefix``) and of its two halves, the quasistatic maps
(``Workspace::admit``, ``run_lanes`` and ``lane_forces`` in a search; ``Workspace::forces`` in
earlier builds) and the objective (Newton's ``newton`` or Clarabel's ``solve_with`` /
``solve``), divided by the admissible combinations the call reports. Instruction counts do not
depend on the machine's load, so two builds compare exactly (``--core`` loads another build of
the extension, e.g. one saved before a change).

The analytic count is of multiply-adds in the maps of SPEC §3.5 as the core forms them, for nq
joints, nz synergies, r = nz internal-force directions and m kept force rows (the average over
BF's combinations, 4 nc / 3), plus the prefix sums of the contact shares (1.5 contacts change
per step on average in BF's odometer order). It leaves out square roots, divisions, comparisons
and index arithmetic.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

CHILD = r"""
import importlib.util, json, sys
core_path, case, data = sys.argv[1:4]
if core_path:
    spec = importlib.util.spec_from_file_location("pgr_cli._core", core_path)
    core = importlib.util.module_from_spec(spec); spec.loader.exec_module(core)
    sys.modules["pgr_cli._core"] = core
from pgr_cli import _core
sys.path.insert(0, {bench!r})
if case.startswith("syn"):
    from run import synthetic
    grasps, objective = [synthetic(int(case[3:]))], "syngrasp"
else:
    from pgr_cli.schema import row_to_grasp
    from pgr_cli.syngrasp import find_mat_files, mat_to_row
    grasps = [row_to_grasp(mat_to_row(f)) for f in find_mat_files([data + "/grasps"])][::12]
    objective = case.split("-")[1]
o = _core.evaluate(grasps, ["bf"], objective=objective, compat=False, threads=1)
print(json.dumps({{"admissible": int(sum(o["n_admissible"])), "nc": [len(g["points"]) for g in grasps],
                  "nq": int(grasps[0]["jacobian"].shape[1]), "nz": int(grasps[0]["synergy"].shape[1])}}))
"""

CASES = {
    "syn10": "synthetic 10-contact grasp (Vizzy hand), BF, syngrasp index",
    "vizzy12-syngrasp": "every 12th of the 132 Vizzy grasps, BF, syngrasp index",
    "vizzy12-margin": "the same grasps, BF, margin index",
}
FUNCTIONS = {
    # the whole search: search_prefix, or search_span where search_prefix is inlined (the
    # largest of them, as one includes the other)
    "search": r"pgr::search::search_(?:prefix|span)",
    # a search maps through admit / run_lanes / lane_forces (since the seventh session), a single
    # combination and earlier builds through forces: the sum over the names found
    "maps": r"pgr::quasistatic::workspace::Workspace::(forces|admit|run_lanes|lane_forces)",
    "newton": r"pgr::objective::syngrasp::newton",
    "clarabel": r"pgr::objective::conic::solve(_with)?",
}


def maps_multiply_adds(nc: float, nq: int, nz: int) -> float:
    """Multiply-adds of the quasistatic maps of one combination (see the module docstring)."""
    m, r = 4 * nc / 3, nz
    return (
        21 * nq  # L⁻¹ B, a 6 x nq triangular solve
        + 6 * nq * (nq + 1) / 2  # Uq = C − Yᵀ Y (upper triangle)
        + nq**3 / 6  # Cholesky of M (nq x nq)
        + nz * nq**2  # W = M⁻¹ Kq S, nz solves
        + 2 * nz**2 * nq  # Sᵀ Uq W and V = W Y
        + 6 * nz * nq
        + 36 * nz  # T = B V and A⁻¹ T
        + m * nz * (nq + 6)  # P = Kc (Jc V − Gcᵀ T)
        + 2 * m * r * nz  # orthonormal range of P
        + 1.5 * (36 + 6 * nq + nq**2)
    )  # prefix sums of A, B, C


def measure(case: str, core: str, data: str) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "cg.out")
        child = CHILD.format(bench=str(REPO / "benchmarks"))
        proc = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-c", child, core, case, data],
            capture_output=True,
            text=True,
            check=True,
        )
        info = json.loads(proc.stdout.strip().splitlines()[-1])
        text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", out], capture_output=True, text=True, check=True).stdout
    counts = {}
    for key, pattern in FUNCTIONS.items():
        by_name: dict[str, int] = {}
        for line in text.splitlines():
            fields = line.split()
            found = fields and re.search(r"\?\?\?:(" + pattern + r") \[", line)
            if found:
                name = found.group(1)
                by_name[name] = max(by_name.get(name, 0), int(fields[0].replace(",", "")))
        if key == "maps" and len(by_name) > 1:
            # forces (a single combination, the PCR) runs admit, run_lanes and lane_forces, which
            # are listed with it: count them once
            by_name.pop("pgr::quasistatic::workspace::Workspace::forces", None)
        total = max(by_name.values(), default=0) if key == "search" else sum(by_name.values())
        counts[key] = total / max(1, info["admissible"])
    return info | {"per_admissible": counts}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--core", default="", help="path of another build of the extension (default: the installed one)")
    ap.add_argument("--data", default=os.environ.get("PGR_REFERENCE_DATA", str(REPO.parent / "shared" / "data" / "syngrasp-vizzy")))
    args = ap.parse_args()
    if not (shutil.which("valgrind") and shutil.which("callgrind_annotate")):
        sys.exit("benchmarks/instructions.py: valgrind (callgrind, callgrind_annotate) is needed")
    print("| case | admissible | search | quasistatic maps | objective | maps: multiply-adds (analytic) | maps: instructions per multiply-add |")
    print("|---|---|---|---|---|---|---|")
    for case, label in CASES.items():
        r = measure(case, args.core, args.data)
        c = r["per_admissible"]
        objective = c["clarabel"] if case.endswith("margin") else c["newton"]
        nc = sum(r["nc"]) / len(r["nc"])
        model = maps_multiply_adds(nc, r["nq"], r["nz"])
        print(f"| {label} | {r['admissible']:,} | {c['search']:,.0f} | {c['maps']:,.0f} | {objective:,.0f} | {model:,.0f} | {c['maps'] / model:.1f} |")


if __name__ == "__main__":
    main()
