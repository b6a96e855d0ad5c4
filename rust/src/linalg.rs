//! Small dense kernels on row-major slices, used in the hot loop.
//!
//! nalgebra's dynamic decompositions allocate their results; the per-combination work of
//! [`crate::quasistatic`] runs millions of times and must not allocate, so the few
//! factorisations it needs on run-time-sized matrices (nq x nq, nz x nz) work in place on
//! workspace buffers here. Fixed 3- and 6-dimensional algebra uses nalgebra's stack types.

/// Cholesky factorisation in place: on success the lower triangle of `a` (n x n, row-major)
/// holds L with A = L Lᵀ (the strict upper triangle is left as it was). Returns false when A
/// is not (numerically) positive definite.
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    cholesky_body(a, n)
}

/// [`cholesky_in_place`] for the small systems of Newton's method (r ≤ nz): sizes 1–4 run
/// copies of the same code with n known at compile time (loops unrolled); the arithmetic, and
/// so every bit, is the general version's.
#[inline]
pub fn small_cholesky(a: &mut [f64], n: usize) -> bool {
    match n {
        1 => cholesky_body(a, 1),
        2 => cholesky_body(a, 2),
        3 => cholesky_body(a, 3),
        4 => cholesky_body(a, 4),
        _ => cholesky_body(a, n),
    }
}

/// Solve L Lᵀ x = b in place for one vector, with the factor of [`small_cholesky`] (or of
/// [`cholesky_in_place`]), specialised the same way (inlined: with n known where it is called,
/// only that copy remains).
#[inline(always)]
pub fn small_cholesky_solve(l: &[f64], n: usize, x: &mut [f64]) {
    match n {
        1 => solve_body(l, 1, x, 1),
        2 => solve_body(l, 2, x, 1),
        3 => solve_body(l, 3, x, 1),
        4 => solve_body(l, 4, x, 1),
        _ => solve_body(l, n, x, 1),
    }
}

#[inline(always)]
fn cholesky_body(a: &mut [f64], n: usize) -> bool {
    let a = &mut a[..n * n];
    for j in 0..n {
        let (upto, below) = a.split_at_mut((j + 1) * n);
        let rowj = &mut upto[j * n..];
        let d = rowj[j] - dot_n(rowj, rowj, j);
        if !(d > 0.0) || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        rowj[j] = d;
        let lj = &rowj[..j];
        for rowi in below.chunks_exact_mut(n) {
            rowi[j] = (rowi[j] - dot_n(rowi, lj, j)) / d;
        }
    }
    true
}

/// `Σ_{k<n} a[k] b[k]`, summed in order from −0.0 (the bits of [`dot`] over n terms); both
/// slices hold at least n values.
#[inline(always)]
fn dot_n(a: &[f64], b: &[f64], n: usize) -> f64 {
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = -0.0;
    for k in 0..n {
        s += a[k] * b[k];
    }
    s
}

/// The dot product of two slices (over the shorter length).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solve L Z = B in place (forward substitution; B is n x nrhs, row-major).
#[inline(always)]
fn forward_body(l: &[f64], n: usize, b: &mut [f64], nrhs: usize) {
    let b = &mut b[..n * nrhs];
    for i in 0..n {
        let (done, rest) = b.split_at_mut(i * nrhs);
        let bi = &mut rest[..nrhs];
        let li = &l[i * n..i * n + i];
        for (k, &lik) in li.iter().enumerate() {
            if lik != 0.0 {
                for (x, &y) in bi.iter_mut().zip(&done[k * nrhs..(k + 1) * nrhs]) {
                    *x -= lik * y;
                }
            }
        }
        let inv = 1.0 / l[i * n + i];
        bi.iter_mut().for_each(|x| *x *= inv);
    }
}

/// Solve L Lᵀ X = B in place for `nrhs` right-hand sides (B is n x nrhs, row-major).
#[inline(always)]
fn solve_body(l: &[f64], n: usize, b: &mut [f64], nrhs: usize) {
    forward_body(l, n, b, nrhs);
    let b = &mut b[..n * nrhs];
    for i in (0..n).rev() {
        let (head, later) = b.split_at_mut((i + 1) * nrhs);
        let bi = &mut head[i * nrhs..];
        for k in (i + 1)..n {
            let lki = l[k * n + i];
            if lki != 0.0 {
                for (x, &y) in bi.iter_mut().zip(&later[(k - i - 1) * nrhs..(k - i) * nrhs]) {
                    *x -= lki * y;
                }
            }
        }
        let inv = 1.0 / l[i * n + i];
        bi.iter_mut().for_each(|x| *x *= inv);
    }
}

/// Solve L Lᵀ x = b in place for each of the k vectors stored one after the other in `x`
/// (k x n, row-major): forward by row dot products, backward by row axpys (both over
/// contiguous rows of L). The vectors advance together, each with the arithmetic of a solve
/// of its own.
pub fn cholesky_solve_vecs(l: &[f64], n: usize, x: &mut [f64], k: usize) {
    let (l, x) = (&l[..n * n], &mut x[..k * n]);
    for i in 0..n {
        let (li, lii) = (&l[i * n..i * n + i], l[i * n + i]);
        for xv in x.chunks_exact_mut(n) {
            xv[i] = (xv[i] - dot_n(li, xv, i)) / lii;
        }
    }
    for i in (0..n).rev() {
        let (li, lii) = (&l[i * n..i * n + i], l[i * n + i]);
        for xv in x.chunks_exact_mut(n) {
            let (head, xi) = xv.split_at_mut(i);
            let v = xi[0] / lii;
            xi[0] = v;
            if v != 0.0 {
                for (xk, &lik) in head.iter_mut().zip(li) {
                    *xk -= lik * v;
                }
            }
        }
    }
}

/// A 6x6 Cholesky factor on the stack (loops of constant length, unrolled by the compiler).
#[derive(Clone, Copy, Debug, Default)]
pub struct Chol6 {
    pub l: [[f64; 6]; 6],
}

impl Chol6 {
    /// Factor a symmetric 6x6 matrix; None when it is not (numerically) positive definite.
    pub fn new(a: &[[f64; 6]; 6]) -> Option<Chol6> {
        let mut l = [[0.0; 6]; 6];
        for j in 0..6 {
            let mut d = a[j][j];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            if !(d > 0.0) || !d.is_finite() {
                return None;
            }
            let d = d.sqrt();
            l[j][j] = d;
            for i in (j + 1)..6 {
                let mut s = a[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                l[i][j] = s / d;
            }
        }
        Some(Chol6 { l })
    }

    /// x ← A⁻¹ x
    pub fn solve(&self, x: &mut [f64; 6]) {
        let l = &self.l;
        for i in 0..6 {
            let mut s = x[i];
            for k in 0..i {
                s -= l[i][k] * x[k];
            }
            x[i] = s / l[i][i];
        }
        for i in (0..6).rev() {
            let mut s = x[i];
            for k in (i + 1)..6 {
                s -= l[k][i] * x[k];
            }
            x[i] = s / l[i][i];
        }
    }

    /// B ← L⁻¹ B for B 6 x nrhs, row-major.
    pub fn forward_rows(&self, b: &mut [f64], nrhs: usize) {
        let l = &self.l;
        let b = &mut b[..6 * nrhs];
        for i in 0..6 {
            let (done, rest) = b.split_at_mut(i * nrhs);
            let bi = &mut rest[..nrhs];
            for k in 0..i {
                let lik = l[i][k];
                for (x, &y) in bi.iter_mut().zip(&done[k * nrhs..(k + 1) * nrhs]) {
                    *x -= lik * y;
                }
            }
            let inv = 1.0 / l[i][i];
            bi.iter_mut().for_each(|x| *x *= inv);
        }
    }

    /// B ← A⁻¹ B for B 6 x nrhs, row-major.
    pub fn solve_rows(&self, b: &mut [f64], nrhs: usize) {
        self.forward_rows(b, nrhs);
        let l = &self.l;
        let b = &mut b[..6 * nrhs];
        for i in (0..6).rev() {
            let (head, later) = b.split_at_mut((i + 1) * nrhs);
            let bi = &mut head[i * nrhs..];
            for k in (i + 1)..6 {
                let lki = l[k][i];
                for (x, &y) in bi.iter_mut().zip(&later[(k - i - 1) * nrhs..(k - i) * nrhs]) {
                    *x -= lki * y;
                }
            }
            let inv = 1.0 / l[i][i];
            bi.iter_mut().for_each(|x| *x *= inv);
        }
    }
}

/// LU factorisation with partial pivoting in place (n x n, row-major). Returns false when a
/// pivot is zero or not finite.
#[inline(always)]
pub fn lu_in_place(a: &mut [f64], n: usize, piv: &mut [usize]) -> bool {
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in (k + 1)..n {
            let v = a[i * n + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0) || !best.is_finite() {
            return false;
        }
        piv[k] = p;
        if p != k {
            for c in 0..n {
                a.swap(k * n + c, p * n + c);
            }
        }
        let inv = 1.0 / a[k * n + k];
        for i in (k + 1)..n {
            let f = a[i * n + k] * inv;
            a[i * n + k] = f;
            if f != 0.0 {
                for c in (k + 1)..n {
                    a[i * n + c] -= f * a[k * n + c];
                }
            }
        }
    }
    true
}

/// Solve A X = B with the factors of [`lu_in_place`] (B is n x nrhs, row-major, in place).
#[inline(always)]
pub fn lu_solve(lu: &[f64], n: usize, piv: &[usize], b: &mut [f64], nrhs: usize) {
    for k in 0..n {
        let p = piv[k];
        if p != k {
            for c in 0..nrhs {
                b.swap(k * nrhs + c, p * nrhs + c);
            }
        }
    }
    for i in 0..n {
        for k in 0..i {
            let f = lu[i * n + k];
            if f != 0.0 {
                for c in 0..nrhs {
                    b[i * nrhs + c] -= f * b[k * nrhs + c];
                }
            }
        }
    }
    for i in (0..n).rev() {
        for k in (i + 1)..n {
            let f = lu[i * n + k];
            if f != 0.0 {
                for c in 0..nrhs {
                    b[i * nrhs + c] -= f * b[k * nrhs + c];
                }
            }
        }
        let inv = 1.0 / lu[i * n + i];
        for c in 0..nrhs {
            b[i * nrhs + c] *= inv;
        }
    }
}

#[cfg(test)]
#[path = "linalg_tests.rs"]
mod tests;
