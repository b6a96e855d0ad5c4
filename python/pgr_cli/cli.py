"""The ``pgr`` command line (Typer): the commands on grasp files and results (evaluate,
import-syngrasp, compare, learn, load-curve) and :func:`run`, which maps every failure to its
one line and exit code: 0 ok, 2 bad input or options, 130 interrupted, 143 terminated. The
grasp-execution commands are in :mod:`pgr_cli.cli_execution`, the application in
:mod:`pgr_cli.cliapp`; the program's entry point is ``__main__.main``."""

from __future__ import annotations

import logging
import os
import sys
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer

from . import vocabulary
from .cliapp import (
    CONTACT,
    HEURISTIC_HELP,
    HEURISTIC_METAVAR,
    LOAD,
    RUN,
    SETS,
    Compat,
    CvBy,
    LearnRest,
    Objective,
    Solver,
    app,
    combinations_option,
    command,
    split_heuristics,
)
from .cliopts import CLUSTER_HELP, DEFAULT_COVERAGE, cluster_client, learn_target, parse_budget, parse_count, parse_numbers
from .console import Bar, Output, Summary, WarningFormatter, report_error, stdout_console
from .errors import InputError, OptionError, PgrError, Stopped, catch_stop_signals, raise_lost_stop, report_stop, restore_signals

if TYPE_CHECKING:  # the Typer installed
    from typer import TyperException as _ClickError

    from .paths import PathLike
else:
    try:  # Typer >= 0.2x vendors click; its ClickException derives from TyperException
        from typer import TyperException as _ClickError
    except ImportError:  # pragma: no cover - older Typer on top of click
        from click import ClickException as _ClickError

log = logging.getLogger("pgr")


@command(
    "evaluate",
    "pgr evaluate grasps/example.parquet -H bf -H h4",
    "pgr evaluate vizzy.parquet -H bf,h2,h3,h4 --compat syngrasp -o results.parquet",
    "pgr evaluate grasps.parquet -H bf --mass 0.5 --max-mass",
)
def evaluate_cmd(
    grasps: Annotated[Path, typer.Argument(metavar="GRASPS.parquet", help="grasp file (Parquet; docs/reference/files.md)", show_default=False)],
    output: Annotated[
        Optional[Path],
        typer.Option(
            "-o",
            "--output",
            metavar="RESULTS.parquet",
            help="results file; default: <grasps stem>_results.parquet beside it",
            show_default=False,
            rich_help_panel=RUN,
        ),
    ] = None,
    heuristic: Annotated[
        list[str],
        typer.Option("--heuristic", "-H", metavar=HEURISTIC_METAVAR, help=f"{HEURISTIC_HELP}; repeatable or comma-separated", rich_help_panel=SETS),
    ] = [vocabulary.DEFAULTS["heuristic"]],  # noqa: B006 - Typer reads the default from here
    objective: Annotated[Objective, typer.Option(help="quality index (docs/method.md §4a, §4b)", rich_help_panel=SETS)] = Objective(
        vocabulary.DEFAULTS["objective"]
    ),
    compat: Annotated[
        Optional[Compat],
        typer.Option(
            help="syngrasp: the reference's frame quirk, state-2 keeps world z (reproduces the paper); \\[default: none]",
            rich_help_panel=SETS,
            show_default=False,
        ),
    ] = None,
    solver: Annotated[Solver, typer.Option(help="minimiser of the syngrasp index", rich_help_panel=SETS)] = Solver(vocabulary.DEFAULTS["solver"]),
    kg: Annotated[int, typer.Option(metavar="K", help="contacts in state 1 for h2/h3", rich_help_panel=SETS)] = vocabulary.DEFAULT_KG,
    budget: Annotated[
        Optional[str], combinations_option("anytime: enumerate at most N combinations, or the fraction F (0.05, 5%) of BF's, of each set, in its order")
    ] = None,
    local_search: Annotated[
        Optional[str],
        combinations_option("after each set but BF's, a tabu search from its best over at most N more combinations, or the fraction F (0.03, 3%) of BF's"),
    ] = None,
    pattern_profile: Annotated[
        bool,
        typer.Option(
            "--pattern-profile",
            metavar="",
            help="bf rows also carry the best quality of every contact-state pattern (one more bf; for pgr learn)",
            rich_help_panel=SETS,
        ),
    ] = False,
    mu: Annotated[
        Optional[float],
        typer.Option(metavar="MU", help=f"friction coefficient \\[default: the file's, else {vocabulary.DEFAULT_MU:g}]", rich_help_panel=CONTACT),
    ] = None,
    fmin: Annotated[
        Optional[float],
        typer.Option(metavar="N", help=f"minimum normal force, N \\[default: the file's, else {vocabulary.DEFAULT_FMIN:g}]", rich_help_panel=CONTACT),
    ] = None,
    fmax: Annotated[
        Optional[float], typer.Option(metavar="N", help=f"maximum force, N \\[default: the file's, else {vocabulary.DEFAULT_FMAX:g}]", rich_help_panel=CONTACT)
    ] = None,
    wrench: Annotated[
        Optional[str],
        typer.Option(
            metavar="FX,FY,FZ,MX,MY,MZ",
            help="external wrench on every object (N, N mm; world frame, about its centre) \\[default: the file's]",
            rich_help_panel=LOAD,
        ),
    ] = None,
    mass: Annotated[
        Optional[float], typer.Option(metavar="KG", help="load every object with its weight: mass in kg under --gravity", rich_help_panel=LOAD)
    ] = None,
    gravity: Annotated[str, typer.Option(metavar="GX,GY,GZ", help="gravity for --mass, m/s², world frame", rich_help_panel=LOAD)] = ",".join(
        f"{g:g}" for g in vocabulary.DEFAULT_GRAVITY
    ),
    max_mass: Annotated[
        bool,
        typer.Option(
            "--max-mass", metavar="", help="also the largest mass each grasp holds (weight along --gravity, to 1 g): column max_mass_kg", rich_help_panel=LOAD
        ),
    ] = False,
    max_mass_cap: Annotated[
        float, typer.Option(metavar="KG", help="--max-mass: largest mass searched", rich_help_panel=LOAD)
    ] = vocabulary.DEFAULT_MAX_MASS_CAP,
    threads: Annotated[int, typer.Option(metavar="N", help="worker threads, 0 = all cores", rich_help_panel=RUN)] = 0,
    max_combinations: Annotated[
        int, typer.Option(parser=parse_count, metavar="N", help="refuse larger enumerations (2e7 style accepted)", rich_help_panel=RUN)
    ] = vocabulary.DEFAULT_MAX_COMBINATIONS,
    cluster: Annotated[Optional[str], typer.Option(metavar="ADDRESS", help=CLUSTER_HELP, rich_help_panel=RUN)] = None,
) -> None:
    """Compute the PGR of every grasp with each heuristic; write a results Parquet file."""
    from .api import Settings, iter_evaluate
    from .io import atomic_parquet_writer, count_rows
    from .paths import check_output
    from .schema import RESULTS_SCHEMA

    heuristic = split_heuristics(heuristic)
    settings = Settings(
        heuristics=heuristic,
        objective=objective.value,
        compat=compat is Compat("syngrasp"),
        kg=kg,
        solver=solver.value,
        mu=mu,
        fmin=fmin,
        fmax=fmax,
        threads=threads,
        max_combinations=max_combinations,
        wrench=None if wrench is None else parse_numbers(wrench, "--wrench"),
        mass=mass,
        gravity=parse_numbers(gravity, "--gravity"),
        budget=None if budget is None else parse_budget(budget),
        local_search=None if local_search is None else parse_budget(local_search, "--local-search"),
        pattern_profile=pattern_profile,
        max_mass=max_mass,
        max_mass_cap=max_mass_cap,
    )
    from .heuristicfile import warn_mismatch

    for learned in settings.learned:
        mismatch = warn_mismatch(learned, settings.compat, settings.objective)
        if mismatch:
            log.warning(mismatch)
    out = output if output is not None else grasps.with_name(f"{grasps.stem}_results.parquet")
    inputs: dict[PathLike, str] = {grasps: "the input file"}
    for h in heuristic:  # every heuristic file given: a copy with the same name and content runs once, but is read
        if h not in vocabulary.HEURISTICS:
            inputs[Path(h)] = "the heuristic file"
    check_output(out, inputs)
    n_grasps = count_rows(grasps)
    if n_grasps == 0:
        raise InputError(os.fspath(grasps), "the file holds no grasps (0 rows)")
    summary = Summary(settings.heuristics, os.fspath(grasps), settings.objective, settings.compat, settings.max_mass)
    started = time.perf_counter()
    with cluster_client(cluster) as client, Bar(f"combinations, 0 of {n_grasps} grasps") as bar, atomic_parquet_writer(out, RESULTS_SCHEMA) as writer:

        def progress(done: int, total: int) -> None:
            raise_lost_stop()
            bar.update(done, total)

        finished = 0
        for batch in iter_evaluate(grasps, settings, progress, client=client):
            writer.write_batch(batch)
            summary.add(batch)
            finished += batch.num_rows // len(settings.heuristics)
            bar.update(description=f"combinations, {finished} of {n_grasps} grasps")
        if client is not None:
            from .cluster_client import workers

            summary.workers = workers(client)
    summary.print(stdout_console(), time.perf_counter() - started, out)
    summary.check(out)


@command("import-syngrasp", "pgr import-syngrasp ../shared/data/syngrasp-vizzy/grasps -o vizzy.parquet")
def import_syngrasp_cmd(
    paths: Annotated[list[Path], typer.Argument(metavar="PATH...", help=".mat files or folders of them", show_default=False)],
    output: Annotated[Path, typer.Option("-o", "--output", metavar="GRASPS.parquet", help="grasp file to write", show_default=False)],
) -> None:
    """Convert SynGrasp .mat grasps (hand + obj structs) to a grasp Parquet file."""
    from .syngrasp import find_mat_files, import_syngrasp

    files = find_mat_files(paths)
    with Bar(".mat files", total=len(files)) as bar:
        count = import_syngrasp(files, output, advance=bar.advance)
    stdout_console().print(f"wrote {count} grasps to {output}")


@command("compare", "pgr compare results.parquet --baseline bf --plots figs/")
def compare_cmd(
    results: Annotated[Path, typer.Argument(metavar="RESULTS.parquet", help="results file of pgr evaluate", show_default=False)],
    baseline: Annotated[str, typer.Option(metavar="NAME", help="heuristic the others are compared with")] = "bf",
    output: Annotated[Optional[Path], typer.Option("-o", "--output", metavar="TABLE.parquet", help="write the table as Parquet", show_default=False)] = None,
    plots: Annotated[Optional[Path], typer.Option(metavar="DIR", help="folder for the PNG plots", show_default=False)] = None,
) -> None:
    """% error (mean, sd, median, max), % equal and time ratio of each heuristic against the baseline."""
    from .compare import align, print_comparison, summarize
    from .io import atomic_write_table, read_table
    from .paths import check_output, check_plots
    from .plots import COMPARE_PLOT_FILES

    inputs: dict[PathLike, str] = {results: "the results file"}
    if output is not None:
        check_output(output, inputs)
    if plots is not None:
        check_plots(plots, COMPARE_PLOT_FILES, {**inputs, **({output: "the -o output"} if output is not None else {})})
    aligned = align(read_table(results), baseline, os.fspath(results))
    stats = summarize(aligned)
    console = stdout_console()
    print_comparison(stats, baseline, console)
    if output is not None:
        atomic_write_table(stats, output)
        console.print(f"wrote {output}")
    if plots is not None:
        from .plots import write_plots

        for path in write_plots(aligned, stats, plots):
            console.print(f"wrote {path}")


@command(
    "learn",
    "pgr evaluate vizzy.parquet -H bf --pattern-profile -o train.parquet",
    "pgr learn train.parquet -o vizzy_heuristic.yaml --coverage 0.9",
    "pgr evaluate new.parquet -H vizzy_heuristic.yaml",
)
def learn_cmd(
    results: Annotated[
        Path, typer.Argument(metavar="RESULTS.parquet", help="results file of pgr evaluate with -H bf (best with --pattern-profile)", show_default=False)
    ],
    output: Annotated[Path, typer.Option("-o", "--output", metavar="HEURISTIC.yaml", help="heuristic file to write (YAML)", show_default=False)],
    coverage: Annotated[
        Optional[float], typer.Option(metavar="F", help=f"fraction of the training optima the patterns must cover, in (0, 1]; default {DEFAULT_COVERAGE:g}")
    ] = None,
    budget: Annotated[
        Optional[float], typer.Option(metavar="F", help="instead of --coverage (not with it): the most coverage within this fraction of BF's combinations")
    ] = None,
    folds: Annotated[int, typer.Option(metavar="K", help="k-fold cross-validation by grasp (0: no cross-validation)")] = 5,
    seed: Annotated[int, typer.Option(metavar="N", help="seed of the folds")] = 0,
    plots: Annotated[Optional[Path], typer.Option(metavar="DIR", help="directory for the coverage-vs-cost plot", show_default=False)] = None,
    rest: Annotated[
        LearnRest,
        typer.Option(
            help="the state of a pattern's rest, the contacts its two counts leave, so that it fits any number of contacts: "
            "detached (state1, state2, rest), sliding (state1, rest, state3), sticking (rest, state2, state3) or any of them"
        ),
    ] = LearnRest("detached"),
    cv_by: Annotated[
        CvBy,
        typer.Option(
            "--cv-by",
            help="cross-validate by grasp (--folds folds) or by contacts: trained on the grasps with at most k contacts, "
            "held out on those with more, for each k but the largest",
        ),
    ] = CvBy("grasp"),
) -> None:
    """Learn a heuristic from the BF optima of RESULTS: greedily the contact-state patterns that
    cover most optima until --coverage (or within --budget); cross-validate it; write it as
    YAML for pgr evaluate -H."""
    from .console import print_learned
    from .heuristicfile import heuristic_text
    from .io import atomic_output
    from .learn import learn
    from .paths import check_output, check_plots
    from .plots import LEARN_PLOT_FILES

    coverage = learn_target(coverage, budget)
    check_output(output, {results: "the results file"})
    if plots is not None:
        check_plots(plots, LEARN_PLOT_FILES, {results: "the results file", output: "the -o output"})
    started = time.perf_counter()
    with Bar("learning and cross-validation folds") as bar:
        learned = learn(results, coverage, budget, folds, seed, progress=bar.update, rest=rest.value, cv_by=cv_by.value)
    seconds = time.perf_counter() - started
    text = heuristic_text(learned.document, output)
    console = stdout_console()
    written = []
    with atomic_output(output) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        if plots is not None:
            from .io import read_table
            from .plots import write_learn_plot

            written = write_learn_plot(learned, read_table(results), plots)
    print_learned(learned, results, coverage, budget, seconds, console)
    for path in [output, *written]:
        console.print(f"wrote {path}")


@command("load-curve", "pgr load-curve grasps.parquet -g a -g b -o curve.png -H h4")
def load_curve_cmd(
    grasps: Annotated[Path, typer.Argument(metavar="GRASPS.parquet", help="grasp file (Parquet)", show_default=False)],
    output: Annotated[Path, typer.Option("-o", "--output", metavar="CURVE.png", help="the plot to write (PNG)", show_default=False)],
    grasp_id: Annotated[list[str], typer.Option("--grasp", "-g", metavar="ID", help="grasp_id of a grasp to plot; repeatable (at most 8)", show_default=False)],
    heuristic: Annotated[str, typer.Option("--heuristic", "-H", metavar=HEURISTIC_METAVAR, help=f"{HEURISTIC_HELP} (one)")] = "bf",
    objective: Annotated[Objective, typer.Option(help="quality index plotted")] = Objective(vocabulary.DEFAULTS["objective"]),
    compat: Annotated[Optional[Compat], typer.Option(help="as evaluate")] = None,
    to: Annotated[Optional[float], typer.Option(metavar="KG", help="largest mass plotted; default 1.25 x the largest max mass, at least 0.1")] = None,
    points: Annotated[int, typer.Option(metavar="N", help="masses plotted, evenly spaced from 0")] = 41,
    gravity: Annotated[str, typer.Option(metavar="GX,GY,GZ", help="gravity, m/s², world frame")] = ",".join(f"{g:g}" for g in vocabulary.DEFAULT_GRAVITY),
    threads: Annotated[int, typer.Option(metavar="N", help="worker threads, 0 = all cores")] = 0,
) -> None:
    """Plot PGR against the object's mass for chosen grasps, with each one's max mass (the
    mass at which no force distribution within the constraints is left, as evaluate --max-mass)."""
    from .api import Settings
    from .loadcurve import load_curve
    from .paths import check_output
    from .plots import write_load_curve

    if len(split_heuristics([heuristic])) != 1:
        raise OptionError("--heuristic", f"one combination set, got {heuristic!r}")
    settings = Settings(
        heuristics=[heuristic],
        objective=objective.value,
        compat=compat is Compat("syngrasp"),
        threads=threads,
        gravity=parse_numbers(gravity, "--gravity"),
        max_mass=True,
    )
    check_output(output, {grasps: "the grasp file", **{Path(x.path): "the heuristic file" for x in settings.learned}})
    curve = load_curve(grasps, grasp_id, settings, to, points)
    write_load_curve(curve, settings, output)
    console = stdout_console()
    for gid, kg in curve.max_mass.items():
        console.print(f"{gid}: holds {kg:.3f} kg ({settings.heuristics[0]}, along gravity {','.join(f'{g:g}' for g in settings.gravity)})")
    console.print(f"wrote {output}")


from . import cli_execution  # noqa: E402, F401 - registers grasp, posegrid and hand show after these commands


def run(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv``; return the exit code (errors are printed as one line)."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(WarningFormatter())
    log.addHandler(handler)
    log.setLevel(logging.INFO)
    log.propagate = False
    previous = catch_stop_signals()
    Output.quiet, Output.progress, Output.error_format = False, True, "text"
    shown = warnings.showwarning

    def as_pgr_warning(message, category, filename, lineno, file=None, line=None) -> None:
        # a library's warning (numpy's RuntimeWarning: overflow, invalid value) as one pgr line
        log.warning("%s (%s)", message, category.__name__)

    warnings.showwarning = as_pgr_warning
    try:
        raise_lost_stop()
        from .io import outputs_together

        with outputs_together():  # a run's outputs appear together, when it has succeeded
            rv = typer.main.get_command(app).main(args=argv, prog_name="pgr", standalone_mode=False)
    except PgrError as e:
        report_error(e.details())
        return e.exit_code
    except _ClickError as e:
        report_error({"code": "usage", "message": e.format_message(), "text": e.format_message()})
        return getattr(e, "exit_code", 2)
    except (Stopped, KeyboardInterrupt, typer.Abort) as e:
        return report_stop(e)
    except RuntimeError as e:
        from . import core

        if not isinstance(e, core.InternalError):
            raise
        report_error({"code": "internal", "message": str(e), "text": str(e)})
        return 1
    finally:
        warnings.showwarning = shown
        restore_signals(previous)
        log.removeHandler(handler)
        log.propagate = True
    return rv if isinstance(rv, int) else 0
