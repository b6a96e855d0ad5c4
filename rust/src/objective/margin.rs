//! The margin index of SPEC §4b, solved with Clarabel: maximise t over (y, t) with, for every
//! kept contact and λ = λ0 + E y, `λ·n − fmin ≥ t`, `fmax − |λ| ≥ t` (state 2: `fmax − s ≥ t`)
//! and, for state 1, `(mu λ·n − |λ_t|)/sqrt(1+mu²) ≥ t`. `t*` is in newtons: the distance from
//! violating the constraints; `t* > 0` means a strictly feasible force distribution exists. A
//! solve whose status is not `Solved` is a failure ([`crate::objective::conic`]).

use super::conic::{self, dir_coef, dir_offset, tangents, ConicSettings, Rows, SolverCache};
use super::Quality;
use crate::grasp::Grasp;
use crate::quasistatic::ForceMap;
use clarabel::solver::SupportedConeT;

/// The margin index `t*` of a combination (SPEC §4b). The rows are laid out by shape (the
/// linear rows of the state-1 contacts, those of the state-2 contacts, then the cones of the
/// state-1 contacts; every coefficient kept, zeros too), so that with a `cache` every
/// combination with the same numbers of state-1 and state-2 contacts and the same r reuses
/// one Clarabel solver.
pub fn solve(grasp: &Grasp, map: &ForceMap<'_>, settings: &ConicSettings, mut cache: Option<&mut SolverCache>) -> Quality {
    let r = map.r;
    let n = r + 1; // (y, t)
    let t = r;
    let cmu = (1.0 + grasp.mu * grasp.mu).sqrt();
    let (mut rows, mut cones) = match cache.as_deref_mut() {
        Some(c) => (c.rows(), c.cones()),
        None => (Rows::dense(), Vec::new()),
    };
    let mut n_nonneg = 0;
    let n1 = map.kept.iter().filter(|k| k.state == 1).count();
    let key = ((n1 as u64) << 42) | (((map.kept.len() - n1) as u64) << 21) | r as u64;
    // linear rows first: state 1, then state 2
    let ordered = map.kept.iter().filter(|k| k.state == 1).chain(map.kept.iter().filter(|k| k.state != 1));
    for kc in ordered {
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
    cones.push(SupportedConeT::NonnegativeConeT(n_nonneg));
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
    // the cost: −t (on the stack for up to 16 synergies)
    let (mut small, mut large);
    let q: &mut [f64] = if n <= 17 {
        small = [0.0; 17];
        &mut small[..n]
    } else {
        large = vec![0.0; n];
        &mut large
    };
    q[t] = -1.0;
    match conic::solve_with(n, q, rows, cones, settings, cache.map(|c| (c, key))).x {
        Some(x) if x[t].is_finite() => Quality::Value(x[t]),
        _ => Quality::Failed,
    }
}
