//! Origin/axis trees (URDF hands): link frames, finger chains posed at joint values
//! and their Jacobian (one column per movable joint; SPEC §2's virtual wrist only on request).

use super::origin;
use crate::error::{FieldError, Item};
use crate::grasp::Array2;
use nalgebra::{Matrix4, Rotation3, Translation3, Unit, Vector3};

/// How an origin/axis joint moves: revolute and continuous joints rotate about the axis,
/// prismatic joints slide along it (the joint value in rad or mm).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    Revolute,
    Prismatic,
}

/// One joint of an origin/axis tree: parent and child link (indices into [`Tree::links`]), the
/// fixed transform from the parent link's frame to the joint frame (`origin`, mm), the unit axis
/// in the joint frame, its motion (None: a fixed joint) and, when movable, its column of q.
#[derive(Clone, Debug)]
pub struct TreeJoint {
    pub name: String,
    pub parent: usize,
    pub child: usize,
    pub origin: Matrix4<f64>,
    pub axis: Vector3<f64>,
    pub motion: Option<Motion>,
    pub column: Option<usize>,
}

impl TreeJoint {
    /// The joint's own motion at value `q` (identity for a fixed joint).
    fn motion_at(&self, q: f64) -> Matrix4<f64> {
        match self.motion {
            None => Matrix4::identity(),
            Some(Motion::Revolute) => Rotation3::from_axis_angle(&Unit::new_unchecked(self.axis), q).to_homogeneous(),
            Some(Motion::Prismatic) => Translation3::from(self.axis * q).to_homogeneous(),
        }
    }

    fn value(&self, q: &[f64]) -> f64 {
        self.column.map_or(0.0, |c| q[c])
    }
}

/// A kinematic tree whose root (link 0, the palm) sits at `base` in the world; joints are listed
/// parent before child, so one pass poses every link.
#[derive(Clone, Debug)]
pub struct Tree {
    pub base: Matrix4<f64>,
    pub links: Vec<String>,
    pub joints: Vec<TreeJoint>,
}

/// One finger of a tree: its tip link and the joints (indices into [`Tree::joints`]) on the path
/// from the root to it.
#[derive(Clone, Debug)]
pub struct Chain {
    pub tip: usize,
    pub path: Vec<usize>,
}

/// A finger chain posed at joint values: `points[k]` is the origin of its k-th movable joint's
/// frame after the joint's motion (the child link's origin when the two coincide), the last
/// point the tip link's origin. Link l (1-based) is the segment from `points[l-1]` to `ends[l-1]`,
/// the next movable joint's origin before its motion (so a link is rigid; for a revolute next
/// joint, `ends[l-1] == points[l]`) or the tip; it moves with the chain's movable joints
/// 0..l. `axes[k]` is joint k's axis in the world frame, `columns[k]` its column of q.
#[derive(Clone, Debug)]
pub struct PosedChain {
    pub points: Vec<Vector3<f64>>,
    pub ends: Vec<Vector3<f64>>,
    pub axes: Vec<Vector3<f64>>,
    pub motions: Vec<Motion>,
    pub columns: Vec<usize>,
}

fn rotation(t: &Matrix4<f64>) -> nalgebra::Matrix3<f64> {
    t.fixed_view::<3, 3>(0, 0).into_owned()
}

impl Tree {
    /// World frame of every link at joint values `q` (one per movable joint, by column).
    pub fn frames(&self, q: &[f64]) -> Vec<Matrix4<f64>> {
        let mut out = vec![Matrix4::identity(); self.links.len()];
        out[0] = self.base;
        for j in &self.joints {
            out[j.child] = out[j.parent] * j.origin * j.motion_at(j.value(q));
        }
        out
    }

    /// Extend `chain` past its tip link by a fixed joint to the point `p` of the tip link's
    /// frame (mm): the end of a distal link that has no frame after it. The new link and joint
    /// are named `NAME:tip`.
    pub fn add_tip_point(&mut self, chain: &mut Chain, name: &str, p: Vector3<f64>) {
        self.links.push(format!("{}:tip", name));
        let origin = Translation3::from(p).to_homogeneous();
        let joint =
            TreeJoint { name: format!("{}:tip", name), parent: chain.tip, child: self.links.len() - 1, origin, axis: Vector3::x(), motion: None, column: None };
        self.joints.push(joint);
        chain.path.push(self.joints.len() - 1);
    }

    /// `chain` posed at joint values `q` (by column).
    pub fn pose(&self, chain: &Chain, q: &[f64]) -> PosedChain {
        self.pose_by(chain, |c| q[c])
    }

    /// `chain` posed with the value of the joint of column c given by `value(c)`, asked only
    /// for the chain's own joints.
    pub fn pose_by(&self, chain: &Chain, value: impl Fn(usize) -> f64) -> PosedChain {
        let n = chain.path.len();
        let mut p = PosedChain {
            points: Vec::with_capacity(n + 1),
            ends: Vec::with_capacity(n),
            axes: Vec::with_capacity(n),
            motions: Vec::with_capacity(n),
            columns: Vec::with_capacity(n),
        };
        // the frame as rotation and origin: half the work of 4x4 products
        let mut r = rotation(&self.base);
        let mut o = origin(&self.base);
        for &k in &chain.path {
            let j = &self.joints[k];
            // an origin without translation or rotation (common: DH rows, joints at their
            // link's origin) changes nothing; skipping its products changes no bit
            let (shift, turn) = (j.origin.fixed_view::<3, 1>(0, 3), j.origin.fixed_view::<3, 3>(0, 0));
            if shift != Vector3::zeros() {
                o += r * shift;
            }
            if turn != nalgebra::Matrix3::identity() {
                r *= turn;
            }
            if let (Some(m), Some(c)) = (j.motion, j.column) {
                if !p.points.is_empty() {
                    p.ends.push(o);
                }
                let axis = r * j.axis;
                match m {
                    Motion::Revolute if j.axis == Vector3::z() => rotate_about_z(&mut r, value(c)),
                    Motion::Revolute => r *= Rotation3::from_axis_angle(&Unit::new_unchecked(j.axis), value(c)).matrix(),
                    Motion::Prismatic => o += axis * value(c),
                }
                p.points.push(o);
                p.axes.push(axis);
                p.motions.push(m);
                p.columns.push(c);
            }
        }
        p.points.push(o);
        p.ends.push(o);
        p
    }
}

/// `r ← r · Rz(q)`: the product with the rotation about z written out. Its entries are those of
/// the full product with `Rotation3::from_axis_angle(z, q)` bit for bit (that matrix is exactly
/// [[c, −s, 0], [s, c, 0], [0, 0, 1]], and the terms dropped here add zeros).
#[inline]
fn rotate_about_z(r: &mut nalgebra::Matrix3<f64>, q: f64) {
    let (s, c) = q.sin_cos();
    for i in 0..3 {
        let (a, b) = (r[(i, 0)], r[(i, 1)]);
        r[(i, 0)] = a * c + b * s;
        r[(i, 1)] = a * -s + b * c;
    }
}

impl PosedChain {
    /// The link segments (start, end), link 1 first.
    pub fn segments(&self) -> impl Iterator<Item = (&Vector3<f64>, &Vector3<f64>)> {
        self.points.iter().zip(&self.ends)
    }
}

/// The point at fraction `alpha` of link `link` (1-based) of finger `finger` (1-based) of posed
/// chains (as [`super::link_point`] for DH fingers).
pub fn chain_point(chains: &[PosedChain], finger: i64, link: i64, alpha: f64, i: usize) -> Result<Vector3<f64>, FieldError> {
    let c = chain_of(chains, finger, link, i)?;
    let l = link as usize - 1;
    Ok(c.points[l] + alpha * (c.ends[l] - c.points[l]))
}

fn chain_of(chains: &[PosedChain], finger: i64, link: i64, i: usize) -> Result<&PosedChain, FieldError> {
    if finger < 1 || finger as usize > chains.len() {
        return Err(FieldError::new("finger", format!("names finger {}, the hand has fingers 1..{}", finger, chains.len())).at(Item::Contact(i + 1)));
    }
    let c = &chains[finger as usize - 1];
    if link < 1 || link as usize > c.axes.len() {
        return Err(FieldError::new("link", format!("names link {} of finger {}, which has links 1..{}", link, finger, c.axes.len())).at(Item::Contact(i + 1)));
    }
    Ok(c)
}

/// Translational Jacobian (3nc x nq) of contacts on posed chains: one column per movable joint
/// of the hand (mimic joints included), no wrist. A contact at `p` on link l of a finger gets,
/// for each movable joint k < l of the finger's chain, `a_k × (p - o_k)` (revolute) or `a_k`
/// (prismatic) in column `columns[k]`; a palm contact (link 0) has a zero row block. With
/// `wrist`, column 0 is SPEC §2's virtual wrist, `z × p` for every contact, and the joints'
/// columns follow it.
pub fn chain_jacobian(chains: &[PosedChain], nq: usize, wrist: bool, points: &[Vector3<f64>], finger: &[i64], link: &[i64]) -> Result<Array2, FieldError> {
    let nc = points.len();
    if finger.len() != nc || link.len() != nc {
        return Err(FieldError::new("finger", "finger and link labels need one entry per contact"));
    }
    let mut jac = Array2::new(vec![0.0; 3 * nc * nq], 3 * nc, nq);
    let shift = wrist as usize;
    for (i, p) in points.iter().enumerate() {
        let mut put = |col: usize, v: Vector3<f64>| {
            for r in 0..3 {
                jac.data[(3 * i + r) * nq + col] = v[r];
            }
        };
        if wrist {
            put(0, Vector3::new(0.0, 0.0, 1.0).cross(p));
        }
        if link[i] == 0 {
            continue;
        }
        let c = chain_of(chains, finger[i], link[i], i)?;
        for k in 0..link[i] as usize {
            let v = match c.motions[k] {
                Motion::Revolute => c.axes[k].cross(&(p - c.points[k])),
                Motion::Prismatic => c.axes[k],
            };
            put(c.columns[k] + shift, v);
        }
    }
    Ok(jac)
}

#[cfg(test)]
#[path = "tree_tests.rs"]
mod tests;
