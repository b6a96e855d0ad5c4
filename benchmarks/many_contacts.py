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
  then ``--local-search 0.029``: 3 % of BF's in all (``learned + walk 10 %``: then
  ``--local-search 0.099``);
* ``h4``, and ``h4 + walk`` (``--local-search 0.02`` after the whole H4 set).

Prints one markdown table per frame (mean % of BF's PGR, grasps equal to BF within 1e-9
relative, mean % of BF's combinations). ``--figure`` also draws the cost against the PGR per
contact count (H1-H4, the learned family, and the walk after a 0.1 % prefix of it at several
budgets, 0.5 to 20 %) into docs/figures/many_contacts_FRAME.png. ``--human-set``: the same on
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
WALKS = (0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2)  # --figure: total budgets of "learned + walk"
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


LIMIT = 1 << 26  # max_combinations: BF of 16 contacts (3^16) is above the default


def grasps_of(config: Path) -> list[tuple[str, dict]]:
    """The (id, grasp) pairs a contact-grasp config builds."""
    from pgr_cli.config import load_grasp_config
    from pgr_cli.grasping import grasp_table
    from pgr_cli.schema import row_to_grasp

    cfg, hand = load_grasp_config(config)
    return [(r["grasp_id"], row_to_grasp(r)) for r in grasp_table(cfg, hand).to_pylist()]


def drawn13() -> list[tuple[str, dict]]:
    """The 13-contact grasps of drawn/ in the reference data (none when it is absent)."""
    from pgr_cli.schema import row_to_grasp
    from pgr_cli.syngrasp import mat_to_row

    drawn = Path(os.environ.get("PGR_REFERENCE_DATA", REPO.parent / "shared" / "data" / "syngrasp-vizzy")) / "drawn"
    names = ("LargeDiameter", "SmallDiameter", "Palmar") if drawn.is_dir() else ()
    return [(n, row_to_grasp(mat_to_row(str(drawn / f"{n}.mat")))) for n in names]


def run(grasps: list[tuple[str, dict]], heuristic, compat: bool, **options) -> dict:
    """The core's columns of one heuristic on the grasps."""
    from pgr_cli import core

    return dict(core.evaluate([g for _, g in grasps], [heuristic], compat=compat, max_combinations=LIMIT, **options))


def learned_spec(family: list, label: str) -> dict:
    from pgr_cli.heuristicfile import as_pattern

    return {"kind": "learned", "label": label, "patterns": [as_pattern(p) for p in family]}


def human_training(compat: bool):
    """The human study's BF with the pattern profile, as pgr learn's training data."""
    from pgr_cli import api
    from pgr_cli.config import load_grasp_config
    from pgr_cli.grasping import grasp_table
    from pgr_cli.learn_choice import training_data

    cfg, hand = load_grasp_config(HUMAN_STUDY)
    bf = api.evaluate(grasp_table(cfg, hand), heuristic="bf", compat=compat, pattern_profile=True)
    return bf, training_data(bf, "human")[0]


def compare(title: str, grasps: list[tuple[str, dict]], groups: list[tuple[str, list[int]]], methods: dict, compat: bool) -> dict:
    """BF and each method (name -> (heuristic, options)) on the grasps; prints one table row per
    group of grasp indices (mean % of BF's PGR, grasps equal to BF, mean % of BF's
    combinations); returns BF's columns."""
    import numpy as np

    from pgr_cli.compare import equal_pgr

    t0 = time.perf_counter()
    bf = run(grasps, "bf", compat)
    bf_s = time.perf_counter() - t0
    runs = {name: run(grasps, h, compat, **opts) for name, (h, opts) in methods.items()}
    print(f"\n#### {title} (BF of the {len(grasps)} grasps: {bf_s:.1f} s)\n")
    print("| contacts | grasps | " + " | ".join(methods) + " |")
    print("|" + "---|" * (2 + len(methods)))
    for label, idx in groups:
        cells = []
        for r in runs.values():
            b, h = bf["pgr"][idx], r["pgr"][idx]
            ratio = (h / b)[b > 0]
            cost = r["n_combinations"][idx] / bf["n_combinations"][idx]
            cells.append(f"{100 * ratio.mean():.1f} %, {int(equal_pgr(h, b).sum())}/{len(idx)}, {100 * np.mean(cost):.2f} %")
        print(f"| {label} | {len(idx)} | " + " | ".join(cells) + " |")
    sys.stdout.flush()
    return bf


def figure(frame: str, bf: dict, grasps: list[tuple[str, dict]], compat: bool, groups: list[tuple[str, list[int]]]) -> None:
    """Cost against PGR per contact count: each heuristic's mean % of BF's combinations and of
    BF's PGR; the walk after a 0.1 % prefix of the family at the budgets WALKS."""
    from pgr_cli.heuristicfile import load_heuristic
    from pgr_cli.plots import pyplot, save_figure

    learned = load_heuristic(HEURISTIC).core()
    points = {h: [run(grasps, h, compat)] for h in ("h1", "h2", "h3", "h4")}
    points["learned"] = [run(grasps, learned, compat)]
    points["learned + walk"] = [run(grasps, learned, compat, budget=0.001, local_search=w - 0.001) for w in WALKS]
    plt = pyplot()
    fig, axes = plt.subplots(1, len(groups), figsize=(3.2 * len(groups), 3.6), sharey=True)
    for ax, (label, idx) in zip(axes, groups):
        b = bf["pgr"][idx]
        for name, runs in points.items():
            xs = [100 * (r["n_combinations"][idx] / bf["n_combinations"][idx]).mean() for r in runs]
            ys = [100 * (r["pgr"][idx] / b)[b > 0].sum() / len(idx) for r in runs]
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

    from pgr_cli.compare import equal_pgr
    from pgr_cli.learn_choice import choose

    compat = frame == "syngrasp"
    bf, t = human_training(compat)
    grasps = dict(grasps_of(HUMAN_STUDY))
    truth = {r["grasp_id"]: r for r in bf.to_pylist()}
    every = np.arange(len(t.best))
    print(f"\n#### Human hand, leave one size out, frame {frame} (learned at 90 % on the other sizes; walk: --local-search {HUMAN_WALK})\n")
    print("| left out | nc | family: % of BF's PGR, % of BF's combinations | family + walk: % of BF's PGR, % of BF's combinations |")
    print("|---|---|---|---|")
    hits = [0, 0]
    for i in every:
        gid = t.ids[i]
        spec = learned_spec(choose(t, np.delete(every, i), 0.9).patterns, "loso")
        cells = []
        for k, walk in enumerate((None, HUMAN_WALK)):
            r = run([(gid, grasps[gid])], spec, compat, local_search=walk)
            hits[k] += bool(equal_pgr(r["pgr"], np.array([truth[gid]["pgr"]]))[0])
            cells.append(f"{100 * r['pgr'][0] / truth[gid]['pgr']:.1f} %, {100 * r['n_combinations'][0] / truth[gid]['n_combinations']:.2f} %")
        print(f"| {gid} | {int(t.contacts[i])} | " + " | ".join(cells) + " |")
    print(f"| sizes with BF's PGR | | {hits[0]} of {len(every)} | {hits[1]} of {len(every)} |")


def by_contacts(grasps: list[tuple[str, dict]], counts: range, skip: int = 0) -> list[tuple[str, list[int]]]:
    """The indices of the grasps of each contact count, the first `skip` grasps left out."""
    return [(str(nc), [i for i in range(skip, len(grasps)) if len(grasps[i][1]["points"]) == nc]) for nc in counts]


def human_set(frame: str) -> None:
    """The held-out human set (grasps/many_contacts_human.yaml, 9-16 contacts): the family
    learned at 90 % on the human study's grasps of at most 8 contacts, alone and then with a
    walk (3 % of BF's combinations in all), H4 and H4 with a walk of 2 %."""
    import numpy as np

    from pgr_cli.heuristicfile import pattern_label
    from pgr_cli.learn_choice import choose

    compat = frame == "syngrasp"
    _, t = human_training(compat)
    family = choose(t, np.flatnonzero(t.contacts <= 8), 0.9).patterns
    spec = learned_spec(family, "human<=8")
    grasps = grasps_of(HUMAN_SET.config)
    title = f"Human hand, held-out set of 9-16 contacts, frame {frame} (learned on the study's grasps of at most 8 contacts: {' '.join(map(pattern_label, family))})"
    groups = by_contacts(grasps, HUMAN_SET.counts)
    compare(title, grasps, groups + [("all 9–16", list(range(len(grasps))))], methods(spec), compat)


def methods(learned) -> dict:
    """The methods compared with BF: name -> (heuristic, options)."""
    return {
        "learned": (learned, {}),
        "learned + walk": (learned, {"budget": 0.001, "local_search": 0.029}),
        "learned + walk 10 %": (learned, {"budget": 0.001, "local_search": 0.099}),
        "h4": ("h4", {}),
        "h4 + walk": ("h4", {"local_search": 0.02}),
    }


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
    from pgr_cli.heuristicfile import load_heuristic

    drawn = drawn13()
    grasps = drawn + grasps_of(VIZZY_SET.config)
    groups = ([("drawn/ 13", list(range(len(drawn))))] if drawn else []) + by_contacts(grasps, VIZZY_SET.counts, skip=len(drawn))
    everyone = list(range(len(drawn), len(grasps)))
    for frame in args.frames.split(","):
        compat = frame == "syngrasp"
        bf = compare(f"frame {frame}", grasps, groups + [("all 9–14", everyone)], methods(load_heuristic(HEURISTIC).core()), compat)
        if args.figure:
            figure(frame, bf, grasps, compat, groups)
        if args.human:
            human(frame)
        if args.human_set:
            human_set(frame)


if __name__ == "__main__":
    main()
