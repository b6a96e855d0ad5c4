"""``pgr grasp``: a config's poses (or contacts) → the Rust core → a grasp table, and the pose
noise of single grasps; the located errors of both commands' core calls (:func:`core_errors`).
No numerical work here: grasp execution and scoring run in ``_core``."""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable
from typing import Any, Optional

import numpy as np
import pyarrow as pa

from . import core
from .config import GraspConfig, PosegridConfig
from .errors import InputError
from .handfile import HandSpec
from .io import checked_grasp
from .limits import DEFAULT_MAX_POSES
from .schema import GRASP_SCHEMA, POSE_NOISE_COLUMNS, POSE_NOISE_SCHEMA

log = logging.getLogger("pgr")


def _mat(a: np.ndarray) -> list:
    return np.asarray(a, dtype=np.float64).tolist()


def core_errors(cfg: GraspConfig | PosegridConfig, hand: HandSpec, objects: tuple = ("object",)) -> contextlib.AbstractContextManager[None]:
    """Core errors of a ``grasp``/``posegrid`` run, located in the config or the hand file
    (:class:`pgr_cli.core.StudyConfig`)."""
    return core.errors_at(core.StudyConfig(cfg, hand, objects))


def execute(
    hand: HandSpec, objects: list[core.ObjectDict], cfg: GraspConfig | PosegridConfig, threads: int = 0, progress: Optional[Callable[[int, int], None]] = None
) -> list[core.ExecutionDict]:
    """Close the hand on each object (``_core.execute_grasps``) with the config's closing,
    bounds and load; ``progress(done, total)`` counts the objects closed on."""
    return core.execute_grasps(
        hand.core(), objects, cfg.closing_core(hand), cfg.mu, cfg.fmin, cfg.fmax, weight=cfg.weight_core(), threads=threads, progress=progress
    )


def _link_names(hand: HandSpec, run: core.ExecutionDict, given_links: dict[int, str]) -> list[str] | None:
    """The link of each contact of a URDF hand (a contact given by its link keeps that name)."""
    names = hand.link_names(run["finger"].tolist(), run["link"].tolist())
    for i, name in given_links.items():
        assert names is not None  # the core takes a contact by link name on a tree hand only
        names[i] = name
    return names


def _grasp_row(
    gid: str, run: core.ExecutionDict, hand: HandSpec, cfg: GraspConfig, source: str, given_links: Optional[dict[int, str]] = None
) -> dict[str, Any]:
    nq, nz = hand.nq(), len(hand.motor_names())
    nc = len(run["points"])
    return {
        "grasp_id": gid,
        "points": _mat(run["points"]),
        "normals": _mat(run["normals"]),
        "center": _mat(run["center"]),
        "jacobian": _mat(run["jacobian"]),
        "synergy": _mat(run["synergy"]),
        "kq": np.eye(nq).tolist(),
        "kz": np.eye(nz).tolist(),
        "kc": np.ones(nc).tolist(),
        "mu": cfg.mu,
        "fmin": cfg.fmin,
        "fmax": cfg.fmax,
        "finger": run["finger"].tolist(),
        "link": run["link"].tolist(),
        "alpha": run["alpha"].tolist(),
        "link_name": _link_names(hand, run, given_links or {}),
        "wrench": run["wrench"].tolist() if "wrench" in run else None,
        "source": source,
        "motors": run["motors"].tolist(),
        "joints": run["joints"].tolist() if "joints" in run else None,
    }


def _checked_row(cfg: GraspConfig, loc: tuple, row: dict[str, Any]) -> dict[str, Any]:
    """``row`` after the very check ``pgr evaluate`` makes of every grasp-file row
    (``io.checked_grasp``): what ``pgr grasp`` writes, ``pgr evaluate`` accepts."""
    try:
        _, warnings = checked_grasp(row)
    except InputError as e:
        where = core.contact_key(loc[1], e.field) if loc[0] == "contact_grasps" else loc
        raise cfg.error(where, f"grasp '{row['grasp_id']}': field '{e.field}': {e.message}") from None
    for w in warnings:
        log.warning("%s", cfg.error(loc, f"grasp '{row['grasp_id']}': {w}"))
    return row


def _contact_rows(cfg: GraspConfig, hand: HandSpec) -> list[tuple[str, core.ExecutionDict, str, dict[int, str]]]:
    """(id, run, source, the contacts given by a link name) of the contact grasps of a config
    (``_core.contact_grasps``)."""
    assert cfg.contact_grasps is not None
    names = hand.motor_names()
    motors = cfg.motors if cfg.motors is not None else (hand.closing.start or [0.0] * len(names))
    if cfg.joints is not None:
        motors = _motors_of_joints(cfg, hand)
    if len(motors) != len(names):
        raise cfg.error(("motors",), f"needs {len(names)} motor angles, one per motor ({', '.join(names)})")
    grasps = [g.core() for g in cfg.contact_grasps]
    with core_errors(cfg, hand):
        runs = core.contact_grasps(hand.core(), np.array(motors, dtype=np.float64), grasps, cfg.mu, cfg.fmin, cfg.fmax)
    if cfg.mass_kg > 0:  # contact grasps have no object pose: the offset is in the world frame
        wrench = np.asarray(core.weight_wrench(cfg.mass_kg, cfg.gravity, cfg.com_offset_mm))
        for run in runs:
            run["wrench"] = wrench
    pose = "({})".format(", ".join(f"{m:g}" for m in motors))
    return [(g.id, run, f"pgr grasp: {hand.name} hand at motors {pose}, contacts given", g.given_links()) for g, run in zip(cfg.contact_grasps, runs)]


def _motors_of_joints(cfg: GraspConfig, hand: HandSpec) -> list[float]:
    """The motor values of a ``joints`` pose: a URDF hand whose motors are its leader joints
    (the default or a list of leader joints: no synergies, no coupling tables) takes each
    motor's joint value (unlisted: 0); a mimic or fixed joint follows from the motors."""
    if not hand.is_tree or hand.synergies is not None or hand.couplings is not None or (hand.mjcf is not None and hand.motors is None):
        raise cfg.error(
            ("joints",), "joint values need a URDF or MJCF hand whose motors are its leader joints (no synergies or couplings; an MJCF hand: 'motors' given)"
        )
    names = hand.motor_names()
    for joint in cfg.joints or {}:
        if joint not in names:
            raise cfg.error(
                ("joints", joint), f"'{joint}' is not a motor of the hand (motors: {', '.join(names)}); mimic and fixed joints follow from the motors"
            )
    return [(cfg.joints or {}).get(n, 0.0) for n in names]


def grasp_table(
    cfg: GraspConfig, hand: HandSpec, max_poses: int = DEFAULT_MAX_POSES, threads: int = 0, progress: Optional[Callable[[int, int], None]] = None
) -> pa.Table:
    """Execute every pose of a ``pgr grasp`` config (or build its contact grasps); rows in the
    grasp schema, each checked as ``pgr evaluate`` checks it. ``progress(done, total)``
    counts the poses closed on."""
    cfg.check_limits(max_poses)
    if cfg.contact_grasps is not None:
        rows = [
            _checked_row(cfg, ("contact_grasps", i), _grasp_row(gid, run, hand, cfg, src, given))
            for i, (gid, run, src, given) in enumerate(_contact_rows(cfg, hand))
        ]
        if progress is not None:  # nothing to close on: every grasp is done
            progress(len(rows), len(rows))
        return pa.Table.from_pylist(rows, schema=GRASP_SCHEMA)
    assert cfg.poses is not None  # either poses or contact_grasps (GraspConfig._one_kind)
    objects = [p.object_of(cfg.object).core(p.center, p.rpy(cfg.object)) for p in cfg.poses]
    with core_errors(cfg, hand, objects=("poses",)):
        runs = execute(hand, objects, cfg, threads, progress)
    rows, failed = [], []
    for i, (pose, run) in enumerate(zip(cfg.poses, runs)):
        if run["status"] != "ok" or len(run["points"]) == 0:
            failed.append(cfg.error(("poses", i), f"pose '{pose.id}': {run['status']}"))
            continue
        obj = pose.object_of(cfg.object)
        src = "pgr grasp: {} hand closed on a {} at ({:g}, {:g}, {:g}) mm, rpy ({:g}, {:g}, {:g}) deg".format(
            hand.name, obj.type, *pose.center, *pose.rpy(cfg.object)
        )
        rows.append(_checked_row(cfg, ("poses", i), _grasp_row(pose.id, run, hand, cfg, src)))
    if not rows:  # every pose failed: nothing to write
        raise failed[0] if len(failed) == 1 else cfg.error(("poses",), f"every pose failed; the first, {failed[0].message}")
    for e in failed:
        log.warning("%s (not written)", e)
    return pa.Table.from_pylist(rows, schema=GRASP_SCHEMA)


def pose_noise_table(cfg: GraspConfig, hand: HandSpec, threads: int = 0, progress: Optional[Callable[[int, int], None]] = None) -> pa.Table:
    """The poses of a ``pgr grasp`` config with a ``noise`` section, scored nominally and under
    Monte Carlo pose noise (POSE_NOISE_COLUMNS, one row per pose)."""
    assert cfg.poses is not None and cfg.noise is not None
    objects = [p.object_of(cfg.object).core(p.center, p.rpy(cfg.object)) for p in cfg.poses]
    noise = cfg.noise_core()
    assert noise is not None
    with core_errors(cfg, hand, objects=("poses",)):
        cols = core.pose_noise(
            hand.core(),
            objects,
            noise,
            cfg.closing_core(hand),
            **cfg.scoring_core(),
            threads=threads,
            progress=progress,
        )
    poses: dict[str, list[str] | list[float]] = {"grasp_id": [p.id for p in cfg.poses]}
    for k, axis in enumerate(("x_mm", "y_mm", "z_mm")):
        poses[axis] = [p.center[k] for p in cfg.poses]
    for k, axis in enumerate(("roll_deg", "pitch_deg", "yaw_deg")):
        poses[axis] = [p.rpy(cfg.object)[k] for p in cfg.poses]
    return pa.table({c.name: poses.get(c.name, cols.get(c.name)) for c in POSE_NOISE_COLUMNS}, schema=POSE_NOISE_SCHEMA)
