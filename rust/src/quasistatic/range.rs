//! The rank test of `Gc` (SPEC §3 step 4), the internal-force map P and its orthonormal range
//! (SPEC §3 step 5).

use super::terms::{GraspTerms, Kept};
use crate::linalg::{self, Chol6};
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx;
use crate::simd::{dot_sl, Ops, Portable, L, WIDTH};
use nalgebra::Matrix6;

/// `Gc` counts as rank-deficient when the smallest eigenvalue of the unit-diagonal scaling of
/// `A = Gc Kc Gcᵀ` is at most this (σ_min/σ_max of the row-scaled `Gc` at most 1e-6). On the
/// reference data singular combinations give ≤ 1e-15 in the normal frame (rounding amplified by
/// the scaling reaches ~1e-12 with the reference's state-2 frame).
pub const RANK_TOL: f64 = 1e-12;
/// A combination of rank 6 whose scaled smallest eigenvalue λ is at most this is *not
/// numerically determined*: its maps divide by λ, so rounding of the inputs at ε ≈ 2.2e-16
/// reaches its quality amplified ~ε/λ (a grasp translated by a metre, whose contact vectors
/// change by rounding alone, moves such a quality by 1e-5 at λ ≈ 1e-11). Up to this bound the
/// amplification stays below ~2e-8. Such a combination counts as inadmissible and is counted
/// apart (`n_undetermined`). On the reference data every admissible combination of the normal
/// frame has λ ≥ 7e-10 and every reference arg-max λ ≥ 1e-4 (the reference frame: ≥ 1e-3), so
/// no reference value depends on the combinations this leaves out (docs/method.md §3).
pub const DETERMINED_TOL: f64 = 1e-8;
/// A row of `Gc` whose square norm (a diagonal entry of `A`) is at most this fraction of the
/// largest is rounding noise, and `Gc` is rank-deficient: a row that is zero in exact arithmetic
/// (say the torque rows when every kept direction passes through the object centre) comes out
/// ~1e-16 of the others, ~1e-32 in A, which the unit-diagonal scaling of the rank test would
/// blow up to a unit row. A real row is far above: the worst-conditioned admissible
/// combinations of the reference data are ~1e-7 after scaling.
pub const NOISE_ROW_TOL: f64 = 1e-24;
/// Internal-force directions are kept above this fraction of `||Kc Jc X S Y||_F` (SPEC §3.5).
pub const FORCE_RANK_TOL: f64 = 1e-9;

/// Why the structural check refuses a combination.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// `Gc` is not of rank 6 (or A could not be factored).
    RankDeficient,
    /// `Gc` is of rank 6 but too ill-conditioned for its quality to be determined
    /// ([`DETERMINED_TOL`]).
    Undetermined,
}

/// Cholesky factor of the 6x6 `A`, or why the combination is refused.
///
/// A row of `Gc` that is rounding noise ([`NOISE_ROW_TOL`]) makes it rank-deficient. Otherwise
/// the test is scale-free: with D = diag(A), the unit-diagonal `S = D^-½ A D^-½` must have
/// its smallest eigenvalue above [`RANK_TOL`] to be of rank 6 and above [`DETERMINED_TOL`] to
/// be determined (λ_min estimated by three steps of inverse iteration on the Cholesky factor of
/// S, which can only overestimate it, by a factor the steps make negligible next to the ~1e-16
/// of a singular S). `L_A = D^½ L_S`.
#[inline]
pub(super) fn cholesky6(a: &Matrix6<f64>) -> Result<Chol6, Refusal> {
    let mut d = [0.0; 6];
    let largest = (0..6).map(|i| a[(i, i)]).fold(0.0, f64::max);
    for i in 0..6 {
        let aii = a[(i, i)];
        if !(aii > NOISE_ROW_TOL * largest) || !aii.is_finite() {
            return Err(Refusal::RankDeficient);
        }
        d[i] = aii.sqrt();
    }
    // the lower triangle of S: all that its factorisation reads
    let s: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|j| if j <= i { a[(i, j)] / (d[i] * d[j]) } else { 0.0 }));
    let mut c = Chol6::new(&s).ok_or(Refusal::RankDeficient)?;
    if !(lambda_min_bound(&c) > CERTAIN_LAMBDA) {
        let lambda = inverse_iteration_lambda(&c);
        if !(lambda > RANK_TOL) {
            return Err(Refusal::RankDeficient);
        }
        if !(lambda > DETERMINED_TOL) {
            return Err(Refusal::Undetermined);
        }
    }
    for i in 0..6 {
        for j in 0..=i {
            c.l[i][j] *= d[i];
        }
    }
    Ok(c)
}

/// Above this certified lower bound on λ_min of the factored S, the structural check passes
/// without its inverse iteration: 100x [`DETERMINED_TOL`], far beyond any rounding of the bound
/// or of the iteration.
const CERTAIN_LAMBDA: f64 = 100.0 * DETERMINED_TOL;

/// A lower bound on the smallest eigenvalue of `L Lᵀ`: `1 / ||L⁻¹||_F²` (the trace of
/// `(L Lᵀ)⁻¹` is `||L⁻¹||_F²`, at least its largest eigenvalue `1/λ_min`). The iteration of
/// [`inverse_iteration_lambda`] can only overestimate λ_min, so where this bound is above
/// [`CERTAIN_LAMBDA`] the iteration would pass too: the test's decision, and the factor, are
/// the same either way. L⁻¹ costs six divisions (its diagonal) and no dependent chain of
/// divisions; the iteration, 54 in a chain.
fn lambda_min_bound(c: &Chol6) -> f64 {
    let l = &c.l;
    let inv: [f64; 6] = std::array::from_fn(|i| 1.0 / l[i][i]);
    let mut x = [[0.0; 6]; 6];
    let mut frob = 0.0;
    for j in 0..6 {
        x[j][j] = inv[j];
        frob += inv[j] * inv[j];
        for i in j + 1..6 {
            let mut s = 0.0;
            for k in j..i {
                s += l[i][k] * x[k][j];
            }
            x[i][j] = -s * inv[i];
            frob += x[i][j] * x[i][j];
        }
    }
    1.0 / frob
}

/// Three steps of inverse iteration on S = L Lᵀ: x ← S⁻¹ x / |S⁻¹ x|, λ_min ≈ 1 / |S⁻¹ x| for
/// unit x (0 when the iteration overflows).
fn inverse_iteration_lambda(c: &Chol6) -> f64 {
    let mut x = [0.41, -0.32, 0.47, 0.29, -0.44, 0.49];
    let mut growth = 0.0;
    for _ in 0..3 {
        let n: f64 = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x.iter_mut().for_each(|v| *v /= n);
        c.solve(&mut x);
        growth = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !growth.is_finite() {
            return 0.0;
        }
    }
    1.0 / growth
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

/// [`orthonormal_range`] on P's rows in lanes (`prow[i]`: row i, column c in lane c; nz ≤
/// [`WIDTH`]; destroyed): the square norms of every column, and every column's projection on a
/// new basis vector, are summed and subtracted for all columns at once, each lane with its
/// column's operations in the scalar code's order (from −0.0, as `Iterator::sum`), so the basis
/// and r are the scalar code's, bit for bit. The chosen column's re-orthogonalisation and
/// normalisation run on it alone, in `ec`'s column r. Writes `e` and `ec` as the scalar code
/// does (`ec`'s column r may hold a dropped direction's residual).
pub(super) fn orthonormal_range_lanes(prow: &mut [L], e: &mut [f64], ec: &mut [f64], m: usize, nz: usize, tol: f64) -> usize {
    debug_assert!((1..=WIDTH).contains(&nz) && prow.len() >= m);
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked just above)
        return unsafe { range_avx(prow, e, ec, m, nz, tol) };
    }
    // SAFETY: Portable needs no CPU feature
    unsafe { range_lanes::<Portable>(prow, e, ec, m, nz, tol) }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn range_avx(prow: &mut [L], e: &mut [f64], ec: &mut [f64], m: usize, nz: usize, tol: f64) -> usize {
    // SAFETY: this function is only entered with AVX
    unsafe { range_lanes::<Avx>(prow, e, ec, m, nz, tol) }
}

/// # Safety
/// O's operations must be available.
#[inline(always)]
unsafe fn range_lanes<O: Ops>(prow: &mut [L], e: &mut [f64], ec: &mut [f64], m: usize, nz: usize, tol: f64) -> usize {
    let cs = ec.len() / nz;
    let prow = &mut prow[..m];
    let mut used = [false; WIDTH];
    let mut r = 0;
    while r < nz {
        let mut n2 = [0.0; WIDTH];
        // SAFETY: O's operations are available (this function's contract)
        unsafe {
            let mut acc = O::splat(-0.0);
            for row in prow.iter() {
                let x = O::ld(row);
                acc = O::add(acc, O::mul(x, x));
            }
            O::st(&mut n2, acc);
        }
        let mut best = usize::MAX;
        let mut best_norm = 0.0;
        for c in (0..nz).filter(|&c| !used[c]) {
            if best == usize::MAX || n2[c] > best_norm {
                best = c;
                best_norm = n2[c];
            }
        }
        if best == usize::MAX || !(best_norm.sqrt() > tol) {
            break;
        }
        used[best] = true;
        let (basis, rest) = ec.split_at_mut(r * cs);
        let pb = &mut rest[..m];
        for (x, row) in pb.iter_mut().zip(prow.iter()) {
            *x = row[best];
        }
        for j in 0..r {
            let ej = &basis[j * cs..j * cs + m];
            let d: f64 = ej.iter().zip(pb.iter()).map(|(x, y)| x * y).sum();
            for (x, &y) in pb.iter_mut().zip(ej) {
                *x -= d * y;
            }
        }
        let nrm: f64 = pb.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(nrm > tol) {
            break;
        }
        for (i, x) in pb.iter_mut().enumerate() {
            *x /= nrm;
            e[i * nz + r] = *x;
        }
        // SAFETY: O's operations are available (this function's contract)
        unsafe {
            let mut acc = O::splat(-0.0);
            for (row, &x) in prow.iter().zip(pb.iter()) {
                acc = O::add(acc, O::mul(O::splat(x), O::ld(row)));
            }
            // the chosen and the used columns change too: nothing reads them again
            for (row, &y) in prow.iter_mut().zip(pb.iter()) {
                O::st(row, O::sub(O::ld(row), O::mul(acc, O::splat(y))));
            }
        }
        r += 1;
    }
    r
}

/// The maps' V (transposed, nz x nq) and T' (6 x nz) of the combination at hand, and where its
/// P goes.
pub(super) struct PRows<'a> {
    pub v: &'a [f64],
    pub t6: &'a [f64],
    /// P, column-major: entry (row, z) at `z * mmax + row` (the scalar rows)
    pub p: &'a mut [f64],
    /// P's rows in lanes: entry (row, z) in lane z of `prow[row]` (the rows in lanes, nz ≤
    /// [`WIDTH`])
    pub prow: &'a mut [L],
    pub mmax: usize,
    /// scratch of nq lane registers: V's columns with the synergies in the lanes
    pub vt: &'a mut [L],
}

/// P's rows for the kept contacts: `F0 = k (row of Jc) V`, `P = F0 − k (column of Gc)ᵀ T'`;
/// returns `Σ F0²` (summed row by row, synergies inner). NZ = nz, or 0 (nz at run time); for
/// nz ≤ [`WIDTH`] the synergies run in the lanes of one register, each lane with the scalar
/// code's operations (every bit the same), and the rows stay in lanes (`out.prow`, for
/// [`orthonormal_range_lanes`]); otherwise they go to `out.p`, column-major.
#[inline(always)]
pub(super) fn p_rows<const NZ: usize>(model: &GraspTerms<'_>, kept: &[Kept], out: PRows<'_>) -> f64 {
    if NZ == 0 || NZ > WIDTH {
        return p_rows_scalar(model, kept, out);
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked just above)
        return unsafe { p_rows_avx::<NZ>(model, kept, out) };
    }
    // SAFETY: Portable needs no CPU feature
    unsafe { p_rows_lanes::<Portable, NZ>(model, kept, out) }
}

/// Row `rr` of kept contact `kc`: its row of Jc (state 2: along the kept direction) and of Gcᵀ.
#[inline(always)]
pub(super) fn contact_row<'m>(model: &'m GraspTerms<'_>, kc: &Kept, rr: usize) -> (&'m [f64], [f64; 6]) {
    let (i, nq) = (kc.contact, model.grasp.nq);
    if kc.state == 1 {
        let gi = &model.g[i];
        (&model.grasp.jacobian.data[(3 * i + rr) * nq..(3 * i + rr + 1) * nq], std::array::from_fn(|r6| gi[(r6, rr)]))
    } else {
        (&model.j2[i * nq..(i + 1) * nq], std::array::from_fn(|r6| model.g2[i][r6]))
    }
}

fn p_rows_scalar(model: &GraspTerms<'_>, kept: &[Kept], out: PRows<'_>) -> f64 {
    let (nq, nz) = (model.grasp.nq, model.grasp.nz);
    let mut f0_norm2 = 0.0;
    for kc in kept {
        let k = model.grasp.kc[kc.contact];
        for rr in 0..if kc.state == 1 { 3 } else { 1 } {
            let (jrow, g) = contact_row(model, kc, rr);
            for z in 0..nz {
                let f0 = k * linalg::dot(jrow, &out.v[z * nq..(z + 1) * nq]);
                f0_norm2 += f0 * f0;
                let gt: f64 = (0..6).map(|r6| g[r6] * out.t6[r6 * nz + z]).sum();
                out.p[z * out.mmax + kc.row + rr] = f0 - k * gt;
            }
        }
    }
    f0_norm2
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn p_rows_avx<const NZ: usize>(model: &GraspTerms<'_>, kept: &[Kept], out: PRows<'_>) -> f64 {
    // SAFETY: this function is only entered with AVX
    unsafe { p_rows_lanes::<Avx, NZ>(model, kept, out) }
}

/// # Safety
/// O's operations must be available.
#[inline(always)]
unsafe fn p_rows_lanes<O: Ops, const NZ: usize>(model: &GraspTerms<'_>, kept: &[Kept], out: PRows<'_>) -> f64 {
    let nq = model.grasp.nq;
    let vt = &mut out.vt[..nq];
    for (q, x) in vt.iter_mut().enumerate() {
        *x = std::array::from_fn(|z| if z < NZ { out.v[z * nq + q] } else { 0.0 });
    }
    let t6t: [L; 6] = std::array::from_fn(|r6| std::array::from_fn(|z| if z < NZ { out.t6[r6 * NZ + z] } else { 0.0 }));
    let mut f0_norm2 = 0.0;
    for kc in kept {
        let k = model.grasp.kc[kc.contact];
        for rr in 0..if kc.state == 1 { 3 } else { 1 } {
            let (jrow, g) = contact_row(model, kc, rr);
            let mut f0 = [0.0; WIDTH];
            // SAFETY: O's operations are available (this function's contract)
            unsafe {
                let kv = O::splat(k);
                let f = O::mul(kv, dot_sl::<O>(jrow, vt, nq));
                O::st(&mut f0, f);
                O::st(&mut out.prow[kc.row + rr], O::sub(f, O::mul(kv, dot_sl::<O>(&g, &t6t, 6))));
            }
            for z in 0..NZ {
                f0_norm2 += f0[z] * f0[z];
            }
        }
    }
    f0_norm2
}

#[cfg(test)]
#[path = "range_tests.rs"]
mod tests;
