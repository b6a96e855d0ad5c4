//! The unit tests of `checks`.
use super::*;

#[test]
fn unit_axes_of_any_finite_length() {
    for s in [1e-300, 1e-200, 1e-12, 1.0, 1e155, 1e300, f64::MAX] {
        let u = unit([0.0, -s, 0.0]).unwrap();
        assert_eq!(u, Vector3::new(0.0, -1.0, 0.0), "{}", s);
        let u = unit([s, s, 0.0]).unwrap();
        assert!((u - Vector3::new(1.0, 1.0, 0.0) / 2f64.sqrt()).norm() < 1e-15, "{}", s);
    }
    assert!(unit([0.0, 0.0, 0.0]).is_none());
    assert!(unit([0.0, f64::INFINITY, 0.0]).is_none());
}

#[test]
fn few_names() {
    assert_eq!(few(&["a", "b"]), "a, b");
    let many: Vec<String> = (0..100_000).map(|i| format!("l{}", i)).collect();
    let refs: Vec<&str> = many.iter().map(String::as_str).collect();
    assert_eq!(few(&refs), "l0, l1, l2, ... (100000 in all)");
}

#[test]
fn repeated_names() {
    let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    assert_eq!(repeated(&v(&["a", "b", "a"])), Some("a"));
    assert_eq!(repeated(&v(&["a", "b"])), None);
}
