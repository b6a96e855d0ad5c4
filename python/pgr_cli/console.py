"""What ``pgr`` prints: the stdout and stderr consoles (tables whole off a terminal, quiet on
a closed pipe or under ``--quiet``), the progress bar, the one-line ``pgr: error:`` / ``pgr: warning:`` format, and
the summary table of ``pgr evaluate``, and what ``pgr hand show`` says of a hand."""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import EvaluationFailed, InputError
from .vocabulary import FEASIBLE_FLOOR

if TYPE_CHECKING:
    from . import core

log = logging.getLogger("pgr")


class Output:
    """The switches of every command (``pgr --quiet``, ``pgr --no-progress``,
    ``pgr --error-format``): quiet prints only warnings and errors; no progress drops the
    progress bar (shown only on a terminal); the error format is ``text`` (one ``pgr: error:``
    line) or ``json`` (one JSON object per line, :func:`report_error`)."""

    quiet = False
    progress = True
    error_format = "text"


def stderr_console():
    from rich.console import Console

    return Console(stderr=True)


# Off a terminal (a file, a pipe) tables are printed whole: rich would cut them to 80 columns.
_FILE_WIDTH = 1000


def stdout_console():
    from rich.console import Console

    class Stdout(Console):
        def on_broken_pipe(self) -> None:
            """The reader has gone (``pgr compare ... | head -1``): go quiet and let the run
            finish (its files) with its own exit code, as CLI tools do on EPIPE (rich's
            default exits with code 1)."""
            self.quiet = True
            try:
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())  # the interpreter's last flush too
                os.close(devnull)
            except (OSError, ValueError, AttributeError):  # a stdout without a descriptor (tests)
                pass

        def render_str(self, text: str, **kwargs: Any):
            """Every string printed, table cells included: no markup, and the control characters
            a data file may hold (an escape sequence in a heuristic or grasp name) shown escaped."""
            return super().render_str(printable(text), **kwargs)

    console = Stdout(quiet=Output.quiet, markup=False)
    return console if console.is_terminal else Stdout(width=_FILE_WIDTH, quiet=Output.quiet, markup=False)


class Bar:
    """The one progress bar of a command: ``unit`` done of a total that is the command's work
    (combinations, cells, poses, folds), with elapsed time and an estimate of the time left; on
    stderr, only on a terminal, and not under ``--quiet`` or ``--no-progress``."""

    def __init__(self, description: str, total: int | None = None) -> None:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        console = stderr_console()
        self.progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("elapsed"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(),
            console=console,
            disable=Output.quiet or not Output.progress or not console.is_terminal,
            transient=False,
        )
        self.task = self.progress.add_task(description, total=total)

    def __enter__(self) -> Bar:
        self.progress.__enter__()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.progress.__exit__(*exc)

    def update(self, done: int | None = None, total: int | None = None, description: str | None = None) -> None:
        """``done`` of ``total``, a new description (None: unchanged)."""
        kw: dict[str, Any] = {}
        if done is not None:
            kw["completed"] = done
        if total is not None:
            kw["total"] = total
        if description is not None:
            kw["description"] = description
        self.progress.update(self.task, **kw)

    def advance(self, n: int = 1) -> None:
        self.progress.advance(self.task, n)


def one_line(message: str) -> str:
    """A message as one printable line: white space folded, other control characters (a NUL
    or an escape in a file name) shown escaped, as Python writes them."""
    text = " ".join(message.split())
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


MAX_LINE = 16_384  # characters of an error or warning line (a few PATH_MAX-long names fit): a longer one is cut


def bounded(text: str) -> str:
    """``text`` cut to MAX_LINE characters, saying how long it was."""
    if len(text) <= MAX_LINE:
        return text
    return text[:MAX_LINE] + f" ... (cut: {len(text):,} characters)"


def printable(text: str) -> str:
    """``text`` with its line breaks kept, tabs as spaces and every other control character
    shown escaped, as Python writes it."""
    return "".join(c if c.isprintable() or c == "\n" else " " if c == "\t" else repr(c)[1:-1] for c in text)


def error_line(message: str) -> None:
    sys.stderr.write(f"pgr: error: {bounded(one_line(message))}\n")


def report_error(details: dict[str, object]) -> None:
    """An error of the run on stderr: its one line, or with ``--error-format json`` the
    record ``details`` (:meth:`pgr_cli.errors.PgrError.details`) as one line of JSON whose
    ``text`` is that line."""
    if Output.error_format != "json":
        error_line(str(details["text"]))
        return
    import json

    record = {**details, "text": f"pgr: error: {bounded(one_line(str(details['text'])))}"}
    sys.stderr.write(json.dumps(record, ensure_ascii=True, default=str) + "\n")


class WarningFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        return f"pgr: {record.levelname.lower()}: {bounded(one_line(record.getMessage()))}"


class Summary:
    """Per heuristic: grasps, mean PGR (over finite values), seconds, combinations, admissible,
    failed solves, mean max mass; against BF when it ran, the mean % error and the % of equal
    PGRs (as ``pgr compare``); and the (grasp, heuristic) pairs that failed as a whole."""

    COLUMNS = ("grasps", "pgr_count", "pgr_sum", "seconds", "combinations", "admissible", "failed", "mass_count", "mass_sum")
    SHOWN_ERRORS = 20

    def __init__(self, heuristics: tuple[str, ...], label: str, objective: str = "syngrasp", compat: bool = False, max_mass: bool = False) -> None:
        self.totals: dict[str, dict[str, float]] = {h: dict.fromkeys(self.COLUMNS, 0) for h in heuristics}
        self.pgr: dict[str, list[float]] = {h: [] for h in heuristics}  # per grasp, in order
        self.label = label
        self.objective, self.compat, self.max_mass = objective, compat, max_mass
        self.rows = 0  # results rows so far: grasp-major, one per heuristic
        self.errors = 0
        self.pairs_with_failed_solves = 0
        self.undetermined = 0  # combinations of rank 6 left out as not numerically determined
        self.infeasible = 0  # syngrasp rows whose PGR is below the index's feasibility floor
        self.workers: int | None = None  # the Dask cluster's workers (--cluster)

    def add(self, batch) -> None:
        import numpy as np

        names = np.asarray(batch.column("heuristic").to_pylist())
        n_failed = batch.column("n_failed").to_numpy()
        self.pairs_with_failed_solves += int((n_failed > 0).sum())
        for k, (gid, h, message) in enumerate(zip(batch.column("grasp_id").to_pylist(), names, batch.column("error").to_pylist())):
            if message is not None:
                self.errors += 1
                if self.errors <= self.SHOWN_ERRORS:
                    row = (self.rows + k) // len(self.totals)
                    log.warning("%s", InputError(self.label, f"heuristic {h}: {message}", row=row, grasp_id=gid))
        self.rows += batch.num_rows
        pgr = batch.column("pgr").to_numpy(zero_copy_only=False)
        self.undetermined += int(batch.column("n_undetermined").to_numpy().sum())
        if self.objective == "syngrasp":
            self.infeasible += int(((pgr > 0) & (pgr < FEASIBLE_FLOOR)).sum())
        mass = batch.column("max_mass_kg").to_numpy(zero_copy_only=False) if self.max_mass else None
        for h, t in self.totals.items():
            rows = names == h
            finite = pgr[rows][np.isfinite(pgr[rows])]
            self.pgr[h].extend(pgr[rows].tolist())
            t["grasps"] += int(rows.sum())
            t["pgr_count"] += len(finite)
            t["pgr_sum"] += float(finite.sum())
            t["seconds"] += float(batch.column("seconds").to_numpy()[rows].sum())
            t["combinations"] += int(batch.column("n_combinations").to_numpy()[rows].sum())
            t["admissible"] += int(batch.column("n_admissible").to_numpy()[rows].sum())
            t["failed"] += int(n_failed[rows].sum())
            if mass is not None:
                m = mass[rows].astype(float)
                m = m[np.isfinite(m)]
                t["mass_count"] += len(m)
                t["mass_sum"] += float(m.sum())

    def title(self, wall: float) -> str:
        frame = "SynGrasp's frame (--compat syngrasp)" if self.compat else "default frame"
        on = f", {self.workers} Dask workers" if self.workers is not None else ""
        return f"PGR summary: {self.objective} index, {frame} ({wall:.2f} s wall{on})"

    def print(self, console, wall: float, out: Path) -> None:
        from rich.table import Table

        from .compare import equal_pgr, percent_error

        against_bf = "bf" in self.pgr and len(self.pgr) > 1
        names = ["heuristic", "grasps", "mean PGR"] + (["% error vs bf", "% equal to bf"] if against_bf else [])
        names += (["mean max mass (kg)"] if self.max_mass else []) + ["seconds", "combinations", "admissible", "failed"]
        table = Table(title=self.title(wall), caption=self.caption(against_bf), caption_justify="left")
        for name in names:
            if name == "heuristic":
                table.add_column(name, justify="left", no_wrap=True, min_width=max(len(h) for h in self.totals))
            else:
                table.add_column(name, justify="right")
        bf = np.asarray(self.pgr.get("bf", []), dtype=float)
        for h, t in self.totals.items():
            mean = f"{t['pgr_sum'] / t['pgr_count']:.4g}" if t["pgr_count"] else "-"
            row = [h, str(t["grasps"]), mean]
            if against_bf:
                mine = np.asarray(self.pgr[h], dtype=float)
                row += [f"{percent_error(mine, bf).mean():.2f}", f"{100 * equal_pgr(mine, bf).mean():.1f}"] if len(mine) == len(bf) and len(bf) else ["-", "-"]
            if self.max_mass:
                row.append(f"{t['mass_sum'] / t['mass_count']:.3f}" if t["mass_count"] else "-")
            row += [f"{t['seconds']:.3f}", f"{t['combinations']:,}", f"{t['admissible']:,}", f"{t['failed']:,}"]
            table.add_row(*row)
        console.print(table)
        console.print(f"wrote {out}")

    def caption(self, against_bf: bool) -> str:
        lines = []
        if against_bf:
            lines.append("% error: mean over grasps of 100 |PGR_bf − PGR| / PGR_bf; % equal: PGR equal to bf's to 1e-9 (as pgr compare).")
        lines.append(
            "seconds: the core's search time, summed over grasps (threads work in parallel; the wall time is in the title)"
            + ("; the --max-mass search is not in it." if self.max_mass else ".")
        )
        if self.undetermined:
            lines.append(
                f"admissible leaves out {_plural(self.undetermined, 'combination')} of rank 6 whose quality is not numerically "
                "determined (n_undetermined; method §3)."
            )
        if self.infeasible:
            lines.append(
                f"{_plural(self.infeasible, 'pair')} below the feasibility floor {FEASIBLE_FLOOR:.2g}: no combination of the set holds the object (method §4a)."
            )
        if not self.compat and "h4" in self.totals:
            lines.append("h4 finds bf's optimum in SynGrasp's frame (--compat syngrasp); in the default frame it can miss it.")
        return "\n".join(lines)

    def check(self, out: Path) -> None:
        """Warn about failed solves; raise EvaluationFailed (exit 1) if any pair failed."""
        if self.pairs_with_failed_solves:
            log.warning(
                "%d (grasp, heuristic) pairs have combinations whose solve failed; they were scored as inadmissible (column n_failed of %s)",
                self.pairs_with_failed_solves,
                out,
            )
        if self.errors:
            more = f" ({self.errors - self.SHOWN_ERRORS} not listed above)" if self.errors > self.SHOWN_ERRORS else ""
            raise EvaluationFailed(
                f"{self.errors} of {self.rows} (grasp, heuristic) evaluations failed{more}; their rows in {out} have the error column set and PGR NaN"
            )


def _plural(n: int, noun: str) -> str:
    return f"{n:,} {noun}" + ("" if n == 1 else "s")


def pattern_words(pattern) -> str:
    """A pattern triple (None: the rest) as the learn report names it: ``state1 2, state2 3, rest detached``."""
    states = ("sticking", "sliding", "detached")
    words = [f"state{j + 1} {n}" for j, n in enumerate(pattern) if n is not None]
    rest = [states[j] for j, n in enumerate(pattern) if n is None]
    return ", ".join(words + [f"rest {r}" for r in rest])


def print_learned(learned, results, coverage: float, budget: float | None, seconds: float, console) -> None:
    """What ``pgr learn`` prints: the training, the chosen patterns, the cross-validation."""
    from rich.table import Table

    t = learned.training
    source = "bf optima and pattern profiles" if t.profile is not None else "bf optima (no pattern_pgr: ties unseen, no held-out error)"
    floor = FEASIBLE_FLOOR
    infeasible = f" and {learned.n_infeasible} below the feasibility floor {floor:.2g}" if learned.n_infeasible else ""
    held = ": no combination holds their object" if learned.n_infeasible else ""
    console.print(f"learned from {learned.n_grasps} {source} of {results} ({learned.n_skipped} grasps with PGR 0{infeasible} left out{held})")
    for pattern, freq in learned.chosen:
        console.print(f"  {pattern_words(pattern)}: {100 * freq:.1f} % of the optima")
    goal = f"budget {100 * budget:g} % of bf" if budget is not None else f"target {100 * coverage:g} %"
    console.print(f"coverage {100 * learned.reached:.1f} % ({goal}), combinations {100 * learned.in_sample.combination_ratio:.2f} % of bf, in {seconds:.2f} s")
    num = lambda x, d=2: "-" if x is None else f"{x:.{d}f}"  # noqa: E731
    if learned.by_contacts:
        table = Table(title="cross-validation by contacts (trained on the grasps with at most k contacts, held out: more)")
        for name in ("k", "held-out contacts", "grasps", "covered %", "equal %", "mean error %", "combinations % of bf"):
            table.add_column(name, justify="right")
        for c in learned.by_contacts:
            f = c.figures
            table.add_row(
                str(c.trained_max),
                str(c.contacts),
                str(f.grasps),
                num(f.covered_pct, 1),
                num(f.equal_pct, 1),
                num(f.mean_error_pct),
                num(100 * f.combination_ratio),
            )
        console.print(table)
    if not learned.folds:
        return
    from .learn import mean_figures

    table = Table(title=f"{len(learned.folds)}-fold cross-validation by grasp (held out)")
    for name in ("fold", "grasps", "covered %", "equal %", "mean error %", "combinations % of bf"):
        table.add_column(name, justify="right")
    for k, f in enumerate(learned.folds, 1):
        table.add_row(str(k), str(f.grasps), num(f.covered_pct, 1), num(f.equal_pct, 1), num(f.mean_error_pct), num(100 * f.combination_ratio))
    m = mean_figures(learned.folds)
    table.add_row("mean", str(m["grasps"]), num(m["covered_pct"], 1), num(m["equal_pct"], 1), num(m["mean_error_pct"]), num(m["combination_pct"]))
    console.print(table)


def print_pose_noise(stats, cfg, console) -> None:
    """What ``pgr grasp`` prints with noise: per pose, PGR0 and the statistics of its noisy poses."""
    from rich.table import Table

    n = cfg.noise
    table = Table(
        title=f"Pose noise: {n.samples} samples per pose, σ {tuple(n.pos_sigma_mm)} mm, {tuple(n.rot_sigma_deg)} deg, seed {n.seed}",
        caption=f"P(success) = P(PGR ≥ PGR₀ − ψ), ψ = {n.psi if n.psi is not None else cfg.default_psi():g}, with its 95 % Wilson interval; nan where PGR₀ ≤ ψ "
        "(every noisy pose would count as a success).",
        caption_justify="left",
    )
    for name in ("pose", "nc", "PGR", "mean", "q05", "q50", "q95", "P(success) [95 %]", "P(PGR > 0) [95 %]"):
        table.add_column(name, justify="right")
    num = lambda x: "nan" if x is None or x != x else f"{x:.4g}"  # noqa: E731
    ci = lambda p, lo, hi: "nan" if p is None or p != p else f"{p:.3f} [{lo:.3f}, {hi:.3f}]"  # noqa: E731
    for r in stats.to_pylist():
        table.add_row(
            r["grasp_id"],
            str(r["n_contacts"]),
            num(r["pgr"]),
            num(r["noise_pgr_mean"]),
            num(r["noise_pgr_q05"]),
            num(r["noise_pgr_q50"]),
            num(r["noise_pgr_q95"]),
            ci(r["p_success"], r["p_success_lo"], r["p_success_hi"]),
            ci(r["p_hold"], r["p_hold_lo"], r["p_hold_hi"]),
        )
    console.print(table)


def hand_summary(hand: Any, info: core.HandInfo, motors: list[float]) -> list[str]:
    """The lines of ``pgr hand show``: the hand, its motors, each finger's chain of joints
    (mimic joints and whom they follow), every joint's kind, limits, q and row of S at
    ``motors``, and the fingertips (``info``: ``_core.hand_info``)."""
    joints, s = info["joints"], np.asarray(info["synergy"])
    names, fingers = hand.motor_names(), hand.finger_names()
    source = f"{hand.model_kind} {hand.model_path()}, palm '{hand.palm}'" if hand.is_tree else "DH chains"
    out = [
        f"hand {hand.name} ({source}): {len(fingers)} fingers, {len(joints)} joints, {len(names)} motors",
        "motors: " + ", ".join(f"{n} = {m:g}" for n, m in zip(names, motors)),
    ]
    if not info["within_limits"]:
        out.append("warning: a joint is outside its limits at these motor values")
    if getattr(hand, "origins", None):
        out.append("origins from the hand file (verbatim, replacing the URDF's xyz/rpy): " + ", ".join(hand.origins))

    def label(j: int) -> str:
        mimic = info["mimic"][j]
        return joints[j] if mimic is None else f"{joints[j]} (mimics {mimic[0]} x{mimic[1]:g} {mimic[2]:+g})"

    radius = info.get("link_radius", [0.0] * len(fingers))
    shapes = info.get("link_shapes") or []
    for f, cols in enumerate(info["finger_joints"]):
        kinds = [kind for finger, _, kind, *_ in shapes if finger == f]
        parts = [f"link radius {radius[f]:g} mm"] if radius[f] > 0 else []
        if kinds:
            parts.append(
                "collision "
                + ", ".join(
                    f"{kinds.count(k)} {k}{'es' if k == 'box' and kinds.count(k) > 1 else 's' if kinds.count(k) > 1 else ''}" for k in dict.fromkeys(kinds)
                )
            )
        thick = f" ({'; '.join(parts)})" if parts else ""
        out.append(f"finger {f + 1} {fingers[f]}{thick}: " + " -> ".join(label(j) for j in cols))
    width = max(len(n) for n in joints)
    out.append(f"{'joint':<{width}}  {'kind':<10}  {'lower':>8}  {'upper':>8}  {'q':>9}  S row")
    for j, name in enumerate(joints):
        row = " ".join(f"{v:7.4g}" for v in s[j])
        out.append(f"{name:<{width}}  {info['joint_kinds'][j]:<10}  {info['lower'][j]:8.4g}  {info['upper'][j]:8.4g}  {info['joint_angles'][j]:9.4g}  {row}")
    for f, o in enumerate(info["origins"]):
        out.append(f"tip of finger {f + 1} {fingers[f]}: ({o[-1][0]:.3f}, {o[-1][1]:.3f}, {o[-1][2]:.3f}) mm")
    return out
