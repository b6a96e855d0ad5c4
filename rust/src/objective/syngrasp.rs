//! The minimisers of the SynGrasp index (SPEC §4a, defined in [`crate::objective::index`]):
//! `quality = 1 / min_y V(y)`.
//!
//! The default minimiser is Newton's method with Armijo backtracking on the exact gradient and
//! Hessian ([`newton`], tolerances in [`NewtonSettings`]). [`conic()`] solves the same minimum
//! with Clarabel (power cones for `1/(2σ²)`, second-order cones for the norms), exact whenever
//! the optimum has every σ ≤ −k, and hands every other case to Newton.

use super::conic::{self, dir_coef, dir_offset, ConicSettings, Rows};
use super::index::{value, value_at, BARRIER_K};
use super::index_lanes::IndexLanes;
use super::Quality;
use crate::grasp::Grasp;
use crate::linalg;
use crate::quasistatic::ForceMap;
use clarabel::solver::SupportedConeT;

/// Tolerances and limits of the Newton minimiser.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSettings {
    /// Newton iterations at most
    pub max_iter: usize,
    /// converged when the Newton decrement λ²/2 is at most this fraction of V
    pub decrement_tol: f64,
    /// a full step taken when V was within this (relative) of its minimum ends the iteration:
    /// in Newton's quadratic regime it lands within ~this² of it, far below `decrement_tol`
    pub final_step_tol: f64,
    /// relative decrease per iteration below which the minimiser counts as stalled
    pub stall_tol: f64,
    /// stalled iterations in a row that end the iteration (a minimum on the kink |λ| = 0)
    pub stall_iterations: usize,
    /// Armijo's sufficient-decrease fraction
    pub armijo: f64,
    /// step halvings per line search at most
    pub max_halvings: usize,
    /// a full step whose decrease is above this multiple of the quadratic model's is followed
    /// by the steps 4d, 16d, … (at most `max_expansions` of them) while V falls
    pub expand_ratio: f64,
    pub max_expansions: usize,
    /// first ridge added to a Hessian that is not numerically positive definite, relative to
    /// its largest diagonal entry; it grows by `ridge_growth` until the factorisation succeeds
    pub ridge_start: f64,
    pub ridge_growth: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            max_iter: 200,
            decrement_tol: 1e-12,
            final_step_tol: 1e-7,
            stall_tol: 1e-12,
            stall_iterations: 3,
            armijo: 1e-4,
            max_halvings: 60,
            expand_ratio: 1.1,
            max_expansions: 4,
            ridge_start: 1e-12,
            ridge_growth: 100.0,
        }
    }
}

impl NewtonSettings {
    /// Tolerances finite and in (0, 1), counts >= 1, growth > 1.
    pub fn validate(&self) -> Result<(), String> {
        let unit = [self.decrement_tol, self.final_step_tol, self.stall_tol, self.armijo, self.ridge_start];
        if unit.iter().any(|t| !(*t > 0.0 && *t < 1.0))
            || self.max_iter == 0
            || self.stall_iterations == 0
            || self.max_halvings == 0
            || !(self.ridge_growth > 1.0 && self.ridge_growth.is_finite())
            || !(self.expand_ratio >= 1.0 && self.expand_ratio.is_finite())
        {
            return Err("newton settings: tolerances in (0, 1), counts >= 1, ridge_growth > 1, expand_ratio >= 1".into());
        }
        Ok(())
    }
}

/// The settings of both minimisers of the SynGrasp index.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MinimiserSettings {
    pub newton: NewtonSettings,
    pub conic: ConicSettings,
}

impl MinimiserSettings {
    pub fn validate(&self) -> Result<(), String> {
        self.newton.validate()?;
        self.conic.validate()
    }
}

/// Scratch space of the Newton minimiser (r <= nz).
pub struct NewtonWorkspace {
    pub y: Vec<f64>,
    g: Vec<f64>,
    h: Vec<f64>,
    /// gradient and Hessian at the first trial point of a line search
    gt: Vec<f64>,
    ht: Vec<f64>,
    d: Vec<f64>,
    yt: Vec<f64>,
    row: Vec<f64>,
    hl: Vec<f64>,
    /// the combination's forces in lane layout, for V and its derivatives
    lanes: IndexLanes,
    nz: usize,
}

impl NewtonWorkspace {
    /// The sizes it was made for: synergies, contacts.
    pub fn size(&self) -> (usize, usize) {
        (self.nz, self.lanes.nc())
    }
    pub fn new(nz: usize, nc: usize) -> Self {
        let v = |n| vec![0.0; n];
        let (y, g, gt, d, yt, row) = (v(nz), v(nz), v(nz), v(nz), v(nz), v(nz));
        NewtonWorkspace { y, g, h: v(nz * nz), gt, ht: v(nz * nz), d, yt, row, hl: v(nz * nz), lanes: IndexLanes::new(nc), nz }
    }
}

/// A starting point with every kept force near a moderate level along its contact normal
/// (state 1: the force vector towards `target · n`, which centres it in its friction cone;
/// state 2: the scalar towards `target`): least squares (convexity makes the start matter only
/// for speed).
#[inline(always)]
fn start<const R: usize>(grasp: &Grasp, map: &ForceMap<'_>, ws: &mut NewtonWorkspace) {
    let r = if R == 0 { map.r } else { R };
    if R == 0 {
        normal_equations(grasp, map, r, &mut ws.h[..r * r], &mut ws.g[..r]);
    } else {
        // r ≤ 4 (newton's copies): the sums on the stack, where they stay in registers
        let (mut h, mut g) = ([0.0; 16], [0.0; 4]);
        normal_equations(grasp, map, r, &mut h[..r * r], &mut g[..r]);
        ws.h[..r * r].copy_from_slice(&h[..r * r]);
        ws.g[..r].copy_from_slice(&g[..r]);
    }
    let (h, g) = (&mut ws.h, &mut ws.g);
    for i in 0..r {
        for j in 0..i {
            h[i * r + j] = h[j * r + i];
        }
    }
    let tr: f64 = (0..r).map(|i| h[i * r + i]).sum();
    for i in 0..r {
        h[i * r + i] += 1e-9 * tr + 1e-300;
    }
    ws.y[..r].copy_from_slice(&g[..r]);
    if linalg::small_cholesky(h, r) {
        linalg::small_cholesky_solve(h, r, &mut ws.y);
    } else {
        ws.y[..r].iter_mut().for_each(|x| *x = 0.0);
    }
}

/// The start's least-squares normal equations: `h` (r x r, its upper triangle) and `g` from
/// zero, one row per kept force component in the kept order: component `row` of E (a) towards
/// its goal.
#[inline(always)]
fn normal_equations(grasp: &Grasp, map: &ForceMap<'_>, r: usize, h: &mut [f64], g: &mut [f64]) {
    h.iter_mut().for_each(|x| *x = 0.0);
    g.iter_mut().for_each(|x| *x = 0.0);
    let target = grasp.fmin + 0.25 * (grasp.fmax - grasp.fmin);
    for kc in map.kept {
        let n = grasp.normals[kc.contact];
        let (rows, goals) = if kc.state == 1 { (3, [target * n.x, target * n.y, target * n.z]) } else { (1, [target, 0.0, 0.0]) };
        for (k, goal) in goals.into_iter().enumerate().take(rows) {
            let row = kc.row + k;
            let a = &map.e[row * map.stride..row * map.stride + r];
            let res = goal - map.lam0[row];
            for i in 0..r {
                g[i] += a[i] * res;
                for j in i..r {
                    h[i * r + j] += a[i] * a[j];
                }
            }
        }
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
pub fn newton(grasp: &Grasp, map: &ForceMap<'_>, ws: &mut NewtonWorkspace, st: &NewtonSettings) -> Quality {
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
    // a copy for each usual r, loops unrolled (the same operations in the same order: the same bits)
    match r {
        1 => newton_r::<1>(grasp, map, ws, st),
        2 => newton_r::<2>(grasp, map, ws, st),
        3 => newton_r::<3>(grasp, map, ws, st),
        4 => newton_r::<4>(grasp, map, ws, st),
        _ => newton_r::<0>(grasp, map, ws, st),
    }
}

/// [`newton`] for r = R internal-force coordinates (R = 0: r read at run time), r ≥ 1.
#[inline(always)]
fn newton_r<const R: usize>(grasp: &Grasp, map: &ForceMap<'_>, ws: &mut NewtonWorkspace, st: &NewtonSettings) -> Quality {
    let nk = map.kept.len();
    let r = if R == 0 { map.r } else { R };
    start::<R>(grasp, map, ws);
    ws.lanes.prepare(grasp, map);
    let mut f = ws.lanes.value(grasp, map, &ws.y[..r], Some((&mut ws.g, &mut ws.h)));
    let mut converged = false;
    let mut stalled = 0;
    for _ in 0..st.max_iter {
        // d = -H⁻¹ g, with a ridge if H is not numerically positive definite
        let mut ridge = 0.0;
        let hmax = (0..r).map(|i| ws.h[i * r + i].abs()).fold(0.0, f64::max);
        let hl = &mut ws.hl[..r * r];
        loop {
            hl.copy_from_slice(&ws.h[..r * r]);
            for i in 0..r {
                hl[i * r + i] += ridge;
            }
            if linalg::small_cholesky(hl, r) {
                break;
            }
            ridge = if ridge == 0.0 { st.ridge_start * hmax.max(1e-300) } else { ridge * st.ridge_growth };
            if !ridge.is_finite() {
                return Quality::Failed;
            }
        }
        for i in 0..r {
            ws.d[i] = -ws.g[i];
        }
        linalg::small_cholesky_solve(hl, r, &mut ws.d);
        let dec: f64 = -(0..r).map(|i| ws.g[i] * ws.d[i]).sum::<f64>();
        if !dec.is_finite() {
            return Quality::Failed;
        }
        if dec <= 2.0 * st.decrement_tol * f {
            converged = true;
            break;
        }
        // The full step is tried with the gradient and Hessian too whenever it cannot end the
        // iteration (ending needs dec ≤ 2·final_step_tol·ft with ft ≤ f): accepted, as it
        // nearly always is, it needs no second evaluation. The value is the same either way
        // (the derivatives do not enter it), so every result is too.
        let full_with_derivatives = dec > 2.0 * st.final_step_tol * f;
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..st.max_halvings {
            for i in 0..r {
                ws.yt[i] = ws.y[i] + t * ws.d[i];
            }
            let derivs = (t == 1.0 && full_with_derivatives).then_some((&mut ws.gt[..], &mut ws.ht[..]));
            let ft = ws.lanes.value(grasp, map, &ws.yt[..r], derivs);
            if ft <= f - st.armijo * t * dec {
                accepted = Some(ft);
                break;
            }
            t *= 0.5;
        }
        let Some(mut ft) = accepted else {
            // no decrease is representable any more: at the minimum to rounding
            converged = true;
            break;
        };
        // Far from the minimum, where a binding σ is on the barrier's 1/(2σ²) branch, V falls
        // along d faster than its quadratic model says (a full step only takes that σ from σ to
        // 4σ/3, and plain Newton crawls for tens of iterations). When the full step beat the
        // model's decrease dec/2 by `expand_ratio`, the steps 4d, 16d, … are tried (value only)
        // while V keeps falling, and the lowest is taken. Near the minimum the model is exact to
        // first order (the ratio tends to 1) and nothing is tried.
        let mut expanded = false;
        if t == 1.0 && full_with_derivatives && f - ft > st.expand_ratio * 0.5 * dec {
            let mut te = 1.0;
            for _ in 0..st.max_expansions {
                te *= 4.0;
                for i in 0..r {
                    ws.row[i] = ws.y[i] + te * ws.d[i];
                }
                let fe = ws.lanes.value(grasp, map, &ws.row[..r], None);
                if !(fe < ft) {
                    break;
                }
                ws.yt[..r].copy_from_slice(&ws.row[..r]);
                ft = fe;
                expanded = true;
            }
        }
        ws.y[..r].copy_from_slice(&ws.yt[..r]);
        if t == 1.0 && dec <= 2.0 * st.final_step_tol * ft {
            // a full step from within final_step_tol of the minimum (see NewtonSettings)
            f = ft;
            converged = true;
            break;
        }
        let f_prev = f;
        if t == 1.0 && full_with_derivatives && !expanded {
            std::mem::swap(&mut ws.g, &mut ws.gt);
            std::mem::swap(&mut ws.h, &mut ws.ht);
            f = ft;
        } else {
            f = ws.lanes.value(grasp, map, &ws.y[..r], Some((&mut ws.g, &mut ws.h)));
        }
        // A minimum on the kink of |λ| at λ = 0 (a contact whose best force is none) is
        // approached only linearly; stop when the decrease has become negligible.
        stalled = if f_prev - f <= st.stall_tol * f { stalled + 1 } else { 0 };
        if stalled >= st.stall_iterations {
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
///
/// Any status other than `Solved` (infeasible, reduced accuracy, iteration limit, …) also goes
/// to Newton: it minimises the same V, and its own failures are counted.
pub fn conic(grasp: &Grasp, map: &ForceMap<'_>, ws: &mut NewtonWorkspace, settings: &MinimiserSettings) -> Quality {
    match conic_form(grasp, map, &settings.conic) {
        Some((v, sig_max)) if sig_max <= -BARRIER_K => Quality::Value(map.kept.len() as f64 / v),
        _ => newton(grasp, map, ws, &settings.newton),
    }
}

/// The conic form of the SynGrasp minimum: minimise `Σ u_j` subject to `u_j s_j² ≥ 1/2`
/// and `s_j ≤ −σ_j(y)`. Returns `(Σ φ(σ(y*)), max_j σ_j(y*))` at the solver's y*, or None
/// when Clarabel's status is not a solution (e.g. infeasible: no y makes every σ negative).
fn conic_form(grasp: &Grasp, map: &ForceMap<'_>, settings: &ConicSettings) -> Option<(f64, f64)> {
    let r = map.r;
    let cmu = (1.0 + grasp.mu * grasp.mu).sqrt();
    let ns: usize = map.kept.iter().map(|k| if k.state == 1 { 3 } else { 2 }).sum();
    let n = r + 2 * ns; // (y, s, u)
    let (s0, u0) = (r, r + ns);
    let mut rows = Rows::new();
    let mut n_nonneg = 0;
    let mut j = 0; // running constraint index
    let mut first = Vec::with_capacity(map.kept.len());
    for kc in map.kept {
        first.push(j);
        if kc.state == 1 {
            let nrm = grasp.normals[kc.contact];
            // λ·n − fmin − s1 ≥ 0
            let row = rows.affine(dir_offset(map, kc.row, nrm) - grasp.fmin, dir_coef(map, kc.row, nrm));
            rows.put(row, s0 + j, 1.0);
            n_nonneg += 1;
            j += 3;
        } else {
            let e = |c| map.e(kc.row, c);
            let row = rows.affine(map.lam0[kc.row] - grasp.fmin, (0..r).map(e));
            rows.put(row, s0 + j, 1.0);
            // fmax ∓ s − s2 ≥ 0
            let row = rows.affine(grasp.fmax - map.lam0[kc.row], (0..r).map(|c| -e(c)));
            rows.put(row, s0 + j + 1, 1.0);
            let row = rows.affine(grasp.fmax + map.lam0[kc.row], (0..r).map(e));
            rows.put(row, s0 + j + 1, 1.0);
            n_nonneg += 3;
            j += 2;
        }
    }
    let mut cones = vec![SupportedConeT::NonnegativeConeT(n_nonneg)];
    for (kc, &jj) in map.kept.iter().zip(&first) {
        if kc.state != 1 {
            continue;
        }
        let nrm = grasp.normals[kc.contact];
        // (fmax − s2, λ) ∈ SOC4
        let row = rows.row(grasp.fmax);
        rows.put(row, s0 + jj + 1, 1.0);
        for a in 0..3 {
            rows.affine(map.lam0[kc.row + a], (0..r).map(|c| map.e(kc.row + a, c)));
        }
        cones.push(SupportedConeT::SecondOrderConeT(4));
        // (sqrt(1+mu²)(λ·n − s3), λ) ∈ SOC4
        let row = rows.affine(cmu * dir_offset(map, kc.row, nrm), dir_coef(map, kc.row, nrm * cmu));
        rows.put(row, s0 + jj + 2, cmu);
        for a in 0..3 {
            rows.affine(map.lam0[kc.row + a], (0..r).map(|c| map.e(kc.row + a, c)));
        }
        cones.push(SupportedConeT::SecondOrderConeT(4));
    }
    let zc = 0.5f64.powf(1.0 / 3.0);
    for jj in 0..ns {
        let row = rows.row(0.0);
        rows.put(row, u0 + jj, -1.0);
        let row = rows.row(0.0);
        rows.put(row, s0 + jj, -1.0);
        rows.row(zc);
        cones.push(SupportedConeT::PowerConeT(1.0 / 3.0));
    }
    let mut q = vec![0.0; n];
    for jj in 0..ns {
        q[u0 + jj] = 1.0;
    }
    let x = conic::solve(n, &q, rows, cones, settings).x?;
    Some(value_at(grasp, map, &x[..r]))
}

#[cfg(test)]
#[path = "syngrasp_tests.rs"]
mod tests;
