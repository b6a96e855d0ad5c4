//! What a URDF or a hand file gives that must hold for the hand built from it to be what the
//! file says: unit axes of any finite length, origin and base matrices that are rigid within
//! [`RIGID_TOL`] (the Jacobian's rule treats them as rotations), one finger per tip link.

use crate::error::FieldError;
use nalgebra::{Matrix3, Matrix4, Vector3};

/// Largest entry of `R Rᵀ − I` of an origin or base matrix's rotation part accepted: a
/// calibration written to 4 decimals (the Vizzy mounts: 8.9e-5) passes. The Jacobian's columns
/// `a × (p − o)` are the derivative of the contact points up to about this, relative.
pub const RIGID_TOL: f64 = 1e-3;

/// The unit vector along `v` (finite entries), or None when it is zero. Scaled by its largest
/// entry first, so no square overflows (an axis `0 -1e155 0`) or underflows (`0 -1e-200 0`).
pub fn unit(v: [f64; 3]) -> Option<Vector3<f64>> {
    let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    if (1e-100..1e100).contains(&m) {
        return Some(Vector3::from(v).normalize()); // no square out of range: the plain quotient
    }
    let s = Vector3::from(v) / m;
    Some(s / s.norm())
}

/// Why the rotation part of `m` (finite entries) is not a rotation within [`RIGID_TOL`], if it
/// is not: a reflection, or `R Rᵀ` off the identity.
pub fn not_rigid(m: &Matrix4<f64>) -> Option<String> {
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let off = (r * r.transpose() - Matrix3::identity()).abs().max();
    if !(off <= RIGID_TOL) {
        return Some(format!("its rotation part is not a rotation: R Rᵀ differs from the identity by {:.2e} (at most {:e} is accepted)", off, RIGID_TOL));
    }
    if r.determinant() < 0.0 {
        return Some("its rotation part is a reflection (determinant < 0), not a rotation".into());
    }
    None
}

/// Up to four names of a list, and how many there are in all when there are more: a message
/// stays one short line whatever the file holds.
pub fn few(names: &[&str]) -> String {
    match names.len() {
        n if n <= 4 => names.join(", "),
        n => format!("{}, ... ({} in all)", names[..3].join(", "), n),
    }
}

/// The first link named twice in a list of tip links, if any.
pub fn repeated(names: &[String]) -> Option<&str> {
    names.iter().enumerate().find(|(i, n)| names[..*i].contains(n)).map(|(_, n)| n.as_str())
}

/// A hand with the virtual wrist column has a column named "wrist": no joint may be.
pub fn wrist_clash<'a>(wrist: bool, mut joints: impl Iterator<Item = &'a str>) -> Option<FieldError> {
    let clash = wrist && joints.any(|n| n == "wrist");
    clash.then(|| super::joint_err("wrist", "has the name of the virtual wrist column that 'wrist: true' adds; rename the joint"))
}

#[cfg(test)]
mod tests {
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
    fn rigid_within_the_tolerance() {
        let mut m = Matrix4::identity();
        assert!(not_rigid(&m).is_none());
        m[(0, 1)] = 1e-4;
        assert!(not_rigid(&m).is_none());
        m[(0, 1)] = 0.01;
        assert!(not_rigid(&m).unwrap().contains("not a rotation"));
        let mut f = Matrix4::identity();
        f[(2, 2)] = -1.0;
        assert!(not_rigid(&f).unwrap().contains("reflection"));
        f[(2, 2)] = 2.0;
        assert!(not_rigid(&f).is_some());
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
}
