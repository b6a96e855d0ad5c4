//! What surface closing needs to know of a hand, the same for DH and tree hands: each finger's
//! links at a pose (segment, radius, the joint at its start), how fast a motor can move a link
//! (a bound, for conservative advancement), the joints' limits as motor intervals, the start
//! posture brought into the limits and each motor's closing direction.

use crate::error::{FieldError, Item};
use crate::geometry::{Near, Part};
use crate::hand::{Coupling, Fingers, Hand};
use crate::kinematics::Motion;
use crate::objects::Object;
use nalgebra::Vector3;

/// The joints of a hand without the wrist, in the hand's joint order: coupling, limits, name.
pub struct Joints<'a> {
    pub coupling: Vec<&'a Coupling>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub names: Vec<String>,
}

impl<'a> Joints<'a> {
    pub fn of(hand: &'a Hand) -> Joints<'a> {
        match &hand.fingers {
            Fingers::Tree(t) => Joints { coupling: t.coupling.iter().collect(), lower: t.lower.clone(), upper: t.upper.clone(), names: t.names.clone() },
            Fingers::Dh(fs) => {
                let mut j = Joints { coupling: Vec::new(), lower: Vec::new(), upper: Vec::new(), names: Vec::new() };
                for (f, fg) in fs.iter().enumerate() {
                    for (k, c) in fg.coupling.iter().enumerate() {
                        j.coupling.push(c);
                        j.lower.push(f64::NEG_INFINITY);
                        j.upper.push(f64::INFINITY);
                        j.names.push(format!("finger {} joint {}", f + 1, k + 1));
                    }
                }
                j
            }
        }
    }

    /// A bound on |∂q_j/∂m_i| while motor i stays within `window` (a table's segments that
    /// meet the window).
    pub fn rate(&self, j: usize, i: usize, window: (f64, f64)) -> f64 {
        match self.coupling[j] {
            Coupling::Piecewise { motor, segments } if *motor == i => {
                segments.iter().filter(|s| s.xmin <= window.1 && s.xmax >= window.0).map(|s| s.slope.abs()).fold(0.0, f64::max)
            }
            Coupling::Piecewise { .. } => 0.0,
            Coupling::Linear { slopes, .. } => slopes.get(i).map_or(0.0, |s| s.abs()),
        }
    }

    fn within(&self, j: usize, m: &[f64]) -> bool {
        let q = self.coupling[j].angle(m);
        q >= self.lower[j] - 1e-9 && q <= self.upper[j] + 1e-9
    }

    /// How far motor `i` may move from `m` in direction `dir` before a joint it drives leaves
    /// its limits; `max_motor` where no limit bounds it.
    pub fn travel(&self, i: usize, m: &[f64], dir: f64, max_motor: f64) -> f64 {
        let room = self.room(i, m, dir, f64::INFINITY);
        if room.is_finite() {
            room
        } else {
            max_motor
        }
    }

    /// How far motor `i` may move from `m` in direction `dir` (±1) before a joint it drives
    /// leaves its limits (at most `cap`): exact for linear couplings, by bisection for tables.
    pub fn room(&self, i: usize, m: &[f64], dir: f64, cap: f64) -> f64 {
        let mut room = cap;
        let mut t = m.to_vec();
        for j in 0..self.coupling.len() {
            if !self.coupling[j].drives(i) {
                continue;
            }
            match self.coupling[j] {
                Coupling::Linear { slopes, .. } => {
                    let (v, q) = (slopes[i] * dir, self.coupling[j].angle(m));
                    let r = if v > 0.0 { (self.upper[j] - q) / v } else { (q - self.lower[j]) / -v };
                    room = room.min(r.max(0.0));
                }
                Coupling::Piecewise { .. } => {
                    // a table has no limit of its own: probe a finite move
                    let room_now = if room.is_finite() { room } else { 1e3 };
                    t[i] = m[i] + dir * room_now;
                    if self.within(j, &t) {
                        continue;
                    }
                    let (mut lo, mut hi) = (0.0, room_now);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        t[i] = m[i] + dir * mid;
                        if self.within(j, &t) {
                            lo = mid
                        } else {
                            hi = mid
                        }
                    }
                    room = lo;
                }
            }
        }
        room
    }
}

/// The links of a finger at a pose: per link its axis segment, its geometry (collision parts,
/// or the capsule of `radius` about the segment when it has none), the radius about the
/// segment that holds it, and the joint at its start (the joint at the start of link k moves
/// links k, k+1, …) with its motion.
#[derive(Clone, Debug)]
pub struct FingerPose {
    /// link l (0-based) is `start[l] → end[l]`; the joint at the start of link l is `joint[l]`
    pub start: Vec<Vector3<f64>>,
    pub end: Vec<Vector3<f64>>,
    pub joint: Vec<usize>,
    pub motion: Vec<Motion>,
    /// per link: the capsule's radius (no parts), else the radius about the segment that holds
    /// its parts
    pub radius: Vec<f64>,
    pub parts: Vec<Vec<Part>>,
}

/// Finger `f` (0-based) of `hand` at motor angles `m`.
pub fn finger_pose(hand: &Hand, f: usize, m: &[f64]) -> FingerPose {
    match &hand.fingers {
        Fingers::Dh(fs) => {
            let o = hand.finger_at(f, m).origins();
            let first: usize = fs[..f].iter().map(|g| g.dh.len()).sum();
            let n = o.len() - 1;
            FingerPose {
                start: o[..n].to_vec(),
                end: o[1..].to_vec(),
                joint: (first..first + n).collect(),
                motion: vec![Motion::Revolute; n],
                radius: vec![0.0; n],
                parts: vec![Vec::new(); n],
            }
        }
        Fingers::Tree(t) => {
            let c = t.tree.pose_by(&t.chains[f], |k| t.coupling[k].angle(m));
            let n = c.axes.len();
            let mut pose = FingerPose {
                start: c.points[..n].to_vec(),
                end: c.ends.clone(),
                joint: c.columns.clone(),
                motion: c.motions.clone(),
                radius: vec![t.radius[f]; n],
                parts: vec![Vec::new(); n],
            };
            let links = t.parts.get(f).filter(|p| p.iter().any(|l| !l.is_empty()));
            if let Some(links) = links {
                let frames = t.tree.frames(&t.angles(m));
                for (l, defs) in links.iter().enumerate().take(n) {
                    for (link, origin, shape) in defs {
                        let w = frames[*link] * origin;
                        let part = Part { shape: shape.clone(), rot: w.fixed_view::<3, 3>(0, 0).into_owned(), center: crate::kinematics::origin(&w) };
                        pose.parts[l].push(part);
                    }
                    if !pose.parts[l].is_empty() {
                        let (a, b) = (pose.start[l], pose.end[l]);
                        pose.radius[l] = pose.parts[l].iter().map(|p| distance_to_segment(&p.center, &a, &b) + p.shape.bounding_radius()).fold(0.0, f64::max);
                    }
                }
            }
            pose
        }
    }
}

/// Distance from `p` to the segment `a → b`.
fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = b - a;
    let t = if d.norm_squared() > 0.0 { ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + t * d)).norm()
}

impl FingerPose {
    pub fn n_links(&self) -> usize {
        self.start.len()
    }

    /// Distance from link `l` to the object: its parts', else its capsule's (a lower bound,
    /// exact within `exact` of the surface: [`Object::clearance`]).
    pub fn distance(&self, object: &Object, l: usize, exact: f64) -> f64 {
        if self.parts[l].is_empty() {
            return object.clearance(&self.start[l], &self.end[l], self.radius[l] + exact) - self.radius[l];
        }
        self.parts[l].iter().map(|p| object.part_distance(p)).fold(f64::INFINITY, f64::min)
    }

    /// The contact of link `l` with the object within `prediction`: the closest of its parts',
    /// else its capsule's (distances from the link's surface).
    pub fn near(&self, object: &Object, l: usize, prediction: f64) -> Option<Near> {
        if self.parts[l].is_empty() {
            let r = self.radius[l];
            return object.near(&self.start[l], &self.end[l], prediction + r).map(|n| Near { dist: n.dist - r, ..n });
        }
        self.parts[l].iter().filter_map(|p| object.part_near(p, prediction)).min_by(|x, y| x.dist.total_cmp(&y.dist))
    }

    /// A bound on how fast any point of link `l`'s capsule moves per unit of motor `i`, valid
    /// while motor i moves from `at` by at most `span` either way (0: the link does not move
    /// with motor i). A revolute joint
    /// k moves a point at most `rate · R_k`, R_k the chain's length from joint k to the link's
    /// end plus the radius (prismatic gaps grown by what the move can add); a prismatic joint
    /// at most `rate`.
    pub fn speed(&self, joints: &Joints, l: usize, i: usize, at: f64, span: f64) -> f64 {
        let window = (at - span, at + span);
        let mut v = 0.0;
        for k in 0..=l {
            let rate = joints.rate(self.joint[k], i, window);
            if rate == 0.0 {
                continue;
            }
            v += match self.motion[k] {
                Motion::Prismatic => rate,
                Motion::Revolute => {
                    let mut reach = self.radius[l];
                    for j in k..=l {
                        reach += (self.end[j] - self.start[j]).norm();
                        if j > k {
                            reach += (self.start[j] - self.end[j - 1]).norm();
                            if self.motion[j] == Motion::Prismatic {
                                reach += joints.rate(self.joint[j], i, window) * span;
                            }
                        }
                    }
                    rate * reach
                }
            };
        }
        v
    }
}

/// The start posture of closing (the given start, or zero) with each motor brought into the
/// interval its singly driven joints allow, and each motor's closing direction (given ±1, or the
/// side of the start with more room before the joint limits; +1 on a tie). A joint still
/// outside its limits (a fixed value, or one moved by several motors) is refused by name.
pub fn start_and_direction(hand: &Hand, start: Option<&[f64]>, given: &[f64], max_motor: f64) -> Result<(Vec<f64>, Vec<f64>), FieldError> {
    let joints = Joints::of(hand);
    let nm = hand.n_motors;
    let mut m: Vec<f64> = start.map_or_else(|| vec![0.0; nm], |s| s.to_vec());
    for i in 0..nm {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for j in 0..joints.coupling.len() {
            let Coupling::Linear { slopes, .. } = joints.coupling[j] else {
                continue;
            };
            if slopes[i] == 0.0 || slopes.iter().enumerate().any(|(k, s)| k != i && *s != 0.0) {
                continue;
            }
            let q0 = joints.coupling[j].angle(&m) - slopes[i] * m[i];
            let (a, b) = ((joints.lower[j] - q0) / slopes[i], (joints.upper[j] - q0) / slopes[i]);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
            if lo > hi + 1e-12 {
                return Err(FieldError::new(
                    "start",
                    format!("joint '{}': the limits of the joints motor {} drives leave it no value", joints.names[j], i + 1),
                )
                .at(Item::Named("joint", joints.names[j].clone())));
            }
        }
        m[i] = m[i].clamp(lo, hi.max(lo));
    }
    for j in 0..joints.coupling.len() {
        if !joints.within(j, &m) {
            let q = joints.coupling[j].angle(&m);
            return Err(FieldError::new(
                "start",
                format!(
                    "joint '{}' is at {} at the start posture, outside its limits [{}, {}]; give 'closing.start' (or 'fixed') within them",
                    joints.names[j], q, joints.lower[j], joints.upper[j]
                ),
            )
            .at(Item::Named("joint", joints.names[j].clone())));
        }
    }
    let mut dir = Vec::with_capacity(nm);
    for i in 0..nm {
        let g = given.get(i).copied().unwrap_or(0.0);
        dir.push(if g != 0.0 {
            g.signum()
        } else {
            let (up, down) = (joints.travel(i, &m, 1.0, max_motor), joints.travel(i, &m, -1.0, max_motor));
            if up >= down {
                1.0
            } else {
                -1.0
            }
        });
    }
    Ok((m, dir))
}
