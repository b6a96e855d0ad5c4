"""The grasp-execution commands: ``pgr grasp`` (close a hand on objects, with pose noise),
``pgr posegrid`` (the pose-uncertainty grid) and ``pgr hand show``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from .cliapp import HEURISTIC_HELP, HEURISTIC_METAVAR, Compat, Objective, command, examples, hand_app, split_heuristics
from .cliopts import CLUSTER_HELP, cluster_client, parse_count
from .console import Bar, print_pose_noise, stdout_console
from .errors import OptionError, Stopped, raise_lost_stop
from .limits import DEFAULT_MAX_CELLS, DEFAULT_MAX_POSES, DEFAULT_MAX_SAMPLES


@command("grasp", "pgr grasp grasps/example.yaml -o grasps.parquet", "pgr grasp grasps/example.yaml -o grasps.parquet --noise")
def grasp_cmd(
    config: Annotated[Path, typer.Argument(metavar="CONFIG.yaml", help="grasp config (YAML: hand, object, poses; docs/reference/yaml.md)", show_default=False)],
    output: Annotated[Path, typer.Option("-o", "--output", metavar="GRASPS.parquet", help="grasp file to write", show_default=False)],
    max_poses: Annotated[int, typer.Option(parser=parse_count, metavar="N", help="refuse configs with more poses (or contact grasps)")] = DEFAULT_MAX_POSES,
    noise: Annotated[
        bool, typer.Option("--noise", metavar="", help="also score each pose under Monte Carlo pose noise (the config's noise section, else its defaults)")
    ] = False,
    noise_output: Annotated[
        Optional[Path],
        typer.Option(
            "--noise-output", metavar="NOISE.parquet", help="the pose-noise table (Parquet); default <output stem>_noise.parquet beside it", show_default=False
        ),
    ] = None,
    threads: Annotated[int, typer.Option(metavar="N", help="worker threads, 0 = all cores")] = 0,
) -> None:
    """Close the hand on the object at each pose of CONFIG; write the grasps (grasp schema).
    With noise, also each pose's PGR under Monte Carlo pose noise (a second table)."""
    from .config import NoiseSpec, load_grasp_config
    from .grasping import grasp_table, pose_noise_table
    from .io import atomic_output, atomic_write_table
    from .paths import check_output

    cfg, hand = load_grasp_config(config)
    if noise and cfg.noise is None:
        if cfg.poses is None:
            raise cfg.error(("contact_grasps",), "--noise perturbs object poses: it needs 'poses', not 'contact_grasps'")
        cfg = cfg.model_copy(update={"noise": NoiseSpec()})
    check_output(output, cfg.inputs())
    noise_out = None
    if cfg.noise is not None:
        noise_out = noise_output if noise_output is not None else output.with_name(f"{output.stem}_noise.parquet")
        check_output(noise_out, {**cfg.inputs(), output: "the -o output"}, "--noise-output")
    with Bar("poses closed on") as bar:
        table = grasp_table(cfg, hand, max_poses, threads, bar.update)
    console = stdout_console()
    if noise_out is None:
        atomic_write_table(table, output)
        console.print(f"wrote {table.num_rows} grasps to {output}")
        return
    assert cfg.noise is not None  # a noise output is written with a noise section
    with Bar(f"grasps scored (each pose and its {cfg.noise.samples} noisy samples)") as bar:
        stats = pose_noise_table(cfg, hand, threads, bar.update)
    with atomic_output(output) as tmp:  # both files or neither
        import pyarrow.parquet as pq

        pq.write_table(table, tmp)
        atomic_write_table(stats, noise_out)
    print_pose_noise(stats, cfg, console)
    console.print(f"wrote {table.num_rows} grasps to {output} and their noise statistics to {noise_out}")


@command("posegrid", "pgr posegrid grasps/cube60.yaml -o grid.parquet --plots figs/", "pgr posegrid grasps/cube60.yaml -o grid.parquet --noise -H h4")
def posegrid_cmd(
    config: Annotated[Path, typer.Argument(metavar="CONFIG.yaml", help="pose-grid study (YAML; docs/reference/yaml.md)", show_default=False)],
    output: Annotated[Path, typer.Option("-o", "--output", metavar="GRID.parquet", help="GRID file to write", show_default=False)],
    plots: Annotated[Optional[Path], typer.Option(metavar="DIR", help="folder for the heatmaps and the 3D grasp picture", show_default=False)] = None,
    heuristic: Annotated[
        Optional[str],
        typer.Option("--heuristic", "-H", metavar=HEURISTIC_METAVAR, help=f"{HEURISTIC_HELP} \\[default: the file's, else bf]", show_default=False),
    ] = None,
    objective: Annotated[Optional[Objective], typer.Option(help="quality index \\[default: the file's, else syngrasp]", show_default=False)] = None,
    compat: Annotated[
        Optional[Compat],
        typer.Option(help="syngrasp: the reference's frame quirk (state-2 keeps world z); none: off \\[default: the file's]", show_default=False),
    ] = None,
    threads: Annotated[int, typer.Option(metavar="N", help="worker threads, 0 = all cores")] = 0,
    max_cells: Annotated[int, typer.Option(parser=parse_count, metavar="N", help="refuse larger grids")] = DEFAULT_MAX_CELLS,
    max_samples: Annotated[
        int, typer.Option(parser=parse_count, metavar="N", help="refuse variations with more grasp executions per cell")
    ] = DEFAULT_MAX_SAMPLES,
    noise: Annotated[bool, typer.Option("--noise", metavar="", help="Monte Carlo pose noise per cell (the config's noise section, else its defaults)")] = False,
    cluster: Annotated[Optional[str], typer.Option(metavar="ADDRESS", help=CLUSTER_HELP)] = None,
) -> None:
    """PGR, PosVar, RotVar and PGRPoseVar of the grasps executed over a grid of object poses."""
    from .config import load_posegrid_config
    from .io import atomic_write_table
    from .paths import check_output, check_plots
    from .pictures import GRID_PLOT_FILES, NOISE_PLOT_FILE
    from .posegrid import best_rows, cell_picture, grid_table

    cfg, hand = load_posegrid_config(config)
    inputs = cfg.inputs()  # before the options: a heuristic file the config names was read even if -H replaces it
    check_output(output, inputs)
    overrides: dict[str, Any] = {k: v.value for k, v in (("objective", objective), ("compat", compat)) if v is not None}
    if heuristic is not None:
        if len(split_heuristics([heuristic])) != 1:
            raise OptionError("--heuristic", f"one combination set, got {heuristic!r}")
        overrides["heuristic"] = heuristic
    if overrides.get("compat") == "none":
        overrides["compat"] = None  # --compat none switches off a quirk the file asks for
    if noise and cfg.noise is None:
        from .config import NoiseSpec

        overrides["noise"] = NoiseSpec()
    cfg = cfg.model_copy(update=overrides)
    if heuristic is not None:
        from .heuristicfile import LearnedHeuristic, UnknownHeuristic, resolve_heuristic

        try:
            learned = resolve_heuristic(heuristic)
        except UnknownHeuristic as e:
            raise OptionError("--heuristic", str(e)) from None
        if isinstance(learned, LearnedHeuristic):  # a learned heuristic's file
            cfg._learned = learned
            inputs[Path(heuristic)] = "the heuristic file"
            check_output(output, inputs)
    if plots is not None:
        files = GRID_PLOT_FILES + ((NOISE_PLOT_FILE,) if cfg.noise is not None else ())
        check_plots(plots, files, {**inputs, output: "the -o output"})
    started = time.perf_counter()
    with cluster_client(cluster) as client, Bar("grid cells") as bar:

        def progress(done: int, total: int) -> None:
            raise_lost_stop()
            bar.update(done, total)

        grid = grid_table(cfg, hand, threads, progress, max_cells, max_samples, client=client)
    atomic_write_table(grid, output)
    console = stdout_console()
    best = best_rows(grid)
    for col, name in (("pgr", "PGR"), ("pgr_pose_var", "PGRPoseVar"), ("p_success", "success probability")):
        if col not in best:
            continue
        b = best[col]
        line = (
            f"best by {name}: ({b['x_mm']:g}, {b['y_mm']:g}, {b['z_mm']:g}) mm: PGR {b['pgr']:.4g}, "
            f"PosVar {b['pos_var_mm']:.4g} mm, RotVar {b['rot_var_rad']:.4g} rad, PGRPoseVar {b['pgr_pose_var']:.4g}"
        )
        if b["p_success"] is not None:
            line += f", P(success) {b['p_success']:.3f} [{b['p_success_lo']:.3f}, {b['p_success_hi']:.3f}]"
        console.print(line)
    failed = [s for s in grid["status"].to_pylist() if s not in (None, "ok")]
    if failed:  # scored 0; the status column says why, cell by cell
        kinds = sorted({s.split(":")[0] for s in failed})
        console.print(f"{len(failed)} of {grid.num_rows} cells gave no grasp ({', '.join(kinds)}): PGR 0, see the status column")
    console.print(f"wrote {grid.num_rows} cells to {output} ({time.perf_counter() - started:.1f} s)")
    if plots is not None:
        from .pictures import write_grid_plots

        for path in write_grid_plots(grid, plots, cell_picture(cfg, hand, grid)):
            console.print(f"wrote {path}")


@hand_app.command("show", epilog=examples("pgr hand show grasps/hands/vizzy.yaml", "pgr hand show grasps/hands/gripper3.yaml --motors 0.5 --plot hand.png"))
def hand_show_cmd(
    hand_file: Annotated[Path, typer.Argument(metavar="HAND.yaml", help="hand file (DH fingers or urdf: PATH)", show_default=False)],
    motors: Annotated[Optional[str], typer.Option(metavar="M1,M2,...", help="motor values, comma-separated \\[default: zeros]", show_default=False)] = None,
    plot: Annotated[Optional[Path], typer.Option(metavar="FILE.png", help="write a 3D picture of the hand (PNG)", show_default=False)] = None,
) -> None:
    """The fingers (chains of joints, mimic joints), motors, S, joint limits and fingertips."""
    from .handshow import show_hand

    try:
        show_hand(hand_file, motors, plot)
    except KeyboardInterrupt:
        raise Stopped() from None
