//! Test fixtures: a Vizzy-like hand (SPEC §7 geometry at a fixed closing pose) holding an
//! object through contacts at chosen links, normals towards the contacts' centroid.

use crate::grasp::{Array2, Grasp, GraspParts};
use crate::kinematics::{hand_jacobian, link_point, Finger};
use nalgebra::{Matrix4, Vector3};
use std::f64::consts::FRAC_PI_2;

pub fn vizzy_fingers(q: &[f64; 12]) -> Vec<Finger> {
    let bases = [
        [-0.2982, 0.0799, -0.9512, 17.5949, 0.9187, -0.2462, -0.3087, -54.2112, -0.2588, -0.9659, 0.0, -4.5],
        [-0.9885, 0.0, -0.1513, 121.4548, 0.1513, 0.0, -0.9885, -18.5950, 0.0, -1.0, 0.0, -4.5],
        [-0.9966, 0.0, 0.0829, 126.2000, -0.0829, 0.0, -0.9966, 10.5000, 0.0, -1.0, 0.0, -4.5],
        [-0.9470, 0.0, 0.3213, 120.6651, -0.3213, 0.0, -0.9470, 40.9395, 0.0, -1.0, 0.0, -4.5],
    ];
    (0..4)
        .map(|f| {
            let b = &bases[f];
            let base = Matrix4::new(b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], b[8], b[9], b[10], b[11], 0.0, 0.0, 0.0, 1.0);
            let (a0, al0) = if f == 0 { (-22.5, FRAC_PI_2) } else { (-33.0, 0.0) };
            let a1 = if f == 0 { -33.0 } else { -26.5 };
            let dh = vec![[al0, a0, q[3 * f], 0.0], [0.0, a1, q[3 * f + 1], 0.0], [0.0, -28.48, q[3 * f + 2], 0.0]];
            Finger { base, dh }
        })
        .collect()
}

/// A grasp with the given (finger, link, alpha) contacts.
pub fn vizzy_grasp(contacts: &[(i64, i64, f64)]) -> Grasp {
    let q = [1.3687, 0.7615, 0.1359, 1.5976, 0.5564, 0.3908, 1.6263, 0.6641, 0.4596, 1.6263, 0.6641, 0.4596];
    let fingers = vizzy_fingers(&q);
    let pts: Vec<Vector3<f64>> = contacts.iter().enumerate().map(|(i, &(f, l, a))| link_point(&fingers, f, l, a, i).unwrap()).collect();
    let center = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    let finger: Vec<i64> = contacts.iter().map(|c| c.0).collect();
    let link: Vec<i64> = contacts.iter().map(|c| c.1).collect();
    let jf = [0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4];
    let ji = [0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3];
    let jac = hand_jacobian(&fingers, &jf, &ji, &pts, &finger, &link).unwrap();
    let slopes = [0.2942, 0.5512, 0.1393, 0.0305, 0.7505, 0.3163, 0.1994, 0.588, 0.2561, 0.1994, 0.588, 0.2561];
    let mut syn = vec![0.0; 13 * 3];
    for j in 0..12 {
        syn[(j + 1) * 3 + (j / 3).min(2)] = slopes[j];
    }
    let nc = pts.len();
    let parts = GraspParts {
        points: Array2::new(pts.iter().flat_map(|p| p.iter().copied().collect::<Vec<_>>()).collect(), nc, 3),
        normals: Array2::new(pts.iter().flat_map(|p| (center - p).normalize().iter().copied().collect::<Vec<_>>()).collect(), nc, 3),
        center: center.iter().copied().collect(),
        jacobian: jac,
        synergy: Array2::new(syn, 13, 3),
        mu: 0.8,
        fmin: 1.0,
        fmax: 30.0,
        ..Default::default()
    };
    Grasp::new(parts).unwrap().0
}

/// Six contacts: thumb, index, middle at links 2 and 3.
pub fn six_contacts() -> Grasp {
    vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (1, 2, 0.4), (2, 2, 0.5), (4, 3, 0.5)])
}
