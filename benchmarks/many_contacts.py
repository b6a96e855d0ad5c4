"""Grasps of many contacts: BF ground truth against the learned heuristic, H4 and their local
search, per contact count, in both frames.

    python benchmarks/many_contacts.py [--write-config] [--frames none,syngrasp]

The data set is ``grasps/many_contacts.yaml``: contact grasps of the Vizzy hand (9 to 14
contacts, four grasps per count) whose sites (finger, link, fraction along the link) are drawn
from the 36 sites 1..4 x 1..3 x (0.2, 0.5, 0.8) with a fixed seed; ``--write-config`` draws
them again and rewrites the file. The ``drawn/`` 13-contact grasps of the reference data
(``PGR_REFERENCE_DATA`` or ../shared/data/syngrasp-vizzy) come beside it.

Methods, each as a fraction of BF's 3^nc combinations and its PGR against BF's:

* ``learned``: grasps/heuristics/vizzy.yaml (learned on the 3-8-contact Vizzy grasps);
* ``learned + walk``: the first 0.1 % of BF's combinations of that family (``--budget 0.001``),
  then ``--local-search 0.029``: 3 % of BF's in all;
* ``h4``, and ``h4 + walk`` (``--local-search 0.02`` after the whole H4 set).

Prints one markdown table per frame (mean % of BF's PGR, grasps equal to BF within 1e-9
relative, mean % of BF's combinations). Nothing asserts a figure; the figures in
docs/results.md ("Grasps of many contacts") come from this script.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "grasps" / "many_contacts.yaml"
HEURISTIC = REPO / "grasps" / "heuristics" / "vizzy.yaml"
SITES = [(f, link, a) for f in (1, 2, 3, 4) for link in (1, 2, 3) for a in (0.2, 0.5, 0.8)]
COUNTS = range(9, 15)
PER_COUNT = 4
SEED = 33


def config_text() -> str:
    """The text of grasps/many_contacts.yaml: its sites drawn again with the fixed seed."""
    rng = random.Random(SEED)
    lines = [
        "# Grasps of many contacts (benchmarks/many_contacts.py writes this file): contact grasps of",
        "# the Vizzy hand at one posture, 9 to 14 contacts, four per count, the sites (finger, link,",
        "# fraction along the link) drawn with a fixed seed from 1..4 x 1..3 x (0.2, 0.5, 0.8); the",
        "# object centre at the mean of the contacts, every normal towards it (docs/method.md §11).",
        "#   pgr grasp grasps/many_contacts.yaml -o many.parquet",
        "#   pgr evaluate many.parquet -H bf -H grasps/heuristics/vizzy.yaml --local-search 3% -o res.parquet",
        "hand: hands/vizzy.yaml",
        "motors: [2.0, 1.6, 1.6]",
        "contact_grasps:   # contacts: [finger, link, alpha]",
    ]
    for nc in COUNTS:
        for k in range(PER_COUNT):
            sites = sorted(rng.sample(SITES, nc))
            lines.append(f"  - id: vizzy-{nc}-{k + 1}")
            lines.append("    contacts: [" + ", ".join(f"[{f}, {link}, {a}]" for f, link, a in sites) + "]")
    return "\n".join(lines) + "\n"


def write_config() -> None:
    CONFIG.write_text(config_text())
    print(f"wrote {CONFIG}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-config", action="store_true")
    ap.add_argument("--frames", default="none,syngrasp")
    args = ap.parse_args()
    if args.write_config:
        write_config()
    import pyarrow as pa

    from pgr_cli import api
    from pgr_cli.config import load_grasp_config
    from pgr_cli.grasping import grasp_table
    from pgr_cli.syngrasp import find_mat_files, import_syngrasp

    cfg, hand = load_grasp_config(CONFIG)
    table = grasp_table(cfg, hand)
    data = Path(os.environ.get("PGR_REFERENCE_DATA", REPO.parent / "shared" / "data" / "syngrasp-vizzy"))
    drawn = data / "drawn"
    if drawn.is_dir():
        import tempfile

        import pyarrow.parquet as pq

        with tempfile.TemporaryDirectory() as tmp:
            files = [f for f in find_mat_files([drawn]) if Path(f).stem in ("LargeDiameter", "SmallDiameter", "Palmar")]
            import_syngrasp([Path(f) for f in files], Path(tmp) / "d.parquet")
            d = pq.read_table(Path(tmp) / "d.parquet").select(table.column_names).cast(table.schema)
        table = pa.concat_tables([d, table])
    methods = {
        "learned": {"heuristic": str(HEURISTIC)},
        "learned + walk": {"heuristic": str(HEURISTIC), "budget": 0.001, "local_search": 0.029},
        "h4": {"heuristic": "h4"},
        "h4 + walk": {"heuristic": "h4", "local_search": 0.02},
    }
    for frame in args.frames.split(","):
        compat = frame == "syngrasp"
        t = time.perf_counter()
        bf = api.evaluate(table, heuristic="bf", compat=compat).to_pylist()
        bf_s = time.perf_counter() - t
        rows = {name: api.evaluate(table, compat=compat, **opts).to_pylist() for name, opts in methods.items()}
        groups = [("drawn/ 13", [i for i, r in enumerate(bf) if not r["grasp_id"].startswith("vizzy-")])]
        groups += [(f"{nc}", [i for i, r in enumerate(bf) if r["grasp_id"].startswith(f"vizzy-{nc}-")]) for nc in COUNTS]
        groups.append(("all 9-14", [i for i, r in enumerate(bf) if r["grasp_id"].startswith("vizzy-")]))
        print(f"\n#### frame {frame} (BF of all {len(bf)} grasps: {bf_s:.1f} s)\n")
        head = "| contacts | grasps | " + " | ".join(f"{m}: % of BF's PGR, equal, % of BF's combinations" for m in methods) + " |"
        print(head)
        print("|" + "---|" * (2 + len(methods)))
        for label, idx in groups:
            if not idx:
                continue
            cells = []
            for name in methods:
                ratio = [rows[name][i]["pgr"] / bf[i]["pgr"] for i in idx if bf[i]["pgr"] > 0]
                equal = sum(abs(rows[name][i]["pgr"] - bf[i]["pgr"]) <= 1e-9 * abs(bf[i]["pgr"]) for i in idx)
                cost = [rows[name][i]["n_combinations"] / bf[i]["n_combinations"] for i in idx]
                cells.append(f"{100 * sum(ratio) / len(ratio):.1f} %, {equal}/{len(idx)}, {100 * sum(cost) / len(cost):.2f} %")
            print(f"| {label} | {len(idx)} | " + " | ".join(cells) + " |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
