//! Small dense kernels on row-major slices, used in the hot loop.
//!
//! nalgebra's dynamic decompositions allocate their results; the per-combination work of
//! [`crate::quasistatic`] runs millions of times and must not allocate, so the few
//! factorisations it needs on run-time-sized matrices (nq x nq, nz x nz) work in place on
//! workspace buffers here. Fixed 3- and 6-dimensional algebra uses nalgebra's stack types.

/// Cholesky factorisation in place: on success the lower triangle of `a` (n x n, row-major)
/// holds L with A = L Lᵀ. Returns false when A is not (numerically) positive definite.
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0) || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in (j + 1)..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// Solve L Lᵀ X = B in place for `nrhs` right-hand sides (B is n x nrhs, row-major).
pub fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64], nrhs: usize) {
    // forward: L Z = B
    for i in 0..n {
        for k in 0..i {
            let lik = l[i * n + k];
            if lik != 0.0 {
                for c in 0..nrhs {
                    b[i * nrhs + c] -= lik * b[k * nrhs + c];
                }
            }
        }
        let inv = 1.0 / l[i * n + i];
        for c in 0..nrhs {
            b[i * nrhs + c] *= inv;
        }
    }
    // backward: Lᵀ X = Z
    for i in (0..n).rev() {
        for k in (i + 1)..n {
            let lki = l[k * n + i];
            if lki != 0.0 {
                for c in 0..nrhs {
                    b[i * nrhs + c] -= lki * b[k * nrhs + c];
                }
            }
        }
        let inv = 1.0 / l[i * n + i];
        for c in 0..nrhs {
            b[i * nrhs + c] *= inv;
        }
    }
}

/// LU factorisation with partial pivoting in place (n x n, row-major). Returns false when a
/// pivot is zero or not finite.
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
mod tests {
    use super::*;

    #[test]
    fn cholesky_and_lu_solve_a_small_system() {
        let a = [4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let x = [1.0, -2.0, 0.5, 3.0, 0.25, -1.0];
        let mut b = [0.0; 6];
        for i in 0..3 {
            for c in 0..2 {
                b[i * 2 + c] = (0..3).map(|k| a[i * 3 + k] * x[k * 2 + c]).sum();
            }
        }
        let mut l = a;
        assert!(cholesky_in_place(&mut l, 3));
        let mut bc = b;
        cholesky_solve(&l, 3, &mut bc, 2);
        let mut lu = a;
        let mut piv = [0; 3];
        assert!(lu_in_place(&mut lu, 3, &mut piv));
        let mut bl = b;
        lu_solve(&lu, 3, &piv, &mut bl, 2);
        for i in 0..6 {
            assert!((bc[i] - x[i]).abs() < 1e-12);
            assert!((bl[i] - x[i]).abs() < 1e-12);
        }
        let mut singular = [1.0, 2.0, 2.0, 4.0];
        assert!(!cholesky_in_place(&mut singular, 2));
    }
}
