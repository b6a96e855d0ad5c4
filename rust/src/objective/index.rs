//! The SynGrasp index of SPEC §4a as a function of the internal-force coordinates y:
//! `V(y) = (1/nk) Σ φ(σ(λ0 + E y))` over the kept contacts' constraint functions
//! `σ1 = fmin − λ·n`, `σ2 = |λ| − fmax`, `σ3 = |λ|/sqrt(1+mu²) − λ·n` (state 2: σ1, σ2 of the
//! scalar force s along the kept direction). The quality is `1 / min_y V(y)`; the minimisers
//! live in [`crate::objective::syngrasp`].
//!
//! V is convex and coercive in y (E has orthonormal columns), so its minimum is global.

use crate::grasp::{Grasp, MAX_JOINTS};
use crate::linalg;
use crate::quasistatic::ForceMap;
use nalgebra::Vector3;

/// The barrier's switch point k of SPEC §4a.
pub const BARRIER_K: f64 = 1e-3;
/// Below this quality no force distribution of the combination keeps every constraint by k
/// (σ ≤ −k for all): with every σ ≤ −k each φ is at most 1/(2k²) and V (at most three
/// constraints per kept contact, divided by their number) at most 3/(2k²), so the quality is at
/// least 2k²/3 ≈ 6.7e-7. A PGR below it (typically ~6.6e-13, the quality of zero contact
/// forces with fmin = 1 N) says that the set cannot hold the object: `pgr learn` leaves such
/// grasps out, as those with no admissible combination.
pub const FEASIBLE_FLOOR: f64 = 2.0 * BARRIER_K * BARRIER_K / 3.0;
pub(super) const BA: f64 = 3.0 / (2.0 * BARRIER_K * BARRIER_K * BARRIER_K * BARRIER_K);
pub(super) const BB: f64 = 4.0 / (BARRIER_K * BARRIER_K * BARRIER_K);
pub(super) const BC: f64 = 3.0 / (BARRIER_K * BARRIER_K);

/// φ(σ) and its first two derivatives: `1/(2σ²)` for σ < −k, `aσ² + bσ + c` otherwise
/// (C², convex, increasing). One division: the powers of 1/σ are products of its reciprocal
/// (a division costs as much as several multiplications, and the derivatives are needed at
/// every Newton iteration for every constraint).
#[inline]
pub fn barrier(s: f64) -> (f64, f64, f64) {
    if s < -BARRIER_K {
        let i = 1.0 / s;
        let i2 = i * i;
        (0.5 * i2, -(i2 * i), 3.0 * (i2 * i2))
    } else {
        (BA * s * s + BB * s + BC, 2.0 * BA * s + BB, 2.0 * BA)
    }
}

/// Force of the state-1 contact whose rows start at `row`, at y.
#[inline]
pub fn force3(map: &ForceMap<'_>, row: usize, y: &[f64]) -> Vector3<f64> {
    force3_r(map, map.r, row, y)
}

#[inline(always)]
fn force3_r(map: &ForceMap<'_>, r: usize, row: usize, y: &[f64]) -> Vector3<f64> {
    let st = map.stride;
    let e = &map.e[row * st..];
    let y = &y[..r];
    Vector3::new(
        map.lam0[row] + linalg::dot(&e[..r], y),
        map.lam0[row + 1] + linalg::dot(&e[st..st + r], y),
        map.lam0[row + 2] + linalg::dot(&e[2 * st..2 * st + r], y),
    )
}

#[inline]
pub fn force1(map: &ForceMap<'_>, row: usize, y: &[f64]) -> f64 {
    force1_r(map, map.r, row, y)
}

#[inline(always)]
fn force1_r(map: &ForceMap<'_>, r: usize, row: usize, y: &[f64]) -> f64 {
    map.lam0[row] + linalg::dot(&map.e[row * map.stride..row * map.stride + r], &y[..r])
}

/// Σ φ(σ) at y (not divided by nk); with `deriv`, also its gradient `g` and Hessian `h`
/// (r x r, row-major with stride r).
///
/// The common sizes r = 1, 2, 3 (a hand with up to 3 synergies) run a copy of the same code
/// with r known at compile time (its loops unrolled); the arithmetic, and so every bit of the
/// result, is the same as the general version's.
#[inline]
pub fn value(grasp: &Grasp, map: &ForceMap<'_>, y: &[f64], deriv: Option<(&mut [f64], &mut [f64])>) -> f64 {
    match map.r {
        1 => value_r::<1, 1>(grasp, map, y, deriv),
        2 => value_r::<2, 2>(grasp, map, y, deriv),
        3 => value_r::<3, 3>(grasp, map, y, deriv),
        // the scratch vectors are zeroed on every call: sized for the usual hands, not the largest
        r if r <= 16 => value_r::<0, 16>(grasp, map, y, deriv),
        _ => value_r::<0, MAX_JOINTS>(grasp, map, y, deriv),
    }
}

/// [`value`] for r = R (R = 0: r from the map); A ≥ r sizes the scratch vectors.
#[inline(always)]
fn value_r<const R: usize, const A: usize>(grasp: &Grasp, map: &ForceMap<'_>, y: &[f64], deriv: Option<(&mut [f64], &mut [f64])>) -> f64 {
    let (r, st) = (if R == 0 { map.r } else { R }, map.stride);
    let (fmin, fmax) = (grasp.fmin, grasp.fmax);
    let cmu = (1.0 + grasp.mu * grasp.mu).sqrt();
    // 1/cmu for the derivatives only: σ3 itself divides (near the cone surface σ3 is a
    // difference of nearly equal terms, where an ulp of |λ|/cmu shows in φ)
    let icmu = 1.0 / cmu;
    let mut f = 0.0;
    let mut deriv = deriv;
    if let Some((g, h)) = deriv.as_mut() {
        g[..r].iter_mut().for_each(|x| *x = 0.0);
        h[..r * r].iter_mut().for_each(|x| *x = 0.0);
    }
    // Ecᵀn, Ecᵀu and Ecᵀg3 of the contact at hand (see below)
    let (mut en, mut eu, mut eg) = ([0.0; A], [0.0; A], [0.0; A]);
    for kc in map.kept {
        if kc.state == 1 {
            let n = grasp.normals[kc.contact];
            let l = force3_r(map, r, kc.row, y);
            let ln = l.dot(&n);
            let nr = l.norm();
            let (p1, d1, dd1) = barrier(fmin - ln);
            let (p2, d2, dd2) = barrier(nr - fmax);
            let (p3, d3, dd3) = barrier(nr / cmu - ln);
            f += p1 + p2 + p3;
            if let Some((g, h)) = deriv.as_mut() {
                // In the contact's force space the Hessian of the three terms is
                // dd1 n nᵀ + dd2 u uᵀ + dd3 g3 g3ᵀ + curv (I − u uᵀ) (u = λ/|λ|, g3 = u/cmu − n,
                // curv = (d2 + d3/cmu)/|λ|, 0 at λ = 0); with Ec the contact's three rows of E it maps
                // to y as Ecᵀ(·)Ec, formed from the r-vectors Ecᵀn, Ecᵀu and the Gram matrix EcᵀEc.
                let e = &map.e[kc.row * st..];
                let (e0, e1, e2) = (&e[..r], &e[st..st + r], &e[2 * st..2 * st + r]);
                let smooth = nr > 1e-300;
                let inv = if smooth { 1.0 / nr } else { 0.0 };
                let curv = (d2 + d3 * icmu) * inv;
                for a in 0..r {
                    en[a] = e0[a] * n.x + e1[a] * n.y + e2[a] * n.z;
                    eu[a] = (e0[a] * l.x + e1[a] * l.y + e2[a] * l.z) * inv;
                    eg[a] = eu[a] * icmu - en[a];
                    g[a] += -d1 * en[a] + d2 * eu[a] + d3 * eg[a];
                }
                let cu = dd2 - curv;
                for a in 0..r {
                    let ha = &mut h[a * r..(a + 1) * r];
                    let (na, ua, ga) = (dd1 * en[a], cu * eu[a], dd3 * eg[a]);
                    let (x0, x1, x2) = (curv * e0[a], curv * e1[a], curv * e2[a]);
                    for b in a..r {
                        ha[b] += na * en[b] + ua * eu[b] + ga * eg[b] + (x0 * e0[b] + x1 * e1[b] + x2 * e2[b]);
                    }
                }
            }
        } else {
            let s = force1_r(map, r, kc.row, y);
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

#[cfg(test)]
#[path = "index_tests.rs"]
mod tests;
