//! The unit tests of `grasp`.
use super::*;

/// A small valid grasp: three contacts on a sphere of radius 20 around (0, 0, 50), a
/// made-up Jacobian of rank 3 per contact.
pub fn tri_grasp() -> GraspParts {
    let c = [0.0, 0.0, 50.0];
    let dirs = [[1.0, 0.0, 0.0], [-0.5, 0.8660254037844386, 0.0], [-0.5, -0.8660254037844386, 0.0]];
    let mut pts = vec![];
    let mut nrm = vec![];
    for d in dirs {
        for k in 0..3 {
            pts.push(c[k] + 20.0 * d[k]);
            nrm.push(-d[k]);
        }
    }
    let nq = 7;
    let mut jac = vec![0.0; 9 * nq];
    for i in 0..9 {
        for j in 0..nq {
            jac[i * nq + j] = ((i * 7 + j * 3) % 11) as f64 - 5.0 + if i % nq == j { 10.0 } else { 0.0 };
        }
    }
    let mut syn = vec![0.0; nq * 2];
    for j in 0..nq {
        syn[j * 2] = 0.3 + 0.1 * j as f64;
        syn[j * 2 + 1] = if j % 2 == 0 { 0.5 } else { -0.2 };
    }
    GraspParts {
        points: Array2::new(pts, 3, 3),
        normals: Array2::new(nrm, 3, 3),
        center: c.to_vec(),
        jacobian: Array2::new(jac, 9, nq),
        synergy: Array2::new(syn, nq, 2),
        mu: 0.8,
        fmin: 1.0,
        fmax: 30.0,
        ..Default::default()
    }
}

#[test]
fn validation_names_the_field() {
    assert!(Grasp::new(tri_grasp()).is_ok());
    let mut p = tri_grasp();
    p.normals.data[4] = 0.1;
    p.normals.data[3] = 0.0;
    p.normals.data[5] = 0.0;
    assert_eq!(Grasp::new(p).unwrap_err().field, "normals");
    let mut p = tri_grasp();
    p.jacobian.rows = 8;
    p.jacobian.data.truncate(8 * 7);
    assert_eq!(Grasp::new(p).unwrap_err().field, "jacobian");
    let mut p = tri_grasp();
    p.fmax = 0.5;
    assert_eq!(Grasp::new(p).unwrap_err().field, "fmax");
    let mut p = tri_grasp();
    p.points.data[0] = f64::NAN;
    assert_eq!(Grasp::new(p).unwrap_err().field, "points");
    let mut p = tri_grasp();
    p.normals.data[0] *= 1.01;
    let (_, w) = Grasp::new(p).unwrap();
    assert_eq!(w.len(), 1);
}

#[test]
fn sizes_that_would_not_fit_in_memory_are_refused() {
    // a 3 x 200000 Jacobian: the default kq alone would need 320 GB
    let mut p = tri_grasp();
    p.points = Array2::new(vec![0.0; 3], 1, 3);
    p.normals = Array2::new(vec![0.0, 0.0, 1.0], 1, 3);
    p.jacobian = Array2::new(vec![1.0; 3 * 200_000], 3, 200_000);
    p.synergy = Array2::new(vec![1.0; 200_000], 200_000, 1);
    assert_eq!(Grasp::new(p).unwrap_err().field, "jacobian");
    let nc = 100;
    let mut p = tri_grasp();
    p.points = Array2::new(vec![1.0; 3 * nc], nc, 3);
    p.normals = Array2::new([0.0, 0.0, 1.0].repeat(nc), nc, 3);
    p.jacobian = Array2::new(vec![1.0; 3 * nc * MAX_JOINTS], 3 * nc, MAX_JOINTS);
    p.synergy = Array2::new(vec![1.0; MAX_JOINTS], MAX_JOINTS, 1);
    let e = Grasp::new(p).unwrap_err();
    assert!(e.field == "jacobian" && e.message.contains("too large"), "{}", e);
}
