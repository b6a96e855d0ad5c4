//! Surface closing: the hand closes on the object as a simulator's contact detection would.
//!
//! * Links are capsules (their axis segment and the finger's link radius) against the exact
//!   object (no inflation), through [`crate::geometry`].
//! * Each motor advances from the start posture (brought into the joint limits) in its closing
//!   direction by conservative advancement: a move never exceeds the distance of any link it
//!   moves divided by a bound on that link's speed, so no link can pass through the object,
//!   whatever its size and the step. When a link comes within `tolerance` the move is bisected
//!   back to the first posture at that distance and the motor stops; a motor also stops at its
//!   joints' limits (or `max_motor` where none bounds it).
//! * Contacts are read off the final posture: every link (and palm segment) within `tolerance`
//!   of the object gives one contact, at the closest point of the object's surface with the
//!   surface's inward normal; contacts closer than `merge_distance` are one (the first kept).
//! * A link or palm segment that penetrates the object at the start posture makes the pose an
//!   overlap (no contacts, named in the status).

use super::links::{finger_pose, start_and_direction, FingerPose, Joints};
use super::{Closing, Execution, Label, Status};
use crate::control::Control;
use crate::geometry::Near;
use crate::hand::{Fingers, Hand};
use crate::objects::Object;
use nalgebra::Vector3;

/// Farther than this (mm), a mesh's bounding box stands in for it (a lower bound of the
/// distance: safe for conservative advancement).
const FAR: f64 = 2.0;

/// The name of link `l` (0-based) of finger `f` (0-based): a tree hand's child link of the
/// joint at its start, else "finger F link L".
pub fn link_name(hand: &Hand, f: usize, l: usize) -> String {
    if let Fingers::Tree(t) = &hand.fingers {
        let chain = &t.chains[f];
        if let Some(&k) = chain.path.iter().filter(|&&k| t.tree.joints[k].column.is_some()).nth(l) {
            return t.tree.links[t.tree.joints[k].child].clone();
        }
    }
    format!("finger {} link {}", f + 1, l + 1)
}

/// The palm segments: from the palm origin to each finger's base.
fn palm_segments(hand: &Hand) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    (0..hand.n_fingers()).map(|f| (hand.palm_origin, hand.base_origin(f))).collect()
}

/// The smallest distance of the links of `pose` that motor `i` moves, and the largest
/// safe move of motor i (`cap` at most).
fn safe_move(object: &Object, joints: &Joints, pose: &FingerPose, i: usize, at: f64, cap: f64, tol: f64) -> (f64, f64) {
    let (mut dmin, mut step) = (f64::INFINITY, cap);
    for l in 0..pose.n_links() {
        let v = pose.speed(joints, l, i, at, cap);
        if v == 0.0 {
            continue;
        }
        let d = pose.distance(object, l, FAR);
        dmin = dmin.min(d);
        step = step.min(((d - 0.5 * tol) / v).max(0.0));
    }
    (dmin, step)
}

/// A motor's last gap: the values of its coupled motors, the cap, and (distance, safe move).
type LastGap = (Vec<f64>, f64, (f64, f64));

/// What one closing works on: the hand, its joints, the object, the tolerance.
struct Closer<'a> {
    hand: &'a Hand,
    joints: Joints<'a>,
    object: &'a Object,
    tol: f64,
}

impl Closer<'_> {
    /// The smallest capsule distance of the links motor `i` moves over `fingers` (the ones it
    /// drives) at `m`, and its largest safe move (`cap` at most).
    fn gap(&self, fingers: &[usize], m: &[f64], i: usize, cap: f64) -> (f64, f64) {
        fingers.iter().fold((f64::INFINITY, cap), |(d, s), &f| {
            let (fd, fs) = safe_move(self.object, &self.joints, &finger_pose(self.hand, f, m), i, m[i], cap, self.tol);
            (d.min(fd), s.min(fs))
        })
    }
}

/// Close `hand` on `object` by surface detection; None when `control` is cancelled.
pub fn execute(hand: &Hand, object: &Object, c: &Closing, control: &Control) -> Option<Execution> {
    let closer = Closer { hand, joints: Joints::of(hand), object, tol: c.tolerance };
    let joints = &closer.joints;
    let nm = hand.n_motors;
    let (mut m, dir) = match start_and_direction(hand, c.start.as_deref(), &c.direction, c.max_motor) {
        Ok(s) => s,
        Err(e) => return Some(Execution::failed(hand, c.start.clone().unwrap_or_else(|| vec![0.0; nm]), Status::Start(e.message))),
    };
    let tol = c.tolerance;
    // a link or palm segment inside the object at the start
    let mut inside = Vec::new();
    for f in 0..hand.n_fingers() {
        let p = finger_pose(hand, f, &m);
        for l in 0..p.n_links() {
            if link_penetrates(object, &p, l, tol) {
                inside.push(link_name(hand, f, l));
            }
        }
    }
    if c.palm && palm_segments(hand).iter().any(|(a, b)| penetrates(object, a, b, 0.0, tol)) {
        inside.push("the palm".to_string());
    }
    if !inside.is_empty() {
        return Some(Execution::failed(hand, m, Status::Overlap(inside)));
    }
    let fingers: Vec<Vec<usize>> = (0..nm).map(|i| hand.fingers_of(i)).collect();
    // the motors that move a finger of motor i (i included): the gap of i changes with them only
    let coupled: Vec<Vec<usize>> = (0..nm).map(|i| (0..nm).filter(|j| fingers[*j].iter().any(|f| fingers[i].contains(f))).collect()).collect();
    let travel: Vec<f64> = (0..nm).map(|i| joints.travel(i, &m, dir[i], c.max_motor)).collect();
    // where each motor's travel ends: its joints' limits, or max_motor from the start
    let end: Vec<f64> = (0..nm).map(|i| m[i] + dir[i] * travel[i]).collect();
    let mut active: Vec<bool> = (0..nm).map(|i| !fingers[i].is_empty() && travel[i] > 0.0).collect();
    // per motor, its last gap: the values of its coupled motors and the cap it was found at
    let mut last: Vec<Option<LastGap>> = vec![None; nm];
    let rounds = super::rounds(c, control, &mut active, |i, active| {
        let mut cap = travel[i] / 8.0;
        for s in c.slow_down.iter().filter(|s| s.motor == i && m[i] * dir[i] > s.above * dir[i]) {
            cap = cap.min(s.step);
        }
        let key: Vec<f64> = coupled[i].iter().map(|&j| m[j]).collect();
        let (d, safe) = match &last[i] {
            Some((k, kc, g)) if *k == key && *kc == cap => *g,
            _ => closer.gap(&fingers[i], &m, i, cap),
        };
        let room = joints.room(i, &m, dir[i], cap.min(safe)).min(((end[i] - m[i]) * dir[i]).max(0.0));
        if d <= tol || room <= 1e-12 * (1.0 + m[i].abs()) {
            active[i] = false;
            return;
        }
        let before = m[i];
        m[i] += dir[i] * room;
        let after = closer.gap(&fingers[i], &m, i, cap);
        if after.0 > tol {
            last[i] = Some((coupled[i].iter().map(|&j| m[j]).collect(), cap, after));
            return;
        }
        // back to the first posture at the tolerance: the root of gap - tol on the move,
        // by regula falsi (Illinois), keeping the bracket [lo: gap > tol, hi: gap <= tol]
        let (mut lo, mut hi, mut glo, mut ghi) = (0.0, room, d - tol, after.0 - tol);
        let (mut side, width, mut at_hi) = (0, 1e-13 * (1.0 + before.abs()), ghi);
        for _ in 0..100 {
            if hi - lo <= width || at_hi > -1e-12 {
                break;
            }
            let x = (lo * ghi - hi * glo) / (ghi - glo);
            let x = if x > lo && x < hi { x } else { 0.5 * (lo + hi) };
            m[i] = before + dir[i] * x;
            let g = closer.gap(&fingers[i], &m, i, cap).0 - tol;
            if g > 0.0 {
                (lo, glo) = (x, g);
                if side == -1 {
                    ghi /= 2.0;
                }
                side = -1;
            } else {
                (hi, ghi, at_hi) = (x, g, g);
                if side == 1 {
                    glo /= 2.0;
                }
                side = 1;
            }
        }
        m[i] = before + dir[i] * hi;
        active[i] = false;
    })?;
    Some(contacts(hand, object, c, m, rounds))
}

/// Whether link `l` of `pose` lies deeper than `tol` in the object (its parts, or its capsule).
fn link_penetrates(object: &Object, pose: &FingerPose, l: usize, tol: f64) -> bool {
    if pose.parts[l].is_empty() {
        return penetrates(object, &pose.start[l], &pose.end[l], pose.radius[l], tol);
    }
    pose.parts[l].iter().any(|p| object.part_near(p, 0.0).is_some_and(|n| n.dist < -tol) || (object.part_distance(p) == 0.0 && object.contains(&p.center)))
}

/// Whether the capsule `a → b` of `radius` lies deeper than `tol` in the object.
fn penetrates(object: &Object, a: &Vector3<f64>, b: &Vector3<f64>, radius: f64, tol: f64) -> bool {
    if object.near(a, b, 0.0).is_some_and(|n| n.dist - radius < -tol) {
        return true;
    }
    object.distance(a, b) <= radius && (object.contains(a) || object.contains(b))
}

/// The contacts of the hand at motor angles `m`: one per link (and palm segment) within the
/// tolerance, merged when closer than `merge_distance`.
fn contacts(hand: &Hand, object: &Object, c: &Closing, m: Vec<f64>, rounds: usize) -> Execution {
    let tol = c.tolerance;
    let mut found: Vec<(Label, Vector3<f64>, Vector3<f64>)> = Vec::new();
    // n: the contact, its distance from the link's surface; (a, b): the link's axis segment
    let mut add = |finger: usize, link: usize, a: &Vector3<f64>, b: &Vector3<f64>, n: Option<Near>| {
        let Some(n) = n else { return };
        if n.dist > tol * (1.0 + 1e-9) + 1e-12 {
            return;
        }
        let d = b - a;
        let alpha = if d.norm_squared() > 0.0 { ((n.on_segment - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
        if found.iter().any(|(_, p, _)| (p - n.on_object).norm() < c.merge_distance) {
            return;
        }
        found.push((Label { finger: finger as i64 + 1, link: link as i64, alpha }, n.on_object, n.normal));
    };
    for f in 0..hand.n_fingers() {
        let p = finger_pose(hand, f, &m);
        for l in 0..p.n_links() {
            add(f, l + 1, &p.start[l], &p.end[l], p.near(object, l, tol + 1e-9));
        }
    }
    if c.palm {
        for (f, (a, b)) in palm_segments(hand).iter().enumerate() {
            add(f, 0, a, b, object.near(a, b, tol + 1e-9));
        }
    }
    let status = if found.is_empty() { Status::NoContact } else { Status::Ok };
    let joints = hand.joint_angles(&m);
    Execution {
        labels: found.iter().map(|x| x.0).collect(),
        points: found.iter().map(|x| x.1).collect(),
        normals: found.iter().map(|x| x.2).collect(),
        motors: m,
        joints,
        rounds,
        status,
    }
}
