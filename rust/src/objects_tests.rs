//! The unit tests of `objects`.
use super::*;

#[test]
fn cube_entry_and_normals() {
    let cube = Object::new(Shape::Cube { dims: [60.0, 60.0, 60.0] }, [60.0, -10.0, 30.0], [0.0; 3]);
    // along x from outside: enters the inflated +x face at x = 92.5
    let t = cube.entry(&Vector3::new(100.0, -10.0, 30.1), &Vector3::new(90.0, -10.0, 30.1), true).unwrap();
    assert!((t - 0.75).abs() < 1e-12);
    assert!(cube.entry(&Vector3::new(100.0, -10.0, 30.0), &Vector3::new(95.0, -10.0, 30.0), true).is_none());
    let n = cube.normal(&Vector3::new(92.5, -10.0, 59.0));
    assert_eq!(n, Vector3::new(0.0, 0.0, -1.0));
    let n = cube.normal(&Vector3::new(92.5, -10.0, 30.0));
    assert_eq!(n, Vector3::new(-1.0, 0.0, 0.0));
    // the same in a rotated frame
    let r = rpy_matrix(0.3, -0.2, 1.1);
    let rc = cube.moved(&r, &Vector3::new(5.0, 6.0, 7.0));
    let (p0, p1) = (r * Vector3::new(100.0, -10.0, 30.1) + Vector3::new(5.0, 6.0, 7.0), r * Vector3::new(90.0, -10.0, 30.1) + Vector3::new(5.0, 6.0, 7.0));
    assert!((rc.entry(&p0, &p1, true).unwrap() - 0.75).abs() < 1e-9);
}

#[test]
fn sphere_and_cylinder() {
    let s = Object::new(Shape::Sphere { radius: 10.0 }, [0.0; 3], [0.0; 3]);
    assert!((s.entry(&Vector3::new(-20.0, 0.0, 0.0), &Vector3::new(-5.0, 0.0, 10.0), true).is_none()));
    assert!((s.entry(&Vector3::new(-20.0, 0.0, 0.0), &Vector3::new(20.0, 0.0, 0.0), true).unwrap() - 0.25).abs() < 1e-12);
    assert_eq!(s.entry(&Vector3::new(-20.0, 0.0, 0.0), &Vector3::new(-5.0, 0.0, 0.0), true), Some(1.0));
    let c = Object::new(Shape::Cylinder { radius: 10.0, height: 40.0 }, [0.0; 3], [0.0; 3]);
    assert!((c.entry(&Vector3::new(-24.0, 0.0, 5.0), &Vector3::new(0.0, 0.0, 5.0), true).unwrap() - 10.0 / 24.0).abs() < 1e-12);
    assert!(c.entry(&Vector3::new(-24.0, 0.0, 25.0), &Vector3::new(0.0, 0.0, 25.0), true).is_none());
    assert!((c.normal(&Vector3::new(-14.0, 0.0, 5.0)) - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
}
