"""Invariants of the results on random valid grasps (hypothesis): rigid motions, contact order,
heuristics <= BF, BF = max over its combinations, determinism across threads and runs, the
margin index's force scaling, the two minimisers of the SynGrasp index.

Two generators: grasps of the Vizzy hand posed at random motor angles with contacts on random
links (through ``_core.link_points`` / ``_core.hand_jacobian``, as ``pgr example-grasps``), and
contacts on a sphere with a random well-conditioned Jacobian and synergy matrix. nc <= 5 keeps
every brute force below 243 combinations.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from helpers import sphere_grasp

from pgr_cli import _core
from pgr_cli.examples import example_row
from pgr_cli.schema import row_to_grasp

PROPERTY = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
REL = 1e-7  # relative tolerance on PGR/PCR under an exact symmetry (only rounding differs)
MARGIN_ABS = 1e-7  # N: the margin index comes from Clarabel, accurate to ~1e-8 absolute
TIE = 1e-6  # arg-max states are compared only when the runner-up is this far below the best


def _close(a: float, b: float, rel: float = REL, abs_: float = 0.0) -> bool:
    if np.isnan(a) or np.isnan(b):
        return bool(np.isnan(a) and np.isnan(b))
    return abs(a - b) <= rel * max(abs(a), abs(b)) + abs_ + 1e-300


@st.composite
def vizzy_grasps(draw) -> dict[str, Any]:
    """The Vizzy hand at random motor angles, 3 to 5 contacts on distinct links."""
    motors = tuple(draw(st.floats(0.3, 2.8)) for _ in range(3))
    links = [(f, k) for f in (1, 2, 3, 4) for k in (1, 2, 3)]
    chosen = draw(st.lists(st.sampled_from(links), min_size=3, max_size=5, unique=True))
    contacts = tuple((f, k, draw(st.floats(0.2, 1.0))) for f, k in chosen)
    return row_to_grasp(example_row("vizzy", motors, contacts))


sphere_grasps = st.builds(sphere_grasp, st.integers(0, 2**32 - 1), st.integers(3, 5), st.integers(-2, 2),
                          st.integers(2, 4))

GRASPS = st.one_of(vizzy_grasps(), sphere_grasps)


def _run(grasp: dict, heuristics=("bf",), **kw) -> dict[str, Any]:
    return _core.evaluate([grasp], list(heuristics), **kw)


def _qualities(grasp: dict, **kw) -> list[tuple[str, float | None]]:
    """Every BF combination with its quality (None: inadmissible), in enumeration order."""
    nc = len(grasp["points"])
    return [(s, _core.combination_quality(grasp, s, **kw)) for s in _core.list_combinations("bf", nc)]


def _clear_winner(grasp: dict, **kw) -> bool:
    """The best combination is ahead of the runner-up by more than TIE (relative; plus the
    solver's accuracy for the margin index)."""
    values = sorted((q for _, q in _qualities(grasp, **kw) if q is not None), reverse=True)
    gap = TIE * abs(values[0]) + (10 * MARGIN_ABS if kw.get("objective") == "margin" else 0.0) if values else 0.0
    return len(values) == 1 or (len(values) > 1 and values[0] - values[1] > gap)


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
    tol = MARGIN_ABS if objective == "margin" else 0.0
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
    assert _close(a["pgr"][0], b["pgr"][0]) and _close(a["pcr"][0], b["pcr"][0])
    assert a["n_admissible"][0] == b["n_admissible"][0]
    if _clear_winner(grasp):
        assert b["best_states"][0] == "".join(a["best_states"][0][i] for i in perm)


@PROPERTY
@given(GRASPS, st.sampled_from(["syngrasp", "margin"]), st.booleans())
def test_heuristics_never_beat_bf(grasp: dict, objective: str, compat: bool) -> None:
    out = _run(grasp, ("bf", "h1", "h2", "h3", "h4"), objective=objective, compat=compat)
    bf = out["pgr"][0]
    for h, pgr, admissible in zip(out["heuristic"], out["pgr"], out["n_admissible"]):
        assert admissible == 0 or pgr <= bf, (h, pgr, bf)
        assert admissible > 0 or (np.isnan(pgr) if objective == "margin" else pgr == 0.0)


@PROPERTY
@given(GRASPS, st.sampled_from(["syngrasp", "margin"]), st.booleans())
def test_bf_is_the_maximum_of_its_combinations(grasp: dict, objective: str, compat: bool) -> None:
    out = _run(grasp, objective=objective, compat=compat)
    values = _qualities(grasp, objective=objective, compat=compat)
    admissible = [(s, q) for s, q in values if q is not None]
    assert out["n_admissible"][0] == len(admissible)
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
            assert np.array_equal(np.asarray(column), np.asarray(other[key]), equal_nan=key in ("pgr", "pcr")), key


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
        assert _close(a["pgr"][k], b["pgr"][k], 1e-7), (a["pgr"][k], b["pgr"][k])  # seen: <= 4e-9
        assert _close(a["pcr"][k], b["pcr"][k], 1e-5) or max(a["pcr"][k], b["pcr"][k]) < 1e-4


def test_generators_make_interesting_grasps() -> None:
    """The generators are not degenerate: many of their grasps hold (PGR well above 0)."""
    sphere = [_run(sphere_grasp(seed, 4, 0, 3))["pgr"][0] for seed in range(8)]
    vizzy = [_run(row_to_grasp(example_row("v", (1.8, 1.5, 1.5), c)))["pgr"][0]
             for c in (((1, 3, 0.5), (2, 3, 0.5), (3, 3, 0.5)), ((1, 2, 0.5), (1, 3, 0.5), (2, 2, 0.5), (2, 3, 0.5)))]
    assert sum(p > 1.0 for p in sphere) >= 3, sphere
    assert max(vizzy) > 1.0, vizzy
