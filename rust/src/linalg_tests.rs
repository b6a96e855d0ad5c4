//! The unit tests of `linalg`.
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
    solve_body(&l, 3, &mut bc, 2);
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
    // the fixed 6x6 factor agrees with the dynamic one
    let mut a6 = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            a6[i][j] = if i == j { 7.0 + i as f64 } else { 1.0 / (1.0 + (i + j) as f64) };
        }
    }
    let c6 = Chol6::new(&a6).unwrap();
    let mut flat: Vec<f64> = a6.iter().flatten().copied().collect();
    assert!(cholesky_in_place(&mut flat, 6));
    let mut x = [1.0, -1.0, 2.0, 0.5, -0.25, 3.0];
    let mut xd = x;
    c6.solve(&mut x);
    small_cholesky_solve(&flat, 6, &mut xd);
    let mut xv = [1.0, -1.0, 2.0, 0.5, -0.25, 3.0];
    cholesky_solve_vecs(&flat, 6, &mut xv, 1);
    assert!((0..6).all(|i| (xv[i] - xd[i]).abs() < 1e-14));
    // several vectors at once: each gets the bits of its own solve
    let mut xs = [0.0; 18];
    for (k, c) in xs.chunks_exact_mut(6).enumerate() {
        c.copy_from_slice(&[1.0, -1.0, 2.0, 0.5, -0.25, 3.0]);
        c[k] += 4.0;
    }
    let mut each = xs;
    cholesky_solve_vecs(&flat, 6, &mut xs, 3);
    for c in each.chunks_exact_mut(6) {
        cholesky_solve_vecs(&flat, 6, c, 1);
    }
    assert_eq!(xs.map(f64::to_bits), each.map(f64::to_bits));
    let mut xr = [1.0, -1.0, 2.0, 0.5, -0.25, 3.0];
    c6.solve_rows(&mut xr, 1);
    for i in 0..6 {
        assert!((x[i] - xd[i]).abs() < 1e-14 && (x[i] - xr[i]).abs() < 1e-14);
    }
}
