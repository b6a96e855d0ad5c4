//! What a URDF or a hand file gives that must hold for the hand built from it to be what the
//! file says: unit axes of any finite length, one finger per tip link, no joint named like the
//! virtual wrist; and messages that name a few of many links. (A hand file's `origins` and
//! `base` are checked rigid where the file is read: the core takes a calibration verbatim.)

use crate::error::FieldError;
use nalgebra::Vector3;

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
#[path = "checks_tests.rs"]
mod tests;
