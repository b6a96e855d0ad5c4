//! Kinematics of a hand (SPEC §2): standard Denavit–Hartenberg chains (the reference hands),
//! points on links and the translational hand Jacobian with the virtual wrist joint; origin/axis
//! trees (URDF hands) are in `tree`.

use crate::error::FieldError;
use crate::grasp::Array2;
use nalgebra::{Matrix4, Vector3};

/// One finger: its base transform and DH rows `(alpha, a, theta, d)` at the current pose.
#[derive(Clone, Debug)]
pub struct Finger {
    pub base: Matrix4<f64>,
    pub dh: Vec<[f64; 4]>,
}

/// The standard DH matrix of SPEC §2.
pub fn dh_matrix(alpha: f64, a: f64, theta: f64, d: f64) -> Matrix4<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (st, ct) = theta.sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

impl Finger {
    /// Frames 0..=n: frame 0 is the base, frame k = base · DH_1 ··· DH_k.
    pub fn frames(&self) -> Vec<Matrix4<f64>> {
        let mut out = Vec::with_capacity(self.dh.len() + 1);
        let mut t = self.base;
        out.push(t);
        for r in &self.dh {
            t *= dh_matrix(r[0], r[1], r[2], r[3]);
            out.push(t);
        }
        out
    }

    /// Origins of frames 0..=n (the joint origins and the fingertip).
    pub fn origins(&self) -> Vec<Vector3<f64>> {
        self.frames().iter().map(origin).collect()
    }
}

pub fn origin(t: &Matrix4<f64>) -> Vector3<f64> {
    Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)])
}

pub fn z_axis(t: &Matrix4<f64>) -> Vector3<f64> {
    Vector3::new(t[(0, 2)], t[(1, 2)], t[(2, 2)])
}

fn finger_of(fingers: &[Finger], f: i64, i: usize) -> Result<&Finger, FieldError> {
    if f < 1 || f as usize > fingers.len() {
        return Err(FieldError::new("finger", format!("contact {} names finger {}, the hand has fingers 1..{}", i + 1, f, fingers.len())));
    }
    Ok(&fingers[f as usize - 1])
}

/// The point at fraction `alpha` of link `link` (1-based) of finger `finger` (1-based): the
/// segment from the origin of frame `link - 1` to the origin of frame `link`.
pub fn link_point(fingers: &[Finger], finger: i64, link: i64, alpha: f64, i: usize) -> Result<Vector3<f64>, FieldError> {
    let fg = finger_of(fingers, finger, i)?;
    if link < 1 || link as usize > fg.dh.len() {
        return Err(FieldError::new("link", format!("contact {} names link {} of finger {}, which has links 1..{}", i + 1, link, finger, fg.dh.len())));
    }
    let o = fg.origins();
    let l = link as usize;
    Ok(o[l - 1] + alpha * (o[l] - o[l - 1]))
}

/// Translational Jacobian (3nc x nq) by the SynGrasp "V2" rule of SPEC §2.
///
/// `joint_finger[j]` is the finger of joint j (0 = the virtual wrist rotating about world z
/// through the origin), `joint_index[j]` its 1-based index in the finger. Every contact gets
/// the wrist column `z × p`; a contact on link l of finger f also gets, for each joint k <= l
/// of f, `z_k × (p - o_k)` with `z_k`, `o_k` the axis and origin of frame k - 1. Link 0 is the
/// palm (wrist column only).
pub fn hand_jacobian(
    fingers: &[Finger],
    joint_finger: &[i64],
    joint_index: &[i64],
    points: &[Vector3<f64>],
    finger: &[i64],
    link: &[i64],
) -> Result<Array2, FieldError> {
    let nq = joint_finger.len();
    let nc = points.len();
    if nq > crate::grasp::MAX_JOINTS {
        return Err(FieldError::new("joint_finger", format!("{} joints; at most {} are supported", nq, crate::grasp::MAX_JOINTS)));
    }
    if joint_index.len() != nq {
        return Err(FieldError::new("joint_index", "length differs from joint_finger"));
    }
    if finger.len() != nc || link.len() != nc {
        return Err(FieldError::new("finger", "finger and link labels need one entry per contact"));
    }
    let frames: Vec<Vec<Matrix4<f64>>> = fingers.iter().map(Finger::frames).collect();
    let zw = Vector3::new(0.0, 0.0, 1.0);
    let mut jac = Array2::new(vec![0.0; 3 * nc * nq], 3 * nc, nq);
    for (i, p) in points.iter().enumerate() {
        let mut put = |col: usize, v: Vector3<f64>| {
            for r in 0..3 {
                jac.data[(3 * i + r) * nq + col] = v[r];
            }
        };
        let l = link[i];
        if l < 0 {
            return Err(FieldError::new("link", format!("contact {} has link {} (< 0)", i + 1, l)));
        }
        if l > 0 {
            let fg = finger_of(fingers, finger[i], i)?;
            if l as usize > fg.dh.len() {
                return Err(FieldError::new("link", format!("contact {} names link {} of finger {}, which has links 1..{}", i + 1, l, finger[i], fg.dh.len())));
            }
        }
        for j in 0..nq {
            let jf = joint_finger[j];
            let k = joint_index[j];
            if jf == 0 {
                put(j, zw.cross(p));
            } else if l > 0 && jf == finger[i] && k >= 1 && k <= l {
                let t = &frames[jf as usize - 1][k as usize - 1];
                put(j, z_axis(t).cross(&(p - origin(t))));
            }
        }
    }
    Ok(jac)
}

mod tree;
pub use tree::*;

#[cfg(test)]
mod tests;
