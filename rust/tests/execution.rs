//! Grasp execution (SPEC §8) of the Vizzy hand on a cube.

mod common;

use common::{vizzy, vizzy_closing};
use nalgebra::Vector3;
use pgr::control::Control;
use pgr::execution::{execute, grasp_parts, Closing};
use pgr::objects::{Object, Shape};

#[test]
fn vizzy_closes_on_a_cube() {
    let h = vizzy();
    let cube = Object::new(Shape::Cube { dims: [60.0; 3] }, [60.0, -10.0, 30.0], [0.0; 3]);
    let e = execute(&h, &cube, &vizzy_closing(), &Control::default()).unwrap();
    // the reference grasp CubePos2_1: thumb, middle, index tips and three palm contacts
    let got: Vec<(i64, i64)> = e.labels.iter().map(|l| (l.finger, l.link)).collect();
    assert_eq!(got, vec![(1, 3), (3, 3), (2, 3), (2, 0), (3, 0), (4, 0)]);
    assert!((e.labels[0].alpha - 0.8802).abs() < 1e-4);
    assert!((e.points[0] - Vector3::new(53.1267, -42.5, 62.29989)).norm() < 0.01);
    let g = grasp_parts(&h, &cube, &e, 0.8, 1.0, 30.0).unwrap();
    assert_eq!((g.jacobian.rows, g.jacobian.cols), (18, 13));
    assert_eq!((g.synergy.rows, g.synergy.cols), (13, 3));
}

/// Snapshot (the program's own output, not a reference): which contacts the corrected ring test
/// adds at (77, 3). The reference data has no grasp there; `tests/snapshots/` keeps the same
/// labels for the Python side.
#[test]
fn corrected_ring_test_at_the_tried_pose() {
    // at (77, 3) the reference tests the ring at the previous pose and misses its contact
    let h = vizzy();
    let cube = Object::new(Shape::Cube { dims: [60.0; 3] }, [77.0, 3.0, 30.5], [0.0; 3]);
    let labels = |quirk| {
        let e = execute(&h, &cube, &Closing { reference_quirks: quirk, ..vizzy_closing() }, &Control::default()).unwrap();
        e.labels.iter().map(|l| (l.finger, l.link)).collect::<Vec<_>>()
    };
    assert_eq!(labels(true), vec![(2, 3), (3, 3), (1, 3), (2, 0), (3, 0), (4, 0)]);
    assert_eq!(labels(false), vec![(2, 3), (3, 3), (4, 3), (1, 3), (2, 0), (3, 0), (4, 0)]);
}

#[test]
fn closing_stops_when_cancelled() {
    let h = vizzy();
    let cube = Object::new(Shape::Cube { dims: [60.0; 3] }, [60.0, -10.0, 30.0], [0.0; 3]);
    let control = Control::default();
    control.stop();
    assert!(execute(&h, &cube, &vizzy_closing(), &control).is_none());
}
