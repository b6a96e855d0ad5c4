"""Invariants of the results on random valid grasps (hypothesis): rigid motions, contact order,
heuristics <= BF, BF = max over its combinations, determinism across threads and runs, the
margin index's force scaling, the two minimisers of the SynGrasp index.

Two generators: grasps that the project itself executes (the Vizzy hand closed on random
objects by ``_core.execute_grasps``, a random subset of the contacts), and contacts on a sphere
with a random well-conditioned Jacobian and synergy matrix. nc <= 5 keeps
every brute force below 243 combinations.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from conftest import REPO
from helpers import sphere_grasp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from pgr_cli import _core
from pgr_cli.config import load_hand

PROPERTY = settings(max_examples=60, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow])
REL = 1e-7  # relative tolerance on PGR/PCR under an exact symmetry (only rounding differs)
MARGIN_ABS = 1e-7  # N: the margin index comes from Clarabel, accurate to ~1e-8 absolute
TIE = 1e-6  # arg-max states are compared only when the runner-up is this far below the best
# SynGrasp-index values below this are "infeasible" (SPEC §4a: 1e-12 .. ~1): there the barrier's
# quadratic branch (coefficients ~1e12) makes the minimum reproducible only to ~1e-3 relative
FLOOR = 1e-9


def _close(a: float, b: float, rel: float = REL, abs_: float = 0.0) -> bool:
    if np.isnan(a) or np.isnan(b):
        return bool(np.isnan(a) and np.isnan(b))
    return abs(a - b) <= rel * max(abs(a), abs(b)) + abs_ + 1e-300


VIZZY = load_hand(REPO / "grasps" / "hands" / "vizzy.yaml")


@st.composite
def vizzy_grasps(draw) -> dict[str, Any]:
    """The Vizzy hand closed (``_core.execute_grasps``, SPEC §8) on a random sphere, cube or
    cylinder near the palm; up to 5 of its contacts, in random order, make the grasp."""
    kind = draw(st.sampled_from(["sphere", "cube", "cylinder"]))
    size = draw(st.floats(18.0, 35.0))
    obj: dict[str, Any] = {
        "type": kind,
        "center": [draw(st.floats(62.0, 88.0)), draw(st.floats(-25.0, 8.0)), draw(st.floats(15.0, 40.0))],
        "rpy": [draw(st.floats(-0.3, 0.3)) for _ in range(3)],
    }
    obj.update({"sphere": {"radius": size}, "cube": {"dims": [2 * size] * 3}, "cylinder": {"radius": size, "height": 80.0}}[kind])
    done = _core.execute_grasps(VIZZY.core(), [obj], VIZZY.closing_core())[0]
    nc = len(done["points"])
    assume(nc >= 2)
    keep = draw(st.permutations(range(nc)))[: min(nc, 5)]
    nq = done["jacobian"].shape[1]
    jacobian = done["jacobian"].reshape(nc, 3, nq)[keep].reshape(-1, nq)
    return {
        "points": np.ascontiguousarray(done["points"][keep]),
        "normals": np.ascontiguousarray(done["normals"][keep]),
        "center": np.ascontiguousarray(done["center"]),
        "jacobian": np.ascontiguousarray(jacobian),
        "synergy": np.ascontiguousarray(done["synergy"]),
        "mu": 0.8,
        "fmin": 1.0,
        "fmax": 30.0,
    }


sphere_grasps = st.builds(sphere_grasp, st.integers(0, 2**32 - 1), st.integers(3, 5), st.integers(-2, 2), st.integers(2, 4))

GRASPS = st.one_of(vizzy_grasps(), sphere_grasps)


def _run(grasp: dict, heuristics=("bf",), **kw) -> dict[str, Any]:
    # h2/h3 put kg contacts in state 1: at most the grasp's contacts (more is refused)
    kw.setdefault("kg", min(3, len(grasp["points"])))
    return _core.evaluate([grasp], list(heuristics), **kw)


def _qualities(grasp: dict, **kw) -> list[tuple[str, float | None]]:
    """Every BF combination with its quality (None: inadmissible), in enumeration order."""
    nc = len(grasp["points"])
    return [(s, _core.combination_quality(grasp, s, **kw)) for s in _core.list_combinations("bf", nc)]


def _clear_winner(grasp: dict, **kw) -> bool:
    """The best combination is ahead of the runner-up by more than TIE (relative; plus the
    solver's accuracy for the margin index)."""
    values = sorted((q for _, q in _qualities(grasp, **kw) if q is not None), reverse=True)
    margin = kw.get("objective") == "margin"
    if not values or (not margin and values[0] < 1e3 * FLOOR):
        return False
    gap = TIE * abs(values[0]) + (10 * MARGIN_ABS if margin else 0.0)
    return len(values) == 1 or values[0] - values[1] > gap


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _moved(grasp: dict, rot: np.ndarray, origin: np.ndarray, shift: np.ndarray) -> dict:
    """The whole grasp rotated by ``rot`` about ``origin`` and shifted by ``shift``."""
    g = dict(grasp)
    g["points"] = (grasp["points"] - origin) @ rot.T + origin + shift
    g["center"] = rot @ (grasp["center"] - origin) + origin + shift
    g["normals"] = grasp["normals"] @ rot.T
    nc, nq = len(grasp["points"]), grasp["jacobian"].shape[1]
    g["jacobian"] = np.einsum("ab,ibq->iaq", rot, grasp["jacobian"].reshape(nc, 3, nq)).reshape(3 * nc, nq)
    return {k: np.ascontiguousarray(v) if isinstance(v, np.ndarray) else v for k, v in g.items()}


def _permuted(grasp: dict, perm: np.ndarray) -> dict:
    g = dict(grasp)
    for key in ("points", "normals"):
        g[key] = np.ascontiguousarray(grasp[key][perm])
    nc, nq = len(perm), grasp["jacobian"].shape[1]
    g["jacobian"] = np.ascontiguousarray(grasp["jacobian"].reshape(nc, 3, nq)[perm].reshape(3 * nc, nq))
    return g


@PROPERTY
@given(GRASPS, st.integers(0, 2**32 - 1), st.sampled_from(["syngrasp", "margin"]))
def test_rigid_motion_invariance(grasp: dict, seed: int, objective: str) -> None:
    rng = np.random.default_rng(seed)
    moved = _moved(grasp, _rotation(rng), rng.uniform(-200, 200, 3), rng.uniform(-300, 300, 3))
    a, b = _run(grasp, ("bf", "h4"), objective=objective), _run(moved, ("bf", "h4"), objective=objective)
    tol = MARGIN_ABS if objective == "margin" else FLOOR
    for k in range(2):
        assert _close(a["pgr"][k], b["pgr"][k], abs_=tol), (a["pgr"][k], b["pgr"][k])
        assert _close(a["pcr"][k], b["pcr"][k], abs_=tol), (a["pcr"][k], b["pcr"][k])
    assert a["n_admissible"].tolist() == b["n_admissible"].tolist()
    if _clear_winner(grasp, objective=objective):
        assert a["best_states"] == b["best_states"]


@PROPERTY
@given(GRASPS, st.randoms(use_true_random=False))
def test_contact_order_invariance(grasp: dict, random) -> None:
    nc = len(grasp["points"])
    perm = np.array(random.sample(range(nc), nc))
    a, b = _run(grasp), _run(_permuted(grasp, perm))
    assert _close(a["pgr"][0], b["pgr"][0], abs_=FLOOR) and _close(a["pcr"][0], b["pcr"][0], abs_=FLOOR)
    assert a["n_admissible"][0] == b["n_admissible"][0]
    if _clear_winner(grasp):
        assert b["best_states"][0] == "".join(a["best_states"][0][i] for i in perm)


@PROPERTY
@given(GRASPS, st.sampled_from(["syngrasp", "margin"]), st.booleans())
def test_heuristics_never_beat_bf(grasp: dict, objective: str, compat: bool) -> None:
    out = _run(grasp, ("bf", "h1", "h2", "h3", "h4"), objective=objective, compat=compat)
    bf = out["pgr"][0]
    for h, pgr, admissible in zip(out["heuristic"], out["pgr"], out["n_admissible"]):
        assert admissible == 0 or pgr <= bf or np.isnan(pgr), (h, pgr, bf)
        assert admissible > 0 or (np.isnan(pgr) if objective == "margin" else pgr == 0.0)


@PROPERTY
@given(GRASPS, st.sampled_from(["syngrasp", "margin"]), st.booleans())
def test_bf_is_the_maximum_of_its_combinations(grasp: dict, objective: str, compat: bool) -> None:
    out = _run(grasp, objective=objective, compat=compat)
    values = _qualities(grasp, objective=objective, compat=compat)
    admissible = [(s, q) for s, q in values if q is not None]
    assert out["n_admissible"][0] == len(admissible) + out["n_failed"][0]
    assert out["n_combinations"][0] == len(values)
    if admissible:
        best = max(q for _, q in admissible)
        assert out["pgr"][0] == best  # bit-identical: every path computes a combination alike
        assert out["best_states"][0] == next(s for s, q in admissible if q == best)  # the first best
    all_ones = dict(values)["1" * len(grasp["points"])]
    expected_pcr = all_ones if all_ones is not None else np.nan if objective == "margin" else 0.0
    assert _close(out["pcr"][0], expected_pcr, rel=0.0)  # equal, or both NaN


@PROPERTY
@given(GRASPS)
def test_identical_with_one_and_two_threads_and_across_runs(grasp: dict) -> None:
    runs = [_run(grasp, ("bf", "h1", "h3", "h4"), threads=t) for t in (1, 2, 2)]
    for other in runs[1:]:
        for key, column in runs[0].items():
            if key == "seconds":
                continue
            assert np.array_equal(np.asarray(column), np.asarray(other[key]), equal_nan=key in ("pgr", "pcr", "max_mass_kg")), key


@PROPERTY
@given(GRASPS, st.floats(0.05, 20.0))
def test_margin_scales_with_the_force_bounds(grasp: dict, s: float) -> None:
    scaled = dict(grasp, fmin=grasp["fmin"] * s, fmax=grasp["fmax"] * s)
    a, b = _run(grasp, objective="margin"), _run(scaled, objective="margin")
    assert a["n_admissible"][0] == b["n_admissible"][0]
    tol = MARGIN_ABS * max(s, 1.0)
    assert _close(s * a["pgr"][0], b["pgr"][0], 1e-6, tol), (s * a["pgr"][0], b["pgr"][0])
    assert _close(s * a["pcr"][0], b["pcr"][0], 1e-6, tol), (s * a["pcr"][0], b["pcr"][0])


@PROPERTY
@given(GRASPS, st.booleans())
def test_newton_and_clarabel_agree(grasp: dict, compat: bool) -> None:
    a = _run(grasp, ("bf", "h4"), compat=compat, solver="newton")
    b = _run(grasp, ("bf", "h4"), compat=compat, solver="clarabel")
    for k in range(2):
        assert _close(a["pgr"][k], b["pgr"][k], 1e-7, FLOOR), (a["pgr"][k], b["pgr"][k])  # seen: <= 4e-9
        assert _close(a["pcr"][k], b["pcr"][k], 1e-5, FLOOR) or max(a["pcr"][k], b["pcr"][k]) < 1e-4


def test_generators_make_interesting_grasps() -> None:
    """The generators are not degenerate: many of their grasps hold (PGR well above 0)."""
    sphere = [_run(sphere_grasp(seed, 4, 0, 3))["pgr"][0] for seed in range(8)]
    held = []

    @settings(max_examples=20, deadline=None, derandomize=True, database=None)
    @given(vizzy_grasps())
    def vizzy(grasp: dict) -> None:
        held.append(_run(grasp)["pgr"][0] > 1.0)

    vizzy()
    assert sum(p > 1.0 for p in sphere) >= 3, sphere
    assert sum(held) >= 3, held
