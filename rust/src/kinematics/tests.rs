//! The unit tests of `kinematics`.
use super::*;

#[test]
fn jacobian_matches_finite_differences_of_link_points() {
    let base = Matrix4::new(0.0, -1.0, 0.0, 10.0, 1.0, 0.0, 0.0, 5.0, 0.0, 0.0, 1.0, -3.0, 0.0, 0.0, 0.0, 1.0);
    let q = [0.3, 0.7, -0.4];
    let mk = |q: [f64; 3]| Finger { base, dh: vec![[1.2, 20.0, q[0], 1.0], [0.0, 30.0, q[1], 0.0], [0.3, 25.0, q[2], 2.0]] };
    let f = mk(q);
    let p = link_point(std::slice::from_ref(&f), 1, 3, 0.6, 0).unwrap();
    let jac = hand_jacobian(&[f], &[1, 1, 1], &[1, 2, 3], &[p], &[1], &[3]).unwrap();
    for k in 0..3 {
        let h = 1e-6;
        let mut qp = q;
        qp[k] += h;
        let pp = link_point(&[mk(qp)], 1, 3, 0.6, 0).unwrap();
        let d = (pp - p) / h;
        for r in 0..3 {
            assert!((d[r] - jac.at(r, k)).abs() < 1e-4, "joint {} row {}", k, r);
        }
    }
}
