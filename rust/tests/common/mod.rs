//! Test fixtures shared by the integration tests: the Vizzy hand of SPEC §7 (the one copy of
//! its tables in the Rust tests), and grasps of that hand at a fixed closing pose, through
//! contacts at chosen links, normals towards the contacts' centroid.
#![allow(dead_code)]

use nalgebra::{Matrix4, Vector3};
use pgr::execution::{Closing, SlowDown};
use pgr::grasp::{Array2, Grasp, GraspParts};
use pgr::hand::{Coupling, FingerModel, Hand, Segment};
use pgr::kinematics::{hand_jacobian, link_point, Finger};

fn seg(t: &[(f64, f64, f64, f64)]) -> Vec<Segment> {
    t.iter().map(|&(xmin, xmax, slope, b)| Segment { xmin, xmax, slope, b }).collect()
}

/// The Vizzy hand of SPEC §7 (its tables end at 3.141593, the reference's rounding, not π).
#[allow(clippy::approx_constant)]
pub fn vizzy() -> Hand {
    use std::f64::consts::FRAC_PI_2;
    let thumb = [
        seg(&[(0.0, 1.810484, 0.579028, 0.275135), (1.810484, 3.141593, 0.294205, 0.752880)]),
        seg(&[(0.0, 1.192873, 0.190406, 0.083243), (1.192873, 1.894231, 0.458570, -0.227541), (1.894231, 3.141593, 0.551197, -0.392337)]),
        seg(&[
            (0.0, 0.813940, -0.105613, 0.091279),
            (0.813940, 1.315092, 0.032859, -0.018439),
            (1.315092, 2.328917, 0.139323, -0.155778),
            (2.328917, 3.141593, 0.568184, -1.154506),
        ]),
    ];
    let index = [
        seg(&[(0.0, 0.368213, -0.010687, 0.491122), (0.368213, 2.031109, 0.701941, 0.237090), (2.031109, 3.141593, 0.030511, 1.527349)]),
        seg(&[
            (0.0, 0.375000, 0.000929, -0.011004),
            (0.375000, 0.947581, 0.283933, -0.101879),
            (0.947581, 1.786290, 0.123278, 0.031678),
            (1.786290, 2.084677, 0.323322, -0.311375),
            (2.084677, 3.141593, 0.750463, -1.171696),
        ]),
        seg(&[
            (0.0, 0.342742, 0.000090, -0.058196),
            (0.342742, 0.745968, 0.226523, -0.129435),
            (0.745968, 1.600806, 0.145127, -0.078231),
            (1.600806, 2.076613, 0.269532, -0.267570),
            (2.076613, 3.141593, 0.316310, -0.337549),
        ]),
    ];
    let middle = [
        seg(&[(0.0, 1.535068, 0.484096, 0.445686), (1.535068, 2.145928, 0.537484, 0.394534), (2.145928, 3.141593, 0.199398, 1.101102)]),
        seg(&[(0.0, 1.443548, 0.401235, -0.384232), (1.443548, 1.941244, 0.191752, -0.092145), (1.941244, 3.141593, 0.588012, -0.884812)]),
        seg(&[(0.0, 3.141593, 0.256112, -0.215066)]),
    ];
    let m4 = |r: [f64; 12]| Matrix4::new(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11], 0.0, 0.0, 0.0, 1.0);
    let bases = [
        m4([-0.2982, 0.0799, -0.9512, 17.5949, 0.9187, -0.2462, -0.3087, -54.2112, -0.2588, -0.9659, 0.0, -4.5]),
        m4([-0.9885, 0.0, -0.1513, 121.4548, 0.1513, 0.0, -0.9885, -18.5950, 0.0, -1.0, -0.0, -4.5]),
        m4([-0.9966, -0.0, 0.0829, 126.2000, -0.0829, 0.0, -0.9966, 10.5000, -0.0, -1.0, -0.0, -4.5]),
        m4([-0.9470, -0.0, 0.3213, 120.6651, -0.3213, 0.0, -0.9470, 40.9395, -0.0, -1.0, -0.0, -4.5]),
    ];
    let thumb_dh = vec![[FRAC_PI_2, -22.5, 0.0, 0.0], [0.0, -33.0, 0.0, 0.0], [0.0, -28.48, 0.0, 0.0]];
    let finger_dh = vec![[0.0, -33.0, 0.0, 0.0], [0.0, -26.5, 0.0, 0.0], [0.0, -28.48, 0.0, 0.0]];
    let mk = |base, dh: &Vec<[f64; 4]>, motor: usize, t: &[Vec<Segment>; 3]| FingerModel {
        base,
        dh: dh.clone(),
        coupling: t.iter().map(|s| Coupling::Piecewise { motor, segments: s.clone() }).collect(),
    };
    Hand::new(
        vec![
            mk(bases[0], &thumb_dh, 0, &thumb),
            mk(bases[1], &finger_dh, 1, &index),
            mk(bases[2], &finger_dh, 2, &middle),
            mk(bases[3], &finger_dh, 2, &middle),
        ],
        3,
    )
    .unwrap()
}

/// The Vizzy hand's closing procedure (SPEC §8): the reference's and the thumb's slow-down.
pub fn vizzy_closing() -> Closing {
    Closing { slow_down: vec![SlowDown { motor: 0, above: 1.5, step: 0.0873 }], ..Closing::reference() }
}

/// The Vizzy fingers with joint angles `q` (three per finger, thumb first).
pub fn vizzy_fingers(q: &[f64; 12]) -> Vec<Finger> {
    vizzy()
        .dh_fingers()
        .iter()
        .enumerate()
        .map(|(f, fm)| Finger { base: fm.base, dh: fm.dh.iter().enumerate().map(|(j, r)| [r[0], r[1], r[2] + q[3 * f + j], r[3]]).collect() })
        .collect()
}

/// A grasp with the given (finger, link, alpha) contacts.
pub fn vizzy_grasp(contacts: &[(i64, i64, f64)]) -> Grasp {
    Grasp::new(vizzy_parts(contacts)).unwrap().0
}

/// The arrays of [`vizzy_grasp`] (to vary the synergies or the wrench).
pub fn vizzy_parts(contacts: &[(i64, i64, f64)]) -> GraspParts {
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
    GraspParts {
        points: Array2::new(pts.iter().flat_map(|p| p.iter().copied().collect::<Vec<_>>()).collect(), nc, 3),
        normals: Array2::new(pts.iter().flat_map(|p| (center - p).normalize().iter().copied().collect::<Vec<_>>()).collect(), nc, 3),
        center: center.iter().copied().collect(),
        jacobian: jac,
        synergy: Array2::new(syn, 13, 3),
        mu: 0.8,
        fmin: 1.0,
        fmax: 30.0,
        ..Default::default()
    }
}

/// Six contacts: thumb, index, middle at links 2 and 3.
pub fn six_contacts() -> Grasp {
    vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (1, 2, 0.4), (2, 2, 0.5), (4, 3, 0.5)])
}
