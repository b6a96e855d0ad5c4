//! The SynGrasp index (SPEC §4a): `quality = 1 / min_y V(y)`,
//! `V(y) = (1/nk) Σ φ(σ(λ0 + E y))` over the kept contacts' constraint functions
//! `σ1 = fmin − λ·n`, `σ2 = |λ| − fmax`, `σ3 = |λ|/sqrt(1+mu²) − λ·n` (state 2: σ1, σ2 of the
//! scalar force s along the normal).
//!
//! V is convex and coercive in y (E has orthonormal columns), so its minimum is global. The
//! default minimiser is Newton's method with Armijo backtracking on the exact gradient and
//! Hessian; it stops when the Newton decrement says V is within `1e-12` (relative) of its
//! minimum. [`conic`] solves the same minimum with Clarabel (power cones for `1/(2σ²)`, second-
//! order cones for the norms), exact whenever the optimum has every σ ≤ −k.

use super::Quality;
use crate::grasp::Grasp;
use crate::linalg;
use crate::quasistatic::ForceMap;
use nalgebra::{Matrix3, Vector3};

/// The barrier's switch point k of SPEC §4a.
pub const BARRIER_K: f64 = 1e-3;
const BA: f64 = 3.0 / (2.0 * BARRIER_K * BARRIER_K * BARRIER_K * BARRIER_K);
const BB: f64 = 4.0 / (BARRIER_K * BARRIER_K * BARRIER_K);
const BC: f64 = 3.0 / (BARRIER_K * BARRIER_K);

/// φ(σ) and its first two derivatives: `1/(2σ²)` for σ < −k, `aσ² + bσ + c` otherwise
/// (C², convex, increasing).
#[inline]
pub fn barrier(s: f64) -> (f64, f64, f64) {
    if s < -BARRIER_K {
        let s2 = s * s;
        (0.5 / s2, -1.0 / (s2 * s), 3.0 / (s2 * s2))
    } else {
        (BA * s * s + BB * s + BC, 2.0 * BA * s + BB, 2.0 * BA)
    }
}

const MAX_ITER: usize = 200;
const DECREMENT_TOL: f64 = 1e-12;
/// A full Newton step taken when V was within this (relative) of its minimum ends the iteration.
const FINAL_STEP_TOL: f64 = 1e-7;
/// Relative decrease per iteration below which the minimiser counts as stalled.
const STALL_TOL: f64 = 1e-12;

/// Scratch space of the Newton minimiser (r <= nz).
pub struct NewtonWorkspace {
    pub y: Vec<f64>,
    g: Vec<f64>,
    h: Vec<f64>,
    d: Vec<f64>,
    yt: Vec<f64>,
    row: Vec<f64>,
    hl: Vec<f64>,
    nz: usize,
}

impl NewtonWorkspace {
    pub fn new(nz: usize) -> Self {
        NewtonWorkspace { y: vec![0.0; nz], g: vec![0.0; nz], h: vec![0.0; nz * nz], d: vec![0.0; nz], yt: vec![0.0; nz], row: vec![0.0; nz], hl: vec![0.0; nz * nz], nz }
    }
}

/// Force of the state-1 contact whose rows start at `row`, at y.
#[inline]
fn force3(map: &ForceMap<'_>, row: usize, y: &[f64]) -> Vector3<f64> {
    let (r, st) = (map.r, map.stride);
    let e = &map.e[row * st..];
    Vector3::new(
        map.lam0[row] + linalg::dot(&e[..r], y),
        map.lam0[row + 1] + linalg::dot(&e[st..st + r], y),
        map.lam0[row + 2] + linalg::dot(&e[2 * st..2 * st + r], y),
    )
}

#[inline]
fn force1(map: &ForceMap<'_>, row: usize, y: &[f64]) -> f64 {
    map.lam0[row] + linalg::dot(&map.e[row * map.stride..row * map.stride + map.r], y)
}

/// Σ φ(σ) at y (not divided by nk); with `deriv`, also its gradient `g` and Hessian `h`
/// (r x r, row-major with stride r).
fn value(grasp: &Grasp, map: &ForceMap<'_>, y: &[f64], deriv: Option<(&mut [f64], &mut [f64])>) -> f64 {
    let (r, st) = (map.r, map.stride);
    let (fmin, fmax) = (grasp.fmin, grasp.fmax);
    let cmu = (1.0 + grasp.mu * grasp.mu).sqrt();
    let mut f = 0.0;
    let mut deriv = deriv;
    if let Some((g, h)) = deriv.as_mut() {
        g[..r].iter_mut().for_each(|x| *x = 0.0);
        h[..r * r].iter_mut().for_each(|x| *x = 0.0);
    }
    for kc in map.kept {
        if kc.state == 1 {
            let n = grasp.normals[kc.contact];
            let l = force3(map, kc.row, y);
            let ln = l.dot(&n);
            let nr = l.norm();
            let (p1, d1, dd1) = barrier(fmin - ln);
            let (p2, d2, dd2) = barrier(nr - fmax);
            let (p3, d3, dd3) = barrier(nr / cmu - ln);
            f += p1 + p2 + p3;
            if let Some((g, h)) = deriv.as_mut() {
                let u = if nr > 1e-300 { l / nr } else { Vector3::zeros() };
                let g3 = u / cmu - n;
                let gl = -n * d1 + u * d2 + g3 * d3;
                let mut hl: Matrix3<f64> = n * n.transpose() * dd1 + u * u.transpose() * dd2 + g3 * g3.transpose() * dd3;
                if nr > 1e-300 {
                    let curv = (d2 + d3 / cmu) / nr;
                    hl += (Matrix3::identity() - u * u.transpose()) * curv;
                }
                // g += Eᵀ gl ; h += Eᵀ hl E over the contact's three rows of E
                let e = &map.e[kc.row * st..];
                let (e0, e1, e2) = (&e[..r], &e[st..st + r], &e[2 * st..2 * st + r]);
                for a in 0..r {
                    let ea = Vector3::new(e0[a], e1[a], e2[a]);
                    g[a] += ea.dot(&gl);
                    let hea = hl * ea;
                    let ha = &mut h[a * r..(a + 1) * r];
                    for b in a..r {
                        ha[b] += hea.x * e0[b] + hea.y * e1[b] + hea.z * e2[b];
                    }
                }
            }
        } else {
            let s = force1(map, kc.row, y);
            let (p1, d1, dd1) = barrier(fmin - s);
            let (p2, d2, dd2) = barrier(s.abs() - fmax);
            f += p1 + p2;
            if let Some((g, h)) = deriv.as_mut() {
                let gs = -d1 + d2 * s.signum();
                let hs = dd1 + dd2;
                let e0 = &map.e[kc.row * st..kc.row * st + r];
                for a in 0..r {
                    g[a] += e0[a] * gs;
                    let ha = &mut h[a * r..(a + 1) * r];
                    let w = e0[a] * hs;
                    for b in a..r {
                        ha[b] += w * e0[b];
                    }
                }
            }
        }
    }
    if let Some((_, h)) = deriv.as_mut() {
        for a in 0..r {
            for b in 0..a {
                h[a * r + b] = h[b * r + a];
            }
        }
    }
    f
}

/// `(Σ φ(σ(y)), max σ(y))` at y, for checking a solution found elsewhere.
pub fn value_at(grasp: &Grasp, map: &ForceMap<'_>, y: &[f64]) -> (f64, f64) {
    let cmu = (1.0 + grasp.mu * grasp.mu).sqrt();
    let mut smax = f64::NEG_INFINITY;
    for kc in map.kept {
        if kc.state == 1 {
            let n = grasp.normals[kc.contact];
            let l = force3(map, kc.row, y);
            let (ln, nr) = (l.dot(&n), l.norm());
            smax = smax.max(grasp.fmin - ln).max(nr - grasp.fmax).max(nr / cmu - ln);
        } else {
            let s = force1(map, kc.row, y);
            smax = smax.max(grasp.fmin - s).max(s.abs() - grasp.fmax);
        }
    }
    (value(grasp, map, y, None), smax)
}

/// A starting point with every kept normal force near a moderate level: least squares on the
/// normal components (convexity makes the start matter only for speed).
fn start(grasp: &Grasp, map: &ForceMap<'_>, ws: &mut NewtonWorkspace) {
    let r = map.r;
    let target = grasp.fmin + 0.25 * (grasp.fmax - grasp.fmin);
    let (h, g, a) = (&mut ws.h, &mut ws.g, &mut ws.row);
    h[..r * r].iter_mut().for_each(|x| *x = 0.0);
    g[..r].iter_mut().for_each(|x| *x = 0.0);
    for kc in map.kept {
        // a: normal force per unit y; b0: normal force at y = 0
        let b0;
        if kc.state == 1 {
            let n = grasp.normals[kc.contact];
            for c in 0..r {
                a[c] = n.x * map.e(kc.row, c) + n.y * map.e(kc.row + 1, c) + n.z * map.e(kc.row + 2, c);
            }
            b0 = n.x * map.lam0[kc.row] + n.y * map.lam0[kc.row + 1] + n.z * map.lam0[kc.row + 2];
        } else {
            for c in 0..r {
                a[c] = map.e(kc.row, c);
            }
            b0 = map.lam0[kc.row];
        }
        for i in 0..r {
            g[i] += a[i] * (target - b0);
            for j in 0..r {
                h[i * r + j] += a[i] * a[j];
            }
        }
    }
    let tr: f64 = (0..r).map(|i| h[i * r + i]).sum();
    for i in 0..r {
        h[i * r + i] += 1e-9 * tr + 1e-300;
    }
    ws.y[..r].copy_from_slice(&g[..r]);
    if linalg::cholesky_in_place(h, r) {
        linalg::cholesky_solve(h, r, &mut ws.y, 1);
    } else {
        ws.y[..r].iter_mut().for_each(|x| *x = 0.0);
    }
}

/// `1 / min V` by damped Newton; the minimiser is left in `ws.y[..r]`.
///
/// Where V is smooth at its minimum (every kept force non-zero, which holds whenever the
/// quality is above ~1e-6) Newton converges quadratically to the decrement tolerance. A
/// minimum on the kink of some |λ_i| = 0 is approached linearly; the iteration stops when it
/// stalls and the value is kept only when the barrier's quadratic branch is active there (the
/// quality is then below ~1e-6 · nk, and the approximation can only lower it); a stall
/// anywhere else is reported as a failure.
pub fn newton(grasp: &Grasp, map: &ForceMap<'_>, ws: &mut NewtonWorkspace) -> Quality {
    let nk = map.kept.len();
    if nk == 0 {
        return Quality::Value(0.0);
    }
    let r = map.r;
    if r == 0 {
        let f = value(grasp, map, &[], None);
        return Quality::Value(nk as f64 / f);
    }
    debug_assert!(r <= ws.nz);
    start(grasp, map, ws);
    let mut f = value(grasp, map, &ws.y[..r], Some((&mut ws.g, &mut ws.h)));
    let mut converged = false;
    let mut stalled = 0;
    for _ in 0..MAX_ITER {
        // d = -H⁻¹ g, with a ridge if H is not numerically positive definite
        let mut ridge = 0.0;
        let hmax = (0..r).map(|i| ws.h[i * r + i].abs()).fold(0.0, f64::max);
        let hl = &mut ws.hl[..r * r];
        loop {
            hl.copy_from_slice(&ws.h[..r * r]);
            for i in 0..r {
                hl[i * r + i] += ridge;
            }
            if linalg::cholesky_in_place(hl, r) {
                break;
            }
            ridge = if ridge == 0.0 { 1e-12 * hmax.max(1e-300) } else { ridge * 100.0 };
            if !ridge.is_finite() {
                return Quality::Failed;
            }
        }
        for i in 0..r {
            ws.d[i] = -ws.g[i];
        }
        linalg::cholesky_solve(hl, r, &mut ws.d, 1);
        let dec: f64 = -(0..r).map(|i| ws.g[i] * ws.d[i]).sum::<f64>();
        if !dec.is_finite() {
            return Quality::Failed;
        }
        if dec <= 2.0 * DECREMENT_TOL * f {
            converged = true;
            break;
        }
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..60 {
            for i in 0..r {
                ws.yt[i] = ws.y[i] + t * ws.d[i];
            }
            let ft = value(grasp, map, &ws.yt[..r], None);
            if ft <= f - 1e-4 * t * dec {
                accepted = Some(ft);
                break;
            }
            t *= 0.5;
        }
        let Some(ft) = accepted else {
            // no decrease is representable any more: at the minimum to rounding
            converged = true;
            break;
        };
        ws.y[..r].copy_from_slice(&ws.yt[..r]);
        if t == 1.0 && dec <= 2.0 * FINAL_STEP_TOL * ft {
            // a full step from within FINAL_STEP_TOL of the minimum: in Newton's quadratic
            // regime it lands within ~FINAL_STEP_TOL² of it, far below DECREMENT_TOL
            f = ft;
            converged = true;
            break;
        }
        let f_prev = f;
        f = value(grasp, map, &ws.y[..r], Some((&mut ws.g, &mut ws.h)));
        // A minimum on the kink of |λ| at λ = 0 (a contact whose best force is none) is
        // approached only linearly; stop when the decrease has become negligible.
        stalled = if f_prev - f <= STALL_TOL * f { stalled + 1 } else { 0 };
        if stalled >= 3 {
            break;
        }
    }
    if !f.is_finite() || !(f > 0.0) {
        return Quality::Failed;
    }
    if !converged && value_at(grasp, map, &ws.y[..r]).1 < -BARRIER_K {
        // not converged on a smooth, strictly feasible part of V: a numerical failure
        return Quality::Failed;
    }
    Quality::Value(nk as f64 / f)
}

/// `1 / min V` through Clarabel: minimise `Σ u_j` with `u_j s_j² ≥ 1/2` (power cone), where
/// `s_j ≤ −σ_j` are second-order-cone / linear constraints. Exact when the optimum has every
/// σ ≤ −k; otherwise (infeasible or a σ in (−k, ∞), quality below ~1e-4) the barrier's
/// quadratic branch is active and the Newton minimiser gives the answer.
pub fn conic(grasp: &Grasp, map: &ForceMap<'_>, ws: &mut NewtonWorkspace) -> Quality {
    match super::margin::syngrasp_conic(grasp, map) {
        Some((v, sig_max)) if sig_max <= -BARRIER_K => Quality::Value(map.kept.len() as f64 / v),
        _ => newton(grasp, map, ws),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barrier_is_c2_at_the_switch() {
        let (a, b) = (barrier(-BARRIER_K - 1e-12), barrier(-BARRIER_K + 1e-12));
        assert!((a.0 - b.0).abs() < 1e-6 * a.0);
        assert!((a.1 - b.1).abs() < 1e-6 * a.1);
        assert!((a.2 - b.2).abs() < 1e-3 * a.2);
    }
}
