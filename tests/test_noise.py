"""Probabilistic pose noise: per cell, N Gaussian perturbations of the
pose, each grasped anew and scored; mean and quantiles of PGR, P(PGR >= PGR0 - psi) and
P(PGR > 0) with 95 % Wilson intervals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from helpers import assert_one_error_line, run_pgr

from pgr_cli import _core
from pgr_cli.config import load_hand

REPO = Path(__file__).resolve().parents[1]
VIZZY = REPO / "grasps" / "hands" / "vizzy.yaml"
CUBE = {"type": "cube", "dims": [60.0, 60.0, 60.0]}
CELLS = np.array([(71.0, -5.0, 30.5), (83.0, -5.0, 30.5)])
NOISE_COLUMNS = (
    "noise_pgr_mean",
    "noise_pgr_q05",
    "noise_pgr_q50",
    "noise_pgr_q95",
    "p_success",
    "p_success_lo",
    "p_success_hi",
    "p_hold",
    "p_hold_lo",
    "p_hold_hi",
)


def _grid(noise: dict | None, threads: int = 0, objective: str = "syngrasp", centers: np.ndarray = CELLS) -> dict:
    hand = load_hand(VIZZY)
    return _core.posegrid(
        hand.core(), CUBE, centers, hand.closing_core(), {"method": "per_side", "kmax": 1}, "bf", noise=noise, compat=True, threads=threads, objective=objective
    )


def _noise(samples: int = 40, seed: int = 1, pos=(2.0, 2.0, 0.0), rot_deg=(0.5, 0.5, 1.0), psi: float = 3.0) -> dict:
    return {"pos_sigma_mm": list(pos), "rot_sigma": [math.radians(r) for r in rot_deg], "samples": samples, "seed": seed, "psi": psi}


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval, written out from its textbook definition."""
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def test_no_noise_means_no_noise_columns() -> None:
    assert not set(NOISE_COLUMNS) & set(_grid(None))


def test_zero_sigma_gives_the_nominal_grasp_every_time() -> None:
    """σ = 0: every sample is the nominal pose, so every statistic is its PGR and the
    probabilities are exactly 1 (PGR0 >= PGR0 - psi; PGR0 > 0 here)."""
    g = _grid(_noise(samples=7, pos=(0, 0, 0), rot_deg=(0, 0, 0)))
    for k in range(len(CELLS)):
        assert g["pgr"][k] > 1
        for col in ("noise_pgr_mean", "noise_pgr_q05", "noise_pgr_q50", "noise_pgr_q95"):
            assert g[col][k] == pytest.approx(g["pgr"][k], rel=1e-15), col
        assert g["p_success"][k] == 1.0 and g["p_hold"][k] == 1.0
        assert (g["p_success_lo"][k], g["p_success_hi"][k]) == pytest.approx(_wilson(7, 7), abs=1e-12)
        # every sample succeeds: the interval ends at exactly 1 (it contains its estimate)
        assert g["p_success_hi"][k] == 1.0 and g["p_hold_hi"][k] == 1.0


def test_margin_objective_zero_sigma_fails_exactly_where_the_nominal_fails() -> None:
    g = _grid(_noise(samples=3, pos=(0, 0, 0), rot_deg=(0, 0, 0), psi=0.0), objective="margin")
    for k in range(len(CELLS)):
        assert g["p_hold"][k] == (1.0 if g["pgr"][k] > 0 else 0.0)
        assert g["p_success"][k] == 1.0 if g["pgr"][k] > 0 else math.isnan(g["p_success"][k])


def test_success_is_undefined_where_the_nominal_grasp_is_within_psi() -> None:
    """PGR0 <= psi: every sample would count as a success, so p_success is NaN there (and such
    a cell is never the best by success probability)."""
    g = _grid(_noise(samples=5, psi=1e9))
    assert all(math.isnan(v) for v in g["p_success"]) and all(math.isnan(v) for v in g["p_success_lo"])
    assert all(not math.isnan(v) for v in g["p_hold"])


def test_same_seed_same_columns_whatever_the_threads() -> None:
    a, b, c = _grid(_noise(seed=5), threads=1), _grid(_noise(seed=5), threads=2), _grid(_noise(seed=6), threads=2)
    for col in NOISE_COLUMNS:
        assert np.array_equal(a[col], b[col], equal_nan=True), col
    assert not np.array_equal(a["noise_pgr_mean"], c["noise_pgr_mean"])


def test_the_intervals_are_wilsons_and_shrink_as_one_over_root_n() -> None:
    """The interval is the Wilson score interval of the observed count (the share itself is
    checked against an independent Monte Carlo below); on a fixed cell its width falls about
    as 1/√N (N 40 → 160: about half)."""
    widths = {}
    for n in (40, 160):
        g = _grid(_noise(samples=n, seed=11), centers=CELLS[1:])
        k = round(g["p_success"][0] * n)
        assert g["p_success"][0] == k / n
        assert (g["p_success_lo"][0], g["p_success_hi"][0]) == pytest.approx(_wilson(k, n), abs=1e-12)
        assert 0 < k < n, "the cell should be uncertain under this noise"
        widths[n] = g["p_success_hi"][0] - g["p_success_lo"][0]
    assert 0.35 < widths[160] / widths[40] < 0.7, widths


def test_quantiles_are_ordered_and_bound_the_mean() -> None:
    g = _grid(_noise(samples=60, seed=2))
    for k in range(len(CELLS)):
        q = [g["noise_pgr_q05"][k], g["noise_pgr_q50"][k], g["noise_pgr_q95"][k]]
        assert q == sorted(q) and q[0] <= g["noise_pgr_mean"][k] <= q[2] + 1e-12


def _config(tmp_path: Path, noise: str | None) -> Path:
    cfg = tmp_path / "grid.yaml"
    cfg.write_text(
        f"hand: {VIZZY}\nobject: {{type: cube, dims: [60, 60, 60]}}\n"
        "grid: {x: {start: 71, stop: 83, step: 12}, y: {start: -5, stop: -5, step: 1}, z: 30.5}\n"
        "compat: syngrasp\nvariation: {method: per_side, kmax: 1}\n" + (f"noise: {noise}\n" if noise else "")
    )
    return cfg


def test_the_cli_writes_the_noise_columns_and_the_best_by_success(tmp_path: Path) -> None:
    cfg = _config(tmp_path, "{samples: 30, seed: 4, pos_sigma_mm: [2, 2, 0]}")
    out = tmp_path / "g.parquet"
    proc = run_pgr("posegrid", cfg, "-o", out, "--plots", tmp_path / "figs")
    assert proc.returncode == 0, proc.stderr
    grid = pq.read_table(out)
    assert all(grid[c].null_count == 0 for c in NOISE_COLUMNS)
    best = next(line for line in proc.stdout.splitlines() if line.startswith("best by success probability"))
    assert "PGR 0" not in best and "e-" not in best.split("PGR ")[1].split(",")[0]
    assert "best by success probability" in proc.stdout
    assert (tmp_path / "figs" / "p_success.png").stat().st_size > 0
    # without the section the columns are null; --noise turns the defaults on
    plain = _config(tmp_path, None)
    assert run_pgr("posegrid", plain, "-o", tmp_path / "p.parquet").returncode == 0
    assert pq.read_table(tmp_path / "p.parquet")["p_success"].null_count == 2
    assert run_pgr("posegrid", plain, "-o", tmp_path / "n.parquet", "--noise").returncode == 0
    assert pq.read_table(tmp_path / "n.parquet")["p_success"].null_count == 0


@pytest.mark.parametrize(
    "noise, key",
    [
        ("{pos_sigma_mm: [-1, 0, 0]}", "pos_sigma_mm"),
        ("{rot_sigma_deg: [0, .nan, 0]}", "rot_sigma_deg"),
        ("{samples: 0}", "samples"),
        ("{samples: 100001}", "samples"),
        ("{seed: -1}", "seed"),
        ("{seed: 1.5}", "seed"),
        ("{psi: -2}", "psi"),
        ("{sigma: 1}", "sigma"),
    ],
)
def test_bad_noise_is_one_line(tmp_path: Path, noise: str, key: str) -> None:
    out = tmp_path / "g.parquet"
    proc = run_pgr("posegrid", _config(tmp_path, noise), "-o", out)
    assert_one_error_line(proc.returncode, proc.stderr, "grid.yaml", key)
    assert not out.exists()


# --- single poses: pgr grasp with a noise section ---------------------------------------------

POSES = (
    "poses:\n  - {id: a, center: [71, -5, 30.5]}\n  - {id: b, center: [83, -5, 30.5], rpy_deg: [0, 0, 4]}\n"
    "  - {id: c, center: [70, -5, 35], object: {type: cylinder, radius: 30, height: 80}}\n"
)


def _grasp_config(tmp_path: Path, noise: str | None, extra: str = "compat: syngrasp\n") -> Path:
    path = tmp_path / "poses.yaml"
    body = f"hand: {VIZZY}\nobject: {{type: cube, dims: [60, 60, 60]}}\n" + POSES + extra
    path.write_text(body + (f"noise: {noise}\n" if noise else ""))
    return path


def test_pgr_grasp_scores_single_poses_under_noise_as_a_grid_does(tmp_path: Path) -> None:
    """Pose k's draws are keyed by k, as grid cell k's: pose a (k = 0) equals the one-cell grid
    at its centre, and b equals cell 1 of a two-cell grid once its yaw is the grid's; the nominal
    PGR is the BF evaluation of the grasp file written beside it; threads do not matter."""
    cfg = _grasp_config(tmp_path, "{samples: 25, seed: 5, pos_sigma_mm: [2, 2, 0], rot_sigma_deg: [0.5, 0.5, 1], psi: 3}")
    out = tmp_path / "g.parquet"
    proc = run_pgr("grasp", cfg, "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert "Pose noise: 25 samples" in proc.stdout
    stats = pq.read_table(tmp_path / "g_noise.parquet")
    assert stats["grasp_id"].to_pylist() == ["a", "b", "c"] and stats["yaw_deg"].to_pylist() == [0, 4, 0]
    noise = _noise(samples=25, seed=5)
    cell = _grid(noise, centers=CELLS[:1])
    row = stats.to_pylist()[0]
    assert row["pgr"] == cell["pgr"][0]
    for c in NOISE_COLUMNS:
        assert row[c] == pytest.approx(cell[c][0], rel=0, abs=0, nan_ok=True), c
    hand = load_hand(VIZZY)
    turned = _core.posegrid(
        hand.core(), {**CUBE, "rpy": [0.0, 0.0, math.radians(4)]}, CELLS, hand.closing_core(), {"method": "per_side", "kmax": 1}, "bf", noise=noise, compat=True
    )
    row = stats.to_pylist()[1]
    assert [row[c] for c in ("pgr", *NOISE_COLUMNS)] == pytest.approx([turned[c][1] for c in ("pgr", *NOISE_COLUMNS)], rel=0, abs=0, nan_ok=True)
    res = tmp_path / "r.parquet"
    assert run_pgr("evaluate", out, "-H", "bf", "--compat", "syngrasp", "-o", res).returncode == 0
    assert pq.read_table(res)["pgr"].to_pylist() == stats["pgr"].to_pylist()
    again = tmp_path / "g1.parquet"
    assert run_pgr("grasp", cfg, "-o", again, "--threads", "1", "--noise-output", tmp_path / "n1.parquet").returncode == 0
    one = pq.read_table(tmp_path / "n1.parquet")
    for c in stats.column_names:
        assert (
            one[c].to_pylist() == pytest.approx(stats[c].to_pylist(), rel=0, abs=0, nan_ok=True)
            if c not in ("grasp_id", "best_states", "status")
            else one[c].to_pylist() == stats[c].to_pylist()
        )
    # without noise: the grasp file alone; --noise turns the defaults on
    plain = _grasp_config(tmp_path, None)
    assert run_pgr("grasp", plain, "-o", tmp_path / "p.parquet").returncode == 0
    assert not (tmp_path / "p_noise.parquet").exists()
    assert run_pgr("grasp", plain, "-o", tmp_path / "d.parquet", "--noise").returncode == 0
    assert pq.read_table(tmp_path / "d_noise.parquet").num_rows == 3


@pytest.mark.parametrize(
    "noise, extra, key",
    [
        ("{samples: 0}", "", "samples"),
        ("{pos_sigma_mm: [-1, 0, 0]}", "", "pos_sigma_mm"),
        ("{seed: 1.5}", "", "seed"),
        ("{samples: 5}", "heuristic: nosuch.yaml\n", "heuristic"),
        ("{samples: 5}", "objective: best\n", "objective"),
    ],
)
def test_bad_pose_noise_is_one_line_and_writes_nothing(tmp_path: Path, noise: str, extra: str, key: str) -> None:
    out = tmp_path / "g.parquet"
    proc = run_pgr("grasp", _grasp_config(tmp_path, noise, extra), "-o", out)
    assert_one_error_line(proc.returncode, proc.stderr, "poses.yaml", key)
    assert not out.exists() and not (tmp_path / "g_noise.parquet").exists()


def test_noise_needs_poses(tmp_path: Path) -> None:
    path = tmp_path / "cg.yaml"
    path.write_text(f"hand: {VIZZY}\ncontact_grasps:\n  - {{id: t, contacts: [[1, 3, 0.5], [2, 3, 0.5], [3, 3, 0.5]]}}\nnoise: {{samples: 3}}\n")
    proc = run_pgr("grasp", path, "-o", tmp_path / "g.parquet")
    assert_one_error_line(proc.returncode, proc.stderr, "cg.yaml", "noise")
    path.write_text(f"hand: {VIZZY}\ncontact_grasps:\n  - {{id: t, contacts: [[1, 3, 0.5], [2, 3, 0.5], [3, 3, 0.5]]}}\n")
    proc = run_pgr("grasp", path, "-o", tmp_path / "g.parquet", "--noise")
    assert_one_error_line(proc.returncode, proc.stderr, "cg.yaml", "--noise")
    assert not (tmp_path / "g.parquet").exists()


# --- the statistics against an independent Monte Carlo ----------------------------------------

MC_CELL = (83.0, -5.0, 30.5)
MC_N = 200  # samples of each side


def _independent_pgrs(tmp_path: Path, pos_sigma, rot_sigma_deg, n: int, seed: int) -> np.ndarray:
    """The PGR of ``n`` perturbed poses of the cube at MC_CELL drawn by numpy (not by the core):
    centre + (dx, dy, dz), roll/pitch/yaw = (droll, dpitch, dyaw), the object's R = Rx Ry Rz of
    the perturbed angles (the pose's own rpy is 0); each pose grasped by ``pgr grasp`` and scored
    without noise by ``pgr evaluate -H bf --compat syngrasp``."""
    rng = np.random.default_rng(seed)
    d = rng.standard_normal((n, 6)) * np.array([*pos_sigma, *rot_sigma_deg])
    lines = [
        f"  - {{id: p{i}, center: [{MC_CELL[0] + a!r}, {MC_CELL[1] + b!r}, {MC_CELL[2] + c!r}], rpy_deg: [{r!r}, {p!r}, {y!r}]}}"
        for i, (a, b, c, r, p, y) in enumerate(d.tolist())
    ]
    cfg = tmp_path / "mc.yaml"
    cfg.write_text(f"hand: {VIZZY}\nobject: {{type: cube, dims: [60, 60, 60]}}\ncompat: syngrasp\nposes:\n" + "\n".join(lines) + "\n")
    grasps, scored = tmp_path / "mc.parquet", tmp_path / "mc_r.parquet"
    proc = run_pgr("grasp", cfg, "-o", grasps)
    assert proc.returncode == 0, proc.stderr
    proc = run_pgr("evaluate", grasps, "-H", "bf", "--compat", "syngrasp", "-o", scored)
    assert proc.returncode == 0, proc.stderr
    t = pq.read_table(scored)
    assert t["grasp_id"].to_pylist() == [f"p{i}" for i in range(n)]
    return t["pgr"].to_numpy()


@pytest.mark.parametrize("pos, rot_deg", [((2.0, 2.0, 0.0), (0.0, 0.0, 0.0)), ((0.0, 0.0, 0.0), (1.0, 1.0, 2.0))], ids=["position", "rotation"])
def test_a_cells_statistics_agree_with_an_independent_monte_carlo(tmp_path: Path, pos, rot_deg) -> None:
    """The core's statistics of a cell (its own ChaCha draws) against numpy's draws of the same
    Gaussian, each pose grasped and scored by the command line, statistics by numpy. The two are
    independent samples of the same distribution, so each statistic agrees within its sampling
    error: 4 standard errors of the difference (mean: s √(1/n₁ + 1/n₂); a share p: √(p(1 − p)
    (1/n₁ + 1/n₂)); a quantile q: the share of the numpy sample below the core's quantile is q
    within the share's error). Seeds are fixed, so the test is deterministic; with other seeds
    a correct program fails one of its 5 comparisons with probability about 3e-4 (normal
    approximation). Position and
    rotation σ are checked apart (the other σ is 0), so either one off shows."""
    n_core, n_mc, psi = MC_N, MC_N, 1.0
    g = _grid(_noise(samples=n_core, seed=3, pos=pos, rot_deg=rot_deg, psi=psi), centers=np.array([MC_CELL]))
    pgr0 = g["pgr"][0]
    mc = _independent_pgrs(tmp_path, pos, rot_deg, n_mc, seed=20261222)
    inv = 1 / n_core + 1 / n_mc
    assert pgr0 > psi and np.isfinite(mc).all()
    assert abs(g["noise_pgr_mean"][0] - mc.mean()) < 4 * mc.std(ddof=1) * math.sqrt(inv), (g["noise_pgr_mean"][0], mc.mean())
    share = float(np.mean(mc >= pgr0 - psi))
    p = (g["p_success"][0] + share) / 2
    assert 0.1 < share < 0.9, f"the cell should be uncertain under this noise: {share}"
    assert abs(g["p_success"][0] - share) < 4 * math.sqrt(p * (1 - p) * inv), (g["p_success"][0], share)
    for col, q in (("noise_pgr_q05", 0.05), ("noise_pgr_q50", 0.5), ("noise_pgr_q95", 0.95)):
        below, at_most = float(np.mean(mc < g[col][0])), float(np.mean(mc <= g[col][0]))
        err = 4 * math.sqrt(q * (1 - q) * inv)
        assert below - err <= q <= at_most + err, (col, g[col][0], below, at_most)
