//! Conic programs solved with Clarabel: the margin index of SPEC §4b and the conic form of the
//! SynGrasp minimum used by `--solver clarabel`.
//!
//! Margin: maximise t over (y, t) with, for every kept contact and λ = λ0 + E y,
//! `λ·n − fmin ≥ t`, `fmax − |λ| ≥ t` (state 2: `fmax − s ≥ t`) and, for state 1,
//! `(mu λ·n − |λ_t|)/sqrt(1+mu²) ≥ t`. `t*` is in newtons: the distance from violating the
//! constraints; `t* > 0` means a strictly feasible force distribution exists.

use super::{tangents, Quality};
use crate::grasp::Grasp;
use crate::quasistatic::ForceMap;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::Vector3;

/// Rows of `b - A x ∈ K` under construction, as triplets.
struct Rows {
    ri: Vec<usize>,
    ci: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn new() -> Self {
        Rows { ri: vec![], ci: vec![], v: vec![], b: vec![] }
    }
    /// Start a row with constant `b`; returns its index.
    fn row(&mut self, b: f64) -> usize {
        self.b.push(b);
        self.b.len() - 1
    }
    fn put(&mut self, row: usize, col: usize, a: f64) {
        if a != 0.0 {
            self.ri.push(row);
            self.ci.push(col);
            self.v.push(a);
        }
    }
    /// A row for the affine form `offset + coef·y + extra` (the slack is that form):
    /// A = −coef, b = offset.
    fn affine(&mut self, offset: f64, coef: impl Iterator<Item = f64>) -> usize {
        let r = self.row(offset);
        for (c, a) in coef.enumerate() {
            self.put(r, c, -a);
        }
        r
    }
}

/// Coefficients of `w·λ` in y for a state-1 contact whose rows start at `row`.
fn dir_coef<'a>(map: &'a ForceMap<'_>, row: usize, w: Vector3<f64>) -> impl Iterator<Item = f64> + 'a {
    (0..map.r).map(move |c| w.x * map.e(row, c) + w.y * map.e(row + 1, c) + w.z * map.e(row + 2, c))
}

fn dir_offset(map: &ForceMap<'_>, row: usize, w: Vector3<f64>) -> f64 {
    w.x * map.lam0[row] + w.y * map.lam0[row + 1] + w.z * map.lam0[row + 2]
}

fn run(n: usize, q: Vec<f64>, rows: Rows, cones: Vec<SupportedConeT<f64>>) -> Option<Vec<f64>> {
    let m = rows.b.len();
    let a = CscMatrix::new_from_triplets(m, n, rows.ri, rows.ci, rows.v);
    let p = CscMatrix::<f64>::zeros((n, n));
    let settings = DefaultSettings { verbose: false, ..DefaultSettings::default() };
    let mut solver = DefaultSolver::new(&p, &q, &a, &rows.b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(solver.solution.x.clone()),
        _ => None,
    }
}

/// The margin index `t*` of a combination (SPEC §4b).
pub fn solve(grasp: &Grasp, map: &ForceMap<'_>) -> Quality {
    let r = map.r;
    let n = r + 1; // (y, t)
    let t = r;
    let cmu = (1.0 + grasp.mu * grasp.mu).sqrt();
    let mut rows = Rows::new();
    let mut n_nonneg = 0;
    // linear rows first
    for kc in map.kept {
        if kc.state == 1 {
            let nrm = grasp.normals[kc.contact];
            let row = rows.affine(dir_offset(map, kc.row, nrm) - grasp.fmin, dir_coef(map, kc.row, nrm));
            rows.put(row, t, 1.0);
            n_nonneg += 1;
        } else {
            let e = |c| map.e(kc.row, c);
            let row = rows.affine(map.lam0[kc.row] - grasp.fmin, (0..r).map(e));
            rows.put(row, t, 1.0);
            let row = rows.affine(grasp.fmax - map.lam0[kc.row], (0..r).map(|c| -e(c)));
            rows.put(row, t, 1.0);
            n_nonneg += 2;
        }
    }
    let mut cones = vec![SupportedConeT::NonnegativeConeT(n_nonneg)];
    for kc in map.kept.iter().filter(|k| k.state == 1) {
        let nrm = grasp.normals[kc.contact];
        // (fmax − t, λ) ∈ SOC4
        let row = rows.row(grasp.fmax);
        rows.put(row, t, 1.0);
        for a in 0..3 {
            rows.affine(map.lam0[kc.row + a], (0..r).map(|c| map.e(kc.row + a, c)));
        }
        cones.push(SupportedConeT::SecondOrderConeT(4));
        // (mu λ·n − sqrt(1+mu²) t, λ·t1, λ·t2) ∈ SOC3
        let (t1, t2) = tangents(&nrm);
        let row = rows.affine(grasp.mu * dir_offset(map, kc.row, nrm), dir_coef(map, kc.row, nrm * grasp.mu));
        rows.put(row, t, cmu);
        rows.affine(dir_offset(map, kc.row, t1), dir_coef(map, kc.row, t1));
        rows.affine(dir_offset(map, kc.row, t2), dir_coef(map, kc.row, t2));
        cones.push(SupportedConeT::SecondOrderConeT(3));
    }
    let mut q = vec![0.0; n];
    q[t] = -1.0;
    match run(n, q, rows, cones) {
        Some(x) if x[t].is_finite() => Quality::Value(x[t]),
        _ => Quality::Failed,
    }
}

/// The conic form of the SynGrasp minimum: minimise `Σ u_j` subject to `u_j s_j² ≥ 1/2`
/// and `s_j ≤ −σ_j(y)`. Returns `(Σ φ(σ(y*)), max_j σ_j(y*))` at the solver's y*, or None
/// when Clarabel finds no solution (no y makes every σ negative).
pub fn syngrasp_conic(grasp: &Grasp, map: &ForceMap<'_>) -> Option<(f64, f64)> {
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
    let x = run(n, q, rows, cones)?;
    let y = &x[..r];
    let v = super::syngrasp::value_at(grasp, map, y);
    Some(v)
}
