"""Grasps of many contacts: BF ground truth against the learned heuristic, H4 and their local
search, per contact count, in both frames.

    python benchmarks/many_contacts.py [--write-config] [--frames none,syngrasp] [--figure] [--human]

The data sets are ``grasps/many_contacts.yaml`` (contact grasps of the Vizzy hand, 9 to 14
contacts, four grasps per count, sites (finger, link, fraction along the link) from the 36 sites
1..4 x 1..3 x (0.2, 0.5, 0.8)) and ``grasps/many_contacts_human.yaml`` (the human hand, 9 to 16
contacts, two per count, from 1..5 x 2..4 x (0.2, 0.5, 0.8)), the sites drawn with a fixed
seed; ``--write-config`` draws them again and rewrites the files. The ``drawn/`` 13-contact grasps of the reference data
(``PGR_REFERENCE_DATA`` or ../shared/data/syngrasp-vizzy) come beside it.

Methods, each as a fraction of BF's 3^nc combinations and its PGR against BF's:

* ``learned``: grasps/heuristics/vizzy.yaml (learned on the 3-8-contact Vizzy grasps);
* ``learned + walk``: the first 0.1 % of BF's combinations of that family (``--budget 0.001``),
  then ``--local-search 0.029``: 3 % of BF's in all;
* ``h4``, and ``h4 + walk`` (``--local-search 0.02`` after the whole H4 set).

Prints one markdown table per frame (mean % of BF's PGR, grasps equal to BF within 1e-9
relative, mean % of BF's combinations). ``--figure`` also draws the cost against the PGR per
contact count (H1-H4, the learned family, and the walk after a 0.1 % prefix of it at several
budgets) into docs/figures/many_contacts_FRAME.png. ``--human-set``: the same on
grasps/many_contacts_human.yaml (the human hand, 9 to 16 contacts, two per count) with a family
learned on the human study's grasps of at most 8 contacts. ``--human``: the human study
(grasps/human_study.yaml), leave one size out: learn at 90 % coverage on the other sizes (bf with
the pattern profile), evaluate the left-out size with the family and with the family then
``--local-search 1000``. Nothing asserts a figure; the figures in docs/results.md ("Grasps of
many contacts") come from this script.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import time
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HUMAN_STUDY = REPO / "grasps" / "human_study.yaml"
FIGURES = REPO / "docs" / "figures"
WALKS = (0.005, 0.01, 0.02, 0.03, 0.05)  # --figure: total budgets of "learned + walk"
HUMAN_WALK = 1000  # --human: the walk after the family
HEURISTIC = REPO / "grasps" / "heuristics" / "vizzy.yaml"
SEED = 33


@dataclass(frozen=True)
class DataSet:
    """A config of contact grasps of one hand at one posture, its sites drawn with SEED."""

    name: str
    config: Path
    hand: str
    motors: str
    sites: list[tuple[int, int, float]]
    counts: range
    per_count: int

    def text(self) -> str:
        """The config's text: its sites drawn again with the fixed seed."""
        rng = random.Random(SEED)
        fingers = sorted({f for f, _, _ in self.sites})
        links = sorted({link for _, link, _ in self.sites})
        alphas = sorted({a for _, _, a in self.sites})
        lines = [
            "# Grasps of many contacts (benchmarks/many_contacts.py --write-config writes this file):",
            f"# contact grasps of the {self.name} hand at one posture, {self.counts[0]} to {self.counts[-1]} contacts, {self.per_count} per",
            "# count, the sites (finger, link, fraction along the link) drawn with a fixed seed from",
            f"# fingers {fingers[0]}..{fingers[-1]} x links {links[0]}..{links[-1]} x {tuple(alphas)}; the object centre at the mean",
            "# of the contacts, every normal towards it (docs/method.md §11).",
            f"#   pgr grasp grasps/{self.config.name} -o many.parquet",
            "#   pgr evaluate many.parquet -H bf -H h4 --local-search 2% -o res.parquet",
            f"hand: {self.hand}",
            f"motors: {self.motors}",
            "contact_grasps:   # contacts: [finger, link, alpha]",
        ]
        for nc in self.counts:
            for k in range(self.per_count):
                sites = sorted(rng.sample(self.sites, nc))
                lines.append(f"  - id: {self.name}-{nc}-{k + 1}")
                lines.append("    contacts: [" + ", ".join(f"[{f}, {link}, {a}]" for f, link, a in sites) + "]")
        return "\n".join(lines) + "\n"


VIZZY_SET = DataSet(
    "vizzy",
    REPO / "grasps" / "many_contacts.yaml",
    "hands/vizzy.yaml",
    "[2.0, 1.6, 1.6]",
    [(f, link, a) for f in (1, 2, 3, 4) for link in (1, 2, 3) for a in (0.2, 0.5, 0.8)],
    range(9, 15),
    4,
)
HUMAN_SET = DataSet(
    "human",
    REPO / "grasps" / "many_contacts_human.yaml",
    "hands/human.yaml",
    "[0, 0, 0]",
    [(f, link, a) for f in (1, 2, 3, 4, 5) for link in (2, 3, 4) for a in (0.2, 0.5, 0.8)],
    range(9, 17),
    2,
)
SETS = (VIZZY_SET, HUMAN_SET)


def write_config() -> None:
    for d in SETS:
        d.config.write_text(d.text())
        print(f"wrote {d.config}")


def equal(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * abs(b)


def figure(frame: str, bf: list[dict], table, compat: bool, groups: list[tuple[str, list[int]]]) -> None:
    """Cost against PGR per contact count: each heuristic's mean % of BF's combinations and of
    BF's PGR; the walk after a 0.1 % prefix of the family at the budgets WALKS."""
    from pgr_cli import api
    from pgr_cli.plots import pyplot, save_figure

    points: dict[str, list[list[dict]]] = {h: [api.evaluate(table, heuristic=h, compat=compat).to_pylist()] for h in ("h1", "h2", "h3", "h4")}
    points["learned"] = [api.evaluate(table, heuristic=str(HEURISTIC), compat=compat).to_pylist()]
    points["learned + walk"] = [api.evaluate(table, heuristic=str(HEURISTIC), compat=compat, budget=0.001, local_search=w - 0.001).to_pylist() for w in WALKS]
    plt = pyplot()
    fig, axes = plt.subplots(1, len(groups), figsize=(3.2 * len(groups), 3.6), sharey=True)
    for ax, (label, idx) in zip(axes, groups):
        for name, runs in points.items():
            xs = [100 * sum(r[i]["n_combinations"] / bf[i]["n_combinations"] for i in idx) / len(idx) for r in runs]
            ys = [100 * sum(r[i]["pgr"] / bf[i]["pgr"] for i in idx if bf[i]["pgr"] > 0) / len(idx) for r in runs]
            ax.plot(xs, ys, "o-" if len(runs) > 1 else "o", label=name)
        ax.set_xscale("log")
        ax.set_title(f"{label} contacts" if label[0].isdigit() else label)
        ax.set_xlabel("% of BF's combinations")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("% of BF's PGR (mean)")
    axes[-1].legend(fontsize=7, loc="lower right")
    fig.suptitle(f"Grasps of many contacts, cost against PGR ({'--compat syngrasp' if compat else 'default frame'})")
    out = FIGURES / f"many_contacts_{frame}.png"
    save_figure(fig, str(out))
    print(f"wrote {out}")


def human(frame: str) -> None:
    """Leave one size out on the human study: the family learned on the others, alone and then
    with a walk of HUMAN_WALK combinations."""
    import numpy as np

    from pgr_cli import api, core
    from pgr_cli.config import load_grasp_config
    from pgr_cli.grasping import grasp_table
    from pgr_cli.learn_choice import choose, training_data
    from pgr_cli.schema import row_to_grasp

    compat = frame == "syngrasp"
    cfg, hand = load_grasp_config(HUMAN_STUDY)
    table = grasp_table(cfg, hand)
    bf = api.evaluate(table, heuristic="bf", compat=compat, pattern_profile=True)
    t, _, _ = training_data(bf, "human")
    truth = {r["grasp_id"]: r for r in bf.to_pylist()}
    rows = {r["grasp_id"]: r for r in table.to_pylist()}
    every = np.arange(len(t.best))
    print(f"\n#### Human hand, leave one size out, frame {frame} (learned at 90 % on the other sizes; walk: --local-search {HUMAN_WALK})\n")
    print("| left out | nc | family: % of BF's PGR, % of BF's combinations | family + walk: % of BF's PGR, % of BF's combinations |")
    print("|---|---|---|---|")
    hits = [0, 0]
    for i in every:
        gid = t.ids[i]
        patterns = [tuple(p) if len(p) == 3 else (p[0], p[1], None) for p in choose(t, np.delete(every, i), 0.9).patterns]
        spec = {"kind": "learned", "label": "loso", "patterns": patterns}
        grasp = row_to_grasp(rows[gid])
        cells = []
        for k, walk in enumerate((None, HUMAN_WALK)):
            r = core.evaluate([grasp], [spec], compat=compat, local_search=walk)
            pgr, n = float(r["pgr"][0]), int(r["n_combinations"][0])
            hits[k] += equal(pgr, truth[gid]["pgr"])
            cells.append(f"{100 * pgr / truth[gid]['pgr']:.1f} %, {100 * n / truth[gid]['n_combinations']:.2f} %")
        print(f"| {gid} | {int(t.contacts[i])} | " + " | ".join(cells) + " |")
    print(f"| sizes with BF's PGR | | {hits[0]} of {len(every)} | {hits[1]} of {len(every)} |")


def human_set(frame: str) -> None:
    """The held-out human set (grasps/many_contacts_human.yaml, 9-16 contacts): the family
    learned at 90 % on the human study's grasps of at most 8 contacts, alone and then with a
    walk (3 % of BF's combinations in all), H4 and H4 with a walk of 2 %."""
    import numpy as np

    from pgr_cli import api, core
    from pgr_cli.config import load_grasp_config
    from pgr_cli.grasping import grasp_table
    from pgr_cli.learn_choice import choose, training_data
    from pgr_cli.schema import row_to_grasp

    compat = frame == "syngrasp"
    cfg, hand = load_grasp_config(HUMAN_STUDY)
    study = api.evaluate(grasp_table(cfg, hand), heuristic="bf", compat=compat, pattern_profile=True)
    t, _, _ = training_data(study, "human")
    family = choose(t, np.flatnonzero(t.contacts <= 8), 0.9).patterns
    spec = {"kind": "learned", "label": "human<=8", "patterns": [tuple(p) if len(p) == 3 else (p[0], p[1], None) for p in family]}
    cfg, hand = load_grasp_config(HUMAN_SET.config)
    grasps = [row_to_grasp(r) for r in grasp_table(cfg, hand).to_pylist()]
    contacts = [len(g["points"]) for g in grasps]
    t0 = time.perf_counter()
    bf = core.evaluate(grasps, ["bf"], compat=compat, max_combinations=1 << 26)
    bf_s = time.perf_counter() - t0
    methods = {
        "learned": ([spec], {}),
        "learned + walk": ([spec], {"budget": 0.001, "local_search": 0.029}),
        "h4": (["h4"], {}),
        "h4 + walk": (["h4"], {"local_search": 0.02}),
    }
    runs = {name: core.evaluate(grasps, hs, compat=compat, max_combinations=1 << 26, **opts) for name, (hs, opts) in methods.items()}
    print(
        f"\n#### Human hand, held-out set of 9-16 contacts, frame {frame} (learned on the study's grasps of at most 8 contacts: {' '.join(map(str, spec['patterns']))}; BF of the {len(grasps)} grasps: {bf_s:.1f} s)\n"
    )
    print("| contacts | grasps | " + " | ".join(methods) + " |")
    print("|" + "---|" * (2 + len(methods)))
    groups = [(str(nc), [i for i, c in enumerate(contacts) if c == nc]) for nc in HUMAN_SET.counts] + [("all 9–16", list(range(len(grasps))))]
    for label, idx in groups:
        cells = []
        for name in methods:
            r = runs[name]
            ratio = [r["pgr"][i] / bf["pgr"][i] for i in idx if bf["pgr"][i] > 0]
            same = sum(equal(r["pgr"][i], bf["pgr"][i]) for i in idx)
            cost = [r["n_combinations"][i] / bf["n_combinations"][i] for i in idx]
            cells.append(f"{100 * sum(ratio) / len(ratio):.1f} %, {same}/{len(idx)}, {100 * sum(cost) / len(cost):.2f} %")
        print(f"| {label} | {len(idx)} | " + " | ".join(cells) + " |")
    sys.stdout.flush()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-config", action="store_true")
    ap.add_argument("--frames", default="none,syngrasp")
    ap.add_argument("--figure", action="store_true")
    ap.add_argument("--human", action="store_true")
    ap.add_argument("--human-set", action="store_true")
    args = ap.parse_args()
    if args.write_config:
        write_config()
    import pyarrow as pa

    from pgr_cli import api
    from pgr_cli.config import load_grasp_config
    from pgr_cli.grasping import grasp_table
    from pgr_cli.syngrasp import find_mat_files, import_syngrasp

    cfg, hand = load_grasp_config(VIZZY_SET.config)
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
        groups += [(f"{nc}", [i for i, r in enumerate(bf) if r["grasp_id"].startswith(f"vizzy-{nc}-")]) for nc in VIZZY_SET.counts]
        groups = [g for g in groups if g[1]]
        everyone = [i for i, r in enumerate(bf) if r["grasp_id"].startswith("vizzy-")]
        print(f"\n#### frame {frame} (BF of all {len(bf)} grasps: {bf_s:.1f} s)\n")
        print("| contacts | grasps | " + " | ".join(methods) + " |")
        print("|" + "---|" * (2 + len(methods)))
        for label, idx in groups + [("all 9–14", everyone)]:
            cells = []
            for name in methods:
                ratio = [rows[name][i]["pgr"] / bf[i]["pgr"] for i in idx if bf[i]["pgr"] > 0]
                same = sum(equal(rows[name][i]["pgr"], bf[i]["pgr"]) for i in idx)
                cost = [rows[name][i]["n_combinations"] / bf[i]["n_combinations"] for i in idx]
                cells.append(f"{100 * sum(ratio) / len(ratio):.1f} %, {same}/{len(idx)}, {100 * sum(cost) / len(cost):.2f} %")
            print(f"| {label} | {len(idx)} | " + " | ".join(cells) + " |")
        sys.stdout.flush()
        if args.figure:
            figure(frame, bf, table, compat, groups)
        if args.human:
            human(frame)
        if args.human_set:
            human_set(frame)


if __name__ == "__main__":
    main()
