//! The rank test of `Gc` (SPEC §3 step 4) and the orthonormal range of the internal forces
//! (SPEC §3 step 5).

use crate::linalg::Chol6;
use nalgebra::Matrix6;

/// `Gc` counts as rank-deficient when the smallest eigenvalue of the unit-diagonal scaling of
/// `A = Gc Kc Gcᵀ` is below this (σ_min/σ_max of the row-scaled `Gc` below 1e-6). On the
/// reference data singular combinations give ≤ 1e-15 and the worst-conditioned admissible
/// ones ~1e-7.
pub const RANK_TOL: f64 = 1e-12;
/// A row of `Gc` whose square norm (a diagonal entry of `A`) is at most this fraction of the
/// largest is rounding noise, and `Gc` is rank-deficient: a row that is zero in exact arithmetic
/// (say the torque rows when every kept direction passes through the object centre) comes out
/// ~1e-16 of the others, ~1e-32 in A, which the unit-diagonal scaling of the rank test would
/// blow up to a unit row. A real row is far above: the worst-conditioned admissible
/// combinations of the reference data are ~1e-7 after scaling.
pub const NOISE_ROW_TOL: f64 = 1e-24;
/// Internal-force directions are kept above this fraction of `||Kc Jc X S Y||_F` (SPEC §3.5).
pub const FORCE_RANK_TOL: f64 = 1e-9;

/// Cholesky factor of the 6x6 `A`; None when `Gc` is not of rank 6.
///
/// A row of `Gc` that is rounding noise ([`NOISE_ROW_TOL`]) makes it rank-deficient. Otherwise
/// the test is scale-free: with D = diag(A), the unit-diagonal `S = D^-½ A D^-½` must have
/// its smallest eigenvalue above [`RANK_TOL`] (estimated by three steps of inverse iteration
/// on the Cholesky factor of S, which can only overestimate λ_min, by a factor the steps
/// make negligible next to the ~1e-16 of a singular S). `L_A = D^½ L_S`.
#[inline]
pub(super) fn cholesky6(a: &Matrix6<f64>) -> Option<Chol6> {
    let mut d = [0.0; 6];
    let largest = (0..6).map(|i| a[(i, i)]).fold(0.0, f64::max);
    for i in 0..6 {
        let aii = a[(i, i)];
        if !(aii > NOISE_ROW_TOL * largest) || !aii.is_finite() {
            return None;
        }
        d[i] = aii.sqrt();
    }
    let s: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)] / (d[i] * d[j])));
    let mut c = Chol6::new(&s)?;
    // inverse iteration: x ← S⁻¹ x / |S⁻¹ x|, λ_min ≈ 1 / |S⁻¹ x| for unit x
    let mut x = [0.41, -0.32, 0.47, 0.29, -0.44, 0.49];
    let mut growth = 0.0;
    for _ in 0..3 {
        let n: f64 = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x.iter_mut().for_each(|v| *v /= n);
        c.solve(&mut x);
        growth = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !growth.is_finite() {
            return None;
        }
    }
    if !(1.0 / growth > RANK_TOL) {
        return None;
    }
    for i in 0..6 {
        for j in 0..=i {
            c.l[i][j] *= d[i];
        }
    }
    Some(c)
}

/// Orthonormal basis of the range of `p` (m x nz, column-major: nz columns of `p.len() / nz`
/// ≥ m; destroyed) by modified Gram–Schmidt with column pivoting and re-orthogonalisation;
/// directions whose residual norm is at most `tol` are dropped. Writes the basis into the
/// first r columns of `e` (row-major, stride nz) and, column-major like `p`, of `ec`; returns
/// r. Columns are contiguous so that the sums and updates over rows run over slices (the same
/// operations in the same order as over rows of a row-major `p`).
#[inline(always)]
pub(super) fn orthonormal_range(p: &mut [f64], e: &mut [f64], ec: &mut [f64], m: usize, nz: usize, tol: f64, used: &mut [bool]) -> usize {
    let cs = p.len() / nz;
    debug_assert!(cs >= m && ec.len() >= nz * cs);
    used.iter_mut().for_each(|u| *u = false);
    let col = |c: usize| c * cs..c * cs + m;
    let mut r = 0;
    while r < nz {
        let mut best = usize::MAX;
        let mut best_norm = 0.0;
        for c in 0..nz {
            if used[c] {
                continue;
            }
            let n2: f64 = p[col(c)].iter().map(|x| x * x).sum();
            if best == usize::MAX || n2 > best_norm {
                best = c;
                best_norm = n2;
            }
        }
        if best == usize::MAX || !(best_norm.sqrt() > tol) {
            break;
        }
        used[best] = true;
        // re-orthogonalise the chosen column against the basis so far
        let pb = &mut p[col(best)];
        for j in 0..r {
            let ej = &ec[col(j)];
            let d: f64 = ej.iter().zip(pb.iter()).map(|(x, y)| x * y).sum();
            for (x, &y) in pb.iter_mut().zip(ej) {
                *x -= d * y;
            }
        }
        let nrm: f64 = pb.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(nrm > tol) {
            break;
        }
        let er = &mut ec[col(r)];
        for (i, (x, &y)) in er.iter_mut().zip(pb.iter()).enumerate() {
            *x = y / nrm;
            e[i * nz + r] = *x;
        }
        let er = &ec[col(r)];
        for c in 0..nz {
            if used[c] {
                continue;
            }
            let pc = &mut p[col(c)];
            let d: f64 = er.iter().zip(pc.iter()).map(|(x, y)| x * y).sum();
            for (x, &y) in pc.iter_mut().zip(er) {
                *x -= d * y;
            }
        }
        r += 1;
    }
    r
}
