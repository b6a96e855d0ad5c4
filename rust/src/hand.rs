//! Hand models as data (SPEC §7): fingers as DH rows, base transforms, the joint order with the
//! virtual wrist, and the motor → joint coupling.
//!
//! A joint angle is either a piecewise-linear function of one motor angle, `q = slope · m + b`
//! on the segment with `xmin < m < xmax` (strict; no segment → q = 0) — the Vizzy hand — or a
//! linear function of every synergy, `q = offset + Σ_i s_i · z_i` — the paradigmatic human hand
//! of SPEC §11 (offset = mean posture, s = Santello's synergies). A fully actuated hand is one
//! motor per joint with the segment `(-inf, inf, 1, 0)` (identity coupling). The local synergy
//! matrix S (nq x n_motors) holds the active slopes; row 0 (the wrist) is zero.

use crate::grasp::{Array2, GraspError};
use crate::kinematics::Finger;
use nalgebra::{Matrix4, Vector3};

/// One linear piece of a coupling table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub xmin: f64,
    pub xmax: f64,
    pub slope: f64,
    pub b: f64,
}

/// How one finger joint follows the motors (synergies).
#[derive(Clone, Debug)]
pub enum Coupling {
    /// `q = slope · m + b` of the active segment of one motor (0-based index)
    Piecewise { motor: usize, segments: Vec<Segment> },
    /// `q = offset + Σ_i slopes[i] · m_i` (one slope per motor)
    Linear { offset: f64, slopes: Vec<f64> },
}

impl Coupling {
    /// (slope, b) of the active segment at motor angle `m`, (0, 0) when none is.
    fn active(segments: &[Segment], m: f64) -> (f64, f64) {
        segments.iter().find(|s| s.xmin < m && m < s.xmax).map(|s| (s.slope, s.b)).unwrap_or((0.0, 0.0))
    }

    /// The joint angle at motor angles `m`.
    pub fn angle(&self, m: &[f64]) -> f64 {
        match self {
            Coupling::Piecewise { motor, segments } => {
                let (s, b) = Self::active(segments, m[*motor]);
                s * m[*motor] + b
            }
            Coupling::Linear { offset, slopes } => offset + slopes.iter().zip(m).map(|(s, x)| s * x).sum::<f64>(),
        }
    }

    /// The joint's row of the local synergy matrix at `m` (written into `row`, n_motors long).
    pub fn slopes_into(&self, m: &[f64], row: &mut [f64]) {
        match self {
            Coupling::Piecewise { motor, segments } => row[*motor] = Self::active(segments, m[*motor]).0,
            Coupling::Linear { slopes, .. } => row.copy_from_slice(slopes),
        }
    }

    /// Whether motor `i` moves this joint.
    pub fn drives(&self, i: usize) -> bool {
        match self {
            Coupling::Piecewise { motor, .. } => *motor == i,
            Coupling::Linear { slopes, .. } => slopes.get(i).is_some_and(|&s| s != 0.0),
        }
    }
}

/// One finger of the model: base transform, DH rows `(alpha, a, theta_offset, d)` (theta =
/// offset + joint angle) and the coupling of each of its joints.
#[derive(Clone, Debug)]
pub struct FingerModel {
    pub base: Matrix4<f64>,
    pub dh: Vec<[f64; 4]>,
    pub coupling: Vec<Coupling>,
}

/// An immutable hand model. Joint order: the virtual wrist (index 0), then every finger's
/// joints in finger order.
#[derive(Clone, Debug)]
pub struct Hand {
    pub fingers: Vec<FingerModel>,
    pub n_motors: usize,
    /// finger of joint j (0 = wrist), 1-based
    pub joint_finger: Vec<i64>,
    /// 1-based index of joint j inside its finger (0 for the wrist)
    pub joint_index: Vec<i64>,
    /// start of the palm segments (to each finger base) of palm-contact detection; the world
    /// origin unless the hand is moved
    pub palm_origin: Vector3<f64>,
}

impl Hand {
    pub fn new(fingers: Vec<FingerModel>, n_motors: usize) -> Result<Hand, GraspError> {
        if fingers.is_empty() {
            return Err(GraspError::new("fingers", "a hand needs at least one finger"));
        }
        if n_motors == 0 {
            return Err(GraspError::new("motors", "a hand needs at least one motor"));
        }
        let mut joint_finger = vec![0];
        let mut joint_index = vec![0];
        for (f, fg) in fingers.iter().enumerate() {
            if fg.dh.is_empty() {
                return Err(GraspError::new("fingers", format!("finger {} has no joints", f + 1)));
            }
            if fg.coupling.len() != fg.dh.len() {
                return Err(GraspError::new(
                    "coupling",
                    format!("finger {} has {} DH rows but {} coupled joints", f + 1, fg.dh.len(), fg.coupling.len()),
                ));
            }
            if fg.base.iter().chain(fg.dh.iter().flatten()).any(|v| !v.is_finite()) {
                return Err(GraspError::new("fingers", format!("finger {} has non-finite entries", f + 1)));
            }
            for (j, c) in fg.coupling.iter().enumerate() {
                match c {
                    Coupling::Piecewise { motor, segments } => {
                        if *motor >= n_motors {
                            return Err(GraspError::new(
                                "coupling",
                                format!("finger {} joint {} names motor {}, the hand has motors 1..{}", f + 1, j + 1, motor + 1, n_motors),
                            ));
                        }
                        if segments.iter().any(|s| s.xmin.is_nan() || s.xmax.is_nan() || !s.slope.is_finite() || !s.b.is_finite()) {
                            return Err(GraspError::new("coupling", format!("finger {} joint {} has a non-numeric segment", f + 1, j + 1)));
                        }
                    }
                    Coupling::Linear { offset, slopes } => {
                        if slopes.len() != n_motors {
                            return Err(GraspError::new(
                                "coupling",
                                format!("finger {} joint {} has {} synergy slopes, the hand has {} motors", f + 1, j + 1, slopes.len(), n_motors),
                            ));
                        }
                        if !offset.is_finite() || slopes.iter().any(|v| !v.is_finite()) {
                            return Err(GraspError::new("coupling", format!("finger {} joint {} has a non-finite slope", f + 1, j + 1)));
                        }
                    }
                }
                joint_finger.push(f as i64 + 1);
                joint_index.push(j as i64 + 1);
            }
        }
        Ok(Hand { fingers, n_motors, joint_finger, joint_index, palm_origin: Vector3::zeros() })
    }

    pub fn nq(&self) -> usize {
        self.joint_finger.len()
    }

    /// Fingers (0-based, in finger order) that motor `i` drives.
    pub fn fingers_of(&self, i: usize) -> Vec<usize> {
        (0..self.fingers.len()).filter(|&f| self.fingers[f].coupling.iter().any(|c| c.drives(i))).collect()
    }

    /// Kinematic finger `f` (0-based) at motor angles `m`.
    pub fn finger_at(&self, f: usize, m: &[f64]) -> Finger {
        let fg = &self.fingers[f];
        let dh = fg
            .dh
            .iter()
            .zip(&fg.coupling)
            .map(|(r, c)| [r[0], r[1], r[2] + c.angle(m), r[3]])
            .collect();
        Finger { base: fg.base, dh }
    }

    /// All fingers at motor angles `m`.
    pub fn fingers_at(&self, m: &[f64]) -> Vec<Finger> {
        (0..self.fingers.len()).map(|f| self.finger_at(f, m)).collect()
    }

    /// Joint angles q (nq, wrist first) at motor angles `m`.
    pub fn joint_angles(&self, m: &[f64]) -> Vec<f64> {
        let mut q = vec![0.0];
        for fg in &self.fingers {
            for c in &fg.coupling {
                q.push(c.angle(m));
            }
        }
        q
    }

    /// The local synergy matrix S (nq x n_motors) at motor angles `m`: the active slopes.
    pub fn synergy(&self, m: &[f64]) -> Array2 {
        let nz = self.n_motors;
        let mut s = Array2::new(vec![0.0; self.nq() * nz], self.nq(), nz);
        let mut j = 1;
        for fg in &self.fingers {
            for c in &fg.coupling {
                c.slopes_into(m, &mut s.data[j * nz..(j + 1) * nz]);
                j += 1;
            }
        }
        s
    }

    /// Origin of finger `f`'s base frame.
    pub fn base_origin(&self, f: usize) -> Vector3<f64> {
        crate::kinematics::origin(&self.fingers[f].base)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn seg(t: &[(f64, f64, f64, f64)]) -> Vec<Segment> {
        t.iter().map(|&(xmin, xmax, slope, b)| Segment { xmin, xmax, slope, b }).collect()
    }

    /// The Vizzy hand of SPEC §7.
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

    #[test]
    fn vizzy_synergy_and_strict_segments() {
        let h = vizzy();
        assert_eq!(h.nq(), 13);
        assert_eq!(h.fingers_of(2), vec![2, 3]);
        // m = 0 lies on no segment (strict): q = 0 and a zero synergy matrix
        assert!(h.joint_angles(&[0.0; 3]).iter().all(|&q| q == 0.0));
        assert!(h.synergy(&[0.0; 3]).data.iter().all(|&s| s == 0.0));
        let m = [2.0, 1.0, 1.0];
        let q = h.joint_angles(&m);
        assert!((q[1] - (0.294205 * 2.0 + 0.752880)).abs() < 1e-12);
        let s = h.synergy(&m);
        assert_eq!(s.at(1, 0), 0.294205);
        assert_eq!(s.at(10, 2), s.at(7, 2));
        assert_eq!(s.at(0, 0), 0.0);
    }
}
