//! Hand models as data (SPEC §7): fingers as DH rows, base transforms, the joint order with the
//! virtual wrist, and the motor → joint coupling.
//!
//! A joint angle is either a piecewise-linear function of one motor angle, `q = slope · m + b`
//! on the segment with `xmin < m < xmax` (strict; no segment → q = 0) — the Vizzy hand — or a
//! linear function of every synergy, `q = offset + Σ_i s_i · z_i` — the paradigmatic human hand
//! of SPEC §11 (offset = mean posture, s = Santello's synergies). A fully actuated hand is one
//! motor per joint with the segment `(-inf, inf, 1, 0)` (identity coupling). The local synergy
//! matrix S (nq x n_motors) holds the active slopes; row 0 (the wrist) is zero.
//!
//! A URDF hand (built by [`crate::urdf`]) is an origin/axis tree with one finger chain
//! per tip link: its joints are the tree's movable joints (no wrist), each with a coupling
//! (mimic chains and the motors give `Linear` couplings) and limits, which closing respects.

use crate::error::{FieldError, Item};
use crate::grasp::Array2;
use crate::kinematics::{self, Chain, Finger, PosedChain, Tree};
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
    /// Every number of it finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Coupling::Piecewise { segments, .. } => segments.iter().all(|s| s.slope.is_finite() && s.b.is_finite()),
            Coupling::Linear { offset, slopes } => offset.is_finite() && slopes.iter().all(|w| w.is_finite()),
        }
    }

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

/// One link's collision parts: (tree link, origin in that link's frame (mm), shape).
pub type LinkParts = Vec<(usize, Matrix4<f64>, crate::geometry::LinkShape)>;

/// The joints of a tree hand: its tree, the finger chains, and per movable joint (by column of
/// the tree) its name, coupling and limits `[lower, upper]` (rad or mm). With `wrist`, the hand
/// also has SPEC §2's virtual wrist (a reference hand's convention, for a reference hand written
/// as URDF): joint 0 of q, J and S, about world z through the world origin, never moving, with
/// a column for every contact (palm contacts included); the tree's joints follow it.
#[derive(Clone, Debug)]
pub struct TreeModel {
    pub tree: Tree,
    pub chains: Vec<Chain>,
    pub names: Vec<String>,
    pub coupling: Vec<Coupling>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub wrist: bool,
    /// per finger, the radius of its links for contact detection (mm, >= 0)
    pub radius: Vec<f64>,
    /// per finger and link, its collision parts (the URDF's `<collision>` primitives of the
    /// tree links it is made of: tree link, origin in that link's frame (mm), shape); a link
    /// without parts is its capsule
    pub parts: Vec<Vec<LinkParts>>,
}

impl TreeModel {
    /// The tree's joint values (by tree column, no wrist) at motor angles `m`.
    pub fn angles(&self, m: &[f64]) -> Vec<f64> {
        self.coupling.iter().map(|c| c.angle(m)).collect()
    }
}

/// The fingers of a hand: DH chains (the reference hands, with the virtual wrist) or the
/// chains of an origin/axis tree (URDF hands).
#[derive(Clone, Debug)]
pub enum Fingers {
    Dh(Vec<FingerModel>),
    Tree(Box<TreeModel>),
}

/// A hand posed at motor angles: its kinematic fingers.
#[derive(Clone, Debug)]
pub enum Posed {
    Dh(Vec<Finger>),
    Tree(Vec<PosedChain>),
}

impl Posed {
    /// The link-segment end points of finger `f` (0-based): joint origins and the tip.
    pub fn origins(&self, f: usize) -> Vec<Vector3<f64>> {
        match self {
            Posed::Dh(fs) => fs[f].origins(),
            Posed::Tree(cs) => cs[f].points.clone(),
        }
    }

    /// The point at fraction `alpha` of link `link` (1-based) of finger `finger` (1-based).
    pub fn link_point(&self, finger: i64, link: i64, alpha: f64, i: usize) -> Result<Vector3<f64>, FieldError> {
        match self {
            Posed::Dh(fs) => kinematics::link_point(fs, finger, link, alpha, i),
            Posed::Tree(cs) => kinematics::chain_point(cs, finger, link, alpha, i),
        }
    }
}

/// An immutable hand model. Joint order of a DH hand: the virtual wrist (index 0), then every
/// finger's joints in finger order; of a tree hand: its movable joints in file order.
#[derive(Clone, Debug)]
pub struct Hand {
    pub fingers: Fingers,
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
    pub fn new(fingers: Vec<FingerModel>, n_motors: usize) -> Result<Hand, FieldError> {
        if fingers.is_empty() {
            return Err(FieldError::new("fingers", "a hand needs at least one finger"));
        }
        if n_motors == 0 {
            return Err(FieldError::new("motors", "a hand needs at least one motor"));
        }
        let mut joint_finger = vec![0];
        let mut joint_index = vec![0];
        for (f, fg) in fingers.iter().enumerate() {
            if fg.dh.is_empty() {
                return Err(FieldError::new("dh", "the finger has no joints").at(Item::Finger(f + 1)));
            }
            if fg.coupling.len() != fg.dh.len() {
                return Err(FieldError::new("coupling", format!("{} DH rows but {} coupled joints", fg.dh.len(), fg.coupling.len())).at(Item::Finger(f + 1)));
            }
            if fg.base.iter().chain(fg.dh.iter().flatten()).any(|v| !v.is_finite()) {
                return Err(FieldError::new("dh", "non-finite entries in the base or the DH table").at(Item::Finger(f + 1)));
            }
            for (j, c) in fg.coupling.iter().enumerate() {
                let joint = Item::Joint { finger: f + 1, joint: j + 1 };
                match c {
                    Coupling::Piecewise { motor, segments } => {
                        if *motor >= n_motors {
                            return Err(FieldError::new("motor", format!("motor {} does not exist, the hand has motors 1..{}", motor + 1, n_motors)).at(joint));
                        }
                        if segments.iter().any(|s| s.xmin.is_nan() || s.xmax.is_nan() || !s.slope.is_finite() || !s.b.is_finite()) {
                            return Err(FieldError::new("segments", "a segment has a non-numeric entry").at(joint));
                        }
                    }
                    Coupling::Linear { offset, slopes } => {
                        if slopes.len() != n_motors {
                            return Err(FieldError::new("synergies", format!("{} synergy slopes, the hand has {} motors", slopes.len(), n_motors)).at(joint));
                        }
                        if !offset.is_finite() || slopes.iter().any(|v| !v.is_finite()) {
                            return Err(FieldError::new("synergies", "a non-finite slope or offset").at(joint));
                        }
                    }
                }
                joint_finger.push(f as i64 + 1);
                joint_index.push(j as i64 + 1);
            }
        }
        // the grasps of this hand have one Jacobian column per joint and S one per motor
        let max = crate::grasp::MAX_JOINTS;
        if joint_finger.len() > max {
            return Err(FieldError::new("fingers", format!("{} joints (the wrist included); at most {} are supported", joint_finger.len(), max)));
        }
        if n_motors > max {
            return Err(FieldError::new("motors", format!("{} motors; at most {} are supported", n_motors, max)));
        }
        Ok(Hand { fingers: Fingers::Dh(fingers), n_motors, joint_finger, joint_index, palm_origin: Vector3::zeros() })
    }

    /// A tree hand (built and validated by [`crate::urdf`]).
    pub fn from_tree(model: TreeModel, n_motors: usize) -> Result<Hand, FieldError> {
        let max = crate::grasp::MAX_JOINTS;
        if model.names.len() > max {
            return Err(FieldError::new("joints", format!("{} movable joints; at most {} are supported", model.names.len(), max)));
        }
        if n_motors == 0 || n_motors > max {
            return Err(FieldError::new("motors", format!("{} motors; a hand has 1..{}", n_motors, max)));
        }
        if model.chains.is_empty() {
            return Err(FieldError::new("tips", "a hand needs at least one finger"));
        }
        Ok(Hand { fingers: Fingers::Tree(Box::new(model)), n_motors, joint_finger: Vec::new(), joint_index: Vec::new(), palm_origin: Vector3::zeros() })
    }

    /// The DH fingers (empty for a tree hand).
    pub fn dh_fingers(&self) -> &[FingerModel] {
        match &self.fingers {
            Fingers::Dh(f) => f,
            Fingers::Tree(_) => &[],
        }
    }

    pub fn n_fingers(&self) -> usize {
        match &self.fingers {
            Fingers::Dh(f) => f.len(),
            Fingers::Tree(t) => t.chains.len(),
        }
    }

    /// The radius of finger `f`'s links for contact detection (DH hands: 0, segments).
    pub fn link_radius(&self, f: usize) -> f64 {
        match &self.fingers {
            Fingers::Dh(_) => 0.0,
            Fingers::Tree(t) => t.radius[f],
        }
    }

    /// Whether every joint lies within its limits at motor angles `m` (DH hands: no limits).
    pub fn within_limits(&self, m: &[f64]) -> bool {
        match &self.fingers {
            Fingers::Dh(_) => true,
            Fingers::Tree(t) => t.coupling.iter().zip(t.lower.iter().zip(&t.upper)).all(|(c, (lo, hi))| {
                let q = c.angle(m);
                q >= *lo && q <= *hi
            }),
        }
    }

    /// Whether every joint that motor `i` drives lies within its limits at motor angles `m`
    /// (DH hands: no limits); a joint the motor does not move never blocks it.
    pub fn within_limits_of(&self, i: usize, m: &[f64]) -> bool {
        match &self.fingers {
            Fingers::Dh(_) => true,
            Fingers::Tree(t) => t.coupling.iter().zip(t.lower.iter().zip(&t.upper)).filter(|(c, _)| c.drives(i)).all(|(c, (lo, hi))| {
                let q = c.angle(m);
                q >= *lo && q <= *hi
            }),
        }
    }

    /// The hand posed at motor angles `m`.
    pub fn posed(&self, m: &[f64]) -> Posed {
        match &self.fingers {
            Fingers::Dh(_) => Posed::Dh(self.fingers_at(m)),
            Fingers::Tree(t) => {
                let q = t.angles(m);
                Posed::Tree(t.chains.iter().map(|c| t.tree.pose(c, &q)).collect())
            }
        }
    }

    /// The link segments (start, end) of finger `f` (0-based) at motor angles `m`, link 1 first.
    pub fn finger_segments(&self, f: usize, m: &[f64]) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        match &self.fingers {
            Fingers::Dh(_) => self.finger_at(f, m).origins().windows(2).map(|w| (w[0], w[1])).collect(),
            Fingers::Tree(t) => t.tree.pose_by(&t.chains[f], |c| t.coupling[c].angle(m)).segments().map(|(a, b)| (*a, *b)).collect(),
        }
    }

    /// The translational Jacobian of contacts at `points` on (finger, link) of the posed hand:
    /// SPEC §2's rule with the wrist column for a DH hand, one column per movable joint for a
    /// tree hand.
    pub fn jacobian(&self, posed: &Posed, points: &[Vector3<f64>], finger: &[i64], link: &[i64]) -> Result<Array2, FieldError> {
        match posed {
            Posed::Dh(fs) => kinematics::hand_jacobian(fs, &self.joint_finger, &self.joint_index, points, finger, link),
            Posed::Tree(cs) => {
                let wrist = matches!(&self.fingers, Fingers::Tree(t) if t.wrist);
                kinematics::chain_jacobian(cs, self.nq(), wrist, points, finger, link)
            }
        }
    }

    /// The same hand with the palm-contact segments starting at `p` (finite).
    pub fn with_palm_origin(mut self, p: Vector3<f64>) -> Result<Hand, FieldError> {
        if p.iter().any(|v| !v.is_finite()) {
            return Err(FieldError::new("palm_origin", "three finite coordinates"));
        }
        self.palm_origin = p;
        Ok(self)
    }

    pub fn nq(&self) -> usize {
        match &self.fingers {
            Fingers::Dh(_) => self.joint_finger.len(),
            Fingers::Tree(t) => t.coupling.len() + t.wrist as usize,
        }
    }

    /// Fingers (0-based, in finger order) that motor `i` drives.
    pub fn fingers_of(&self, i: usize) -> Vec<usize> {
        match &self.fingers {
            Fingers::Dh(fs) => (0..fs.len()).filter(|&f| fs[f].coupling.iter().any(|c| c.drives(i))).collect(),
            Fingers::Tree(t) => {
                (0..t.chains.len()).filter(|&f| t.chains[f].path.iter().any(|&k| t.tree.joints[k].column.is_some_and(|c| t.coupling[c].drives(i)))).collect()
            }
        }
    }

    /// Kinematic DH finger `f` (0-based) at motor angles `m` (a DH hand's).
    pub fn finger_at(&self, f: usize, m: &[f64]) -> Finger {
        let fg = &self.dh_fingers()[f];
        let dh = fg.dh.iter().zip(&fg.coupling).map(|(r, c)| [r[0], r[1], r[2] + c.angle(m), r[3]]).collect();
        Finger { base: fg.base, dh }
    }

    /// All DH fingers at motor angles `m`.
    pub fn fingers_at(&self, m: &[f64]) -> Vec<Finger> {
        (0..self.dh_fingers().len()).map(|f| self.finger_at(f, m)).collect()
    }

    /// Joint angles q (nq; a DH hand's wrist first) at motor angles `m`.
    pub fn joint_angles(&self, m: &[f64]) -> Vec<f64> {
        if let Fingers::Tree(t) = &self.fingers {
            let q = t.angles(m);
            return if t.wrist { [0.0].into_iter().chain(q).collect() } else { q };
        }
        let mut q = vec![0.0];
        for fg in self.dh_fingers() {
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
        if let Fingers::Tree(t) = &self.fingers {
            for (j, c) in (t.wrist as usize..).zip(&t.coupling) {
                c.slopes_into(m, &mut s.data[j * nz..(j + 1) * nz]);
            }
            return s;
        }
        let mut j = 1;
        for fg in self.dh_fingers() {
            for c in &fg.coupling {
                c.slopes_into(m, &mut s.data[j * nz..(j + 1) * nz]);
                j += 1;
            }
        }
        s
    }

    /// Origin of finger `f`'s base frame (a tree hand: its first movable joint's origin at
    /// zero joint values).
    pub fn base_origin(&self, f: usize) -> Vector3<f64> {
        match &self.fingers {
            Fingers::Dh(fs) => kinematics::origin(&fs[f].base),
            Fingers::Tree(t) => t.tree.pose(&t.chains[f], &vec![0.0; t.coupling.len()]).points[0],
        }
    }
}
