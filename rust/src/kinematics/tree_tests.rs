//! The unit tests of `tree`.
use super::*;

/// A three-joint tree finger (revolute, prismatic, revolute about skew axes) and a fixed tip.
fn tree() -> (Tree, Chain) {
    let m = |x: f64, y: f64, z: f64, r: f64| {
        let mut t = Rotation3::from_euler_angles(r, 0.5 * r, -r).to_homogeneous();
        t[(0, 3)] = x;
        t[(1, 3)] = y;
        t[(2, 3)] = z;
        t
    };
    let j = |name: &str, parent, origin, axis: Vector3<f64>, motion, column| TreeJoint {
        name: name.into(),
        parent,
        child: parent + 1,
        origin,
        axis: axis.normalize(),
        motion,
        column,
    };
    let joints = vec![
        j("a", 0, m(10.0, 2.0, 0.0, 0.3), Vector3::new(0.0, 0.0, 1.0), Some(Motion::Revolute), Some(0)),
        j("b", 1, m(30.0, 0.0, 1.0, -0.2), Vector3::new(1.0, 2.0, 0.5), Some(Motion::Prismatic), Some(1)),
        j("c", 2, m(20.0, -1.0, 0.0, 0.7), Vector3::new(0.3, -1.0, 0.2), Some(Motion::Revolute), Some(2)),
        j("tip", 3, m(15.0, 0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0), None, None),
    ];
    let links = ["palm", "l1", "l2", "l3", "tip"].map(String::from).to_vec();
    (Tree { base: m(1.0, 2.0, 3.0, 0.4), links, joints }, Chain { tip: 4, path: vec![0, 1, 2, 3] })
}

#[test]
fn chain_points_are_link_frame_origins_and_the_jacobian_matches_finite_differences() {
    let (t, ch) = tree();
    let q = [0.4, 3.0, -0.8];
    let posed = t.pose(&ch, &q);
    let frames = t.frames(&q);
    // a revolute joint's origin is its child link's origin; the tip is the tip link's
    for (k, l) in [(0, 1), (3, 4)] {
        assert!((posed.points[k] - origin(&frames[l])).norm() < 1e-12);
    }
    for link in 1..=3 {
        let p = chain_point(std::slice::from_ref(&posed), 1, link, 0.7, 0).unwrap();
        let jac = chain_jacobian(std::slice::from_ref(&posed), 3, false, &[p], &[1], &[link]).unwrap();
        for k in 0..3 {
            let h = 1e-6;
            let mut qp = q;
            qp[k] += h;
            let pp = chain_point(&[t.pose(&ch, &qp)], 1, link, 0.7, 0).unwrap();
            let d = (pp - p) / h;
            for r in 0..3 {
                assert!((d[r] - jac.at(r, k)).abs() < 1e-4, "link {} joint {} row {}: {} vs {}", link, k, r, d[r], jac.at(r, k));
            }
        }
    }
}

#[test]
fn rotate_about_z_is_the_full_product_bit_for_bit() {
    let mut seed = 7u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 4.0
    };
    for _ in 0..2000 {
        let r0 = nalgebra::Matrix3::from_fn(|_, _| next());
        let q = next();
        let full = r0 * Rotation3::from_axis_angle(&Vector3::z_axis(), q).matrix();
        let mut fast = r0;
        rotate_about_z(&mut fast, q);
        assert_eq!(fast, full, "q = {}", q);
    }
}
