//! Grasp execution (SPEC §8): close the hand's motors on an object until its links touch, then
//! add palm contacts, normals, the Jacobian (SPEC §2 rule) and the synergy matrix of the final
//! pose.
//!
//! The closing procedure is the reference's: per round, each active motor tries one step; a
//! try that makes a link of one of its fingers enter the inflated object halves the step and is
//! rejected, unless the step is already at or below the stop step, in which case the move is
//! accepted, the motor stops and every touching link gets a contact. Reference quirk (default):
//! the fingers of a motor after its first (Vizzy: the ring finger, driven with the middle) are
//! tested at the hand's previous pose; [`Closing::quirk_previous_pose`] = false tests them at
//! the tried pose.

use crate::control::Control;
use crate::error::{FieldError, Item};
use crate::grasp::{Array2, GraspParts};
use crate::hand::{Fingers, Hand, Posed};
use crate::objects::Object;
use nalgebra::Vector3;

/// A step-size cut for one motor above a motor angle (Vizzy's thumb: above 1.5 rad the step is
/// at most 0.0873 rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlowDown {
    pub motor: usize,
    pub above: f64,
    pub step: f64,
}

/// Parameters of the closing procedure; the defaults are the reference's, less the Vizzy
/// thumb's slow-down, which belongs to that hand (its hand file, [`SlowDown`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Closing {
    /// starting motor angles (None: all zero)
    pub start: Option<Vec<f64>>,
    pub step: f64,
    pub stop_step: f64,
    pub max_motor: f64,
    /// step after a try beyond `max_motor`
    pub restart_step: f64,
    pub max_rounds: usize,
    pub slow_down: Vec<SlowDown>,
    /// test a motor's fingers after its first at the previous pose (reference quirk)
    pub quirk_previous_pose: bool,
    /// add palm contacts (segment from the hand's palm origin to each finger base)
    pub palm: bool,
}

// 3.14 is the reference's motor limit, not an approximation of π
#[allow(clippy::approx_constant)]
impl Default for Closing {
    fn default() -> Self {
        Closing {
            start: None,
            step: 90.0 * 0.0087,
            stop_step: 0.00875,
            max_motor: 3.14,
            restart_step: 0.0175,
            max_rounds: 1000,
            slow_down: Vec::new(),
            quirk_previous_pose: true,
            palm: true,
        }
    }
}

impl Closing {
    /// Steps finite and > 0, a finite motor limit and start, at least one round, slow-downs of
    /// existing motors with finite values and steps > 0 (`n_motors`: the hand's).
    pub fn validate(&self, n_motors: usize) -> Result<(), FieldError> {
        for (k, v) in [("step", self.step), ("stop_step", self.stop_step), ("restart_step", self.restart_step)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(FieldError::new(k, format!("{} (steps must be finite and > 0)", v)));
            }
        }
        if !self.max_motor.is_finite() {
            return Err(FieldError::new("max_motor", format!("{} is not finite", self.max_motor)));
        }
        if self.max_rounds == 0 {
            return Err(FieldError::new("max_rounds", "must be at least 1"));
        }
        if let Some(start) = &self.start {
            if start.len() != n_motors {
                return Err(FieldError::new("start", format!("{} values for a hand of {} motors", start.len(), n_motors)));
            }
            if let Some(i) = start.iter().position(|v| !v.is_finite()) {
                return Err(FieldError::new("start", format!("{} is not finite", start[i])).at(Item::Entry(i + 1)));
            }
        }
        for (i, sd) in self.slow_down.iter().enumerate() {
            if sd.motor >= n_motors {
                return Err(FieldError::new("slow_down", format!("motor {} does not exist, the hand has motors 1..{}", sd.motor + 1, n_motors)).at(Item::Entry(i + 1)));
            }
            if !(sd.above.is_finite() && sd.step > 0.0 && sd.step.is_finite()) {
                return Err(FieldError::new("slow_down", "above must be finite and step finite and > 0").at(Item::Entry(i + 1)));
            }
        }
        Ok(())
    }
}

/// Where a contact is: finger (1-based), link (1-based; 0 = palm) and fraction of the link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Label {
    pub finger: i64,
    pub link: i64,
    pub alpha: f64,
}

/// The result of closing the hand on an object.
#[derive(Clone, Debug)]
pub struct Execution {
    pub motors: Vec<f64>,
    pub rounds: usize,
    pub labels: Vec<Label>,
    pub points: Vec<Vector3<f64>>,
    pub normals: Vec<Vector3<f64>>,
}

/// Links of finger `f` (0-based) at motors `m` that enter the object: (link, α).
fn touching(hand: &Hand, object: &Object, f: usize, m: &[f64], out: &mut Vec<Label>) {
    for (l, (a, b)) in hand.finger_segments(f, m).iter().enumerate() {
        if let Some(alpha) = object.entry(a, b) {
            out.push(Label { finger: f as i64 + 1, link: l as i64 + 1, alpha });
        }
    }
}

/// Close `hand` on `object` (SPEC §8); None when `control` is cancelled (checked every round).
pub fn execute(hand: &Hand, object: &Object, c: &Closing, control: &Control) -> Option<Execution> {
    let nm = hand.n_motors;
    let mut m = c.start.clone().unwrap_or_else(|| vec![0.0; nm]);
    m.resize(nm, 0.0);
    let mut step = vec![c.step; nm];
    let mut active = vec![true; nm];
    let fingers: Vec<Vec<usize>> = (0..nm).map(|i| hand.fingers_of(i)).collect();
    // what each finger's links are tested against: the object, grown by the link radius
    let bodies: Vec<Object> = (0..hand.n_fingers()).map(|f| if hand.link_radius(f) > 0.0 { object.grown(hand.link_radius(f)) } else { *object }).collect();
    for (i, f) in fingers.iter().enumerate() {
        if f.is_empty() {
            active[i] = false;
        }
    }
    let mut labels = Vec::new();
    let mut touch = Vec::new();
    let mut rounds = 0;
    let mut tried = m.clone();
    while rounds < c.max_rounds && active.iter().any(|&a| a) {
        if control.cancelled() {
            return None;
        }
        rounds += 1;
        for i in 0..nm {
            if !active[i] {
                continue;
            }
            let t = m[i] + step[i];
            tried.copy_from_slice(&m);
            tried[i] = t;
            // a URDF joint limit: the step halves until it is below the stop step
            if t <= c.max_motor && !hand.within_limits(&tried) {
                if step[i] < c.stop_step {
                    active[i] = false;
                } else {
                    step[i] /= 2.0;
                }
                continue;
            }
            if t > c.max_motor {
                if step[i] < c.stop_step {
                    active[i] = false;
                } else {
                    step[i] = c.restart_step;
                }
                continue;
            }
            for s in &c.slow_down {
                if s.motor == i && t > s.above && step[i] > s.step {
                    step[i] = s.step;
                }
            }
            touch.clear();
            for (k, &f) in fingers[i].iter().enumerate() {
                let pose = if k > 0 && c.quirk_previous_pose { &m } else { &tried };
                touching(hand, &bodies[f], f, pose, &mut touch);
            }
            if touch.is_empty() {
                m[i] = t;
            } else if step[i] > c.stop_step {
                step[i] /= 2.0;
            } else {
                m[i] = t;
                active[i] = false;
                labels.extend_from_slice(&touch);
            }
        }
    }
    if c.palm {
        for f in 0..hand.n_fingers() {
            let b = hand.base_origin(f);
            if let Some(a) = object.entry(&hand.palm_origin, &b) {
                labels.push(Label { finger: f as i64 + 1, link: 0, alpha: a });
            }
        }
    }
    let fs = hand.posed(&m);
    let points: Vec<Vector3<f64>> =
        labels.iter().enumerate().map(|(i, l)| label_point(hand, &fs, l, i).expect("a label of this hand")).collect();
    let normals = points.iter().map(|p| object.normal(p)).collect();
    Some(Execution { motors: m, rounds, labels, points, normals })
}

/// The world point of a contact label with the fingers posed as `fs`: on link l of a finger,
/// fraction α of the segment between joint origins l-1 and l; on the palm (link 0), fraction α
/// of the segment from the palm origin to the finger's base.
pub fn label_point(hand: &Hand, fs: &Posed, l: &Label, i: usize) -> Result<Vector3<f64>, FieldError> {
    if l.link == 0 {
        if l.finger < 1 || l.finger as usize > hand.n_fingers() {
            return Err(FieldError::new(
                "contacts",
                format!("contact {} names finger {}, the hand has fingers 1..{}", i + 1, l.finger, hand.n_fingers()),
            ));
        }
        Ok(hand.palm_origin + l.alpha * (hand.base_origin(l.finger as usize - 1) - hand.palm_origin))
    } else {
        fs.link_point(l.finger, l.link, l.alpha, i)
    }
}

/// A URDF hand's contact given as `p` (mm) in link `name`'s frame, at motor angles `m`:
/// (finger, link, α, world point). The finger is the first whose chain holds the link, the
/// link the number of the chain's movable joints up to it (0: the palm, or a link before the
/// first movable joint), α the point's projection on that link's segment, clamped to [0, 1].
pub fn link_contact(hand: &Hand, m: &[f64], name: &str, p: &Vector3<f64>) -> Result<(i64, i64, f64, Vector3<f64>), FieldError> {
    let Fingers::Tree(t) = &hand.fingers else {
        return Err(FieldError::new("contacts", "a contact by link name needs a URDF hand"));
    };
    let Some(li) = t.tree.links.iter().position(|l| l == name) else {
        return Err(FieldError::new("contacts", format!("link '{}': no such link below the palm", name)));
    };
    if !p.iter().all(|v| v.is_finite()) {
        return Err(FieldError::new("contacts", format!("link '{}': a non-finite point", name)));
    }
    let q = t.angles(m);
    let frame = t.tree.frames(&q)[li];
    let world = frame.fixed_view::<3, 3>(0, 0) * p + crate::kinematics::origin(&frame);
    if li == 0 {
        return Ok((1, 0, 0.0, world));
    }
    for (f, chain) in t.chains.iter().enumerate() {
        let mut link = 0;
        for &k in &chain.path {
            let j = &t.tree.joints[k];
            link += j.column.is_some() as usize;
            if j.child == li {
                let alpha = match link {
                    0 => 0.0,
                    l => {
                        let c = t.tree.pose(chain, &q);
                        let (a, b) = (c.points[l - 1], c.ends[l - 1]);
                        let d = b - a;
                        if d.norm_squared() > 0.0 { ((world - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 }
                    }
                };
                return Ok((f as i64 + 1, link as i64, alpha, world));
            }
        }
    }
    Err(FieldError::new("contacts", format!("link '{}' is on no finger (no tip below it)", name)))
}

/// A grasp given by its contacts (SPEC §11): the hand posed at motor (synergy) angles `motors`,
/// hard-finger contacts at the labels, the object centre given or the mean of the contacts, the
/// normals given or pointing from each contact to the centre. A URDF hand's contact may instead
/// be a point in a link's frame (`link_points`: contact index, link name, point in mm); its
/// label is then found ([`link_contact`]) and its placeholder in `labels` ignored.
pub struct ContactGrasp {
    pub motors: Vec<f64>,
    pub labels: Vec<Label>,
    pub center: Option<Vector3<f64>>,
    pub normals: Option<Vec<Vector3<f64>>>,
    pub link_points: Vec<(usize, String, Vector3<f64>)>,
}

/// A contact grasp's parts for `pgr evaluate`, its contact points and its labels.
pub type ContactParts = (GraspParts, Vec<Vector3<f64>>, Vec<Label>);

/// The grasp of [`ContactGrasp`] in the form `pgr evaluate` takes, its contact points and labels.
pub fn contact_grasp_parts(hand: &Hand, g: &ContactGrasp, mu: f64, fmin: f64, fmax: f64) -> Result<ContactParts, FieldError> {
    if g.labels.is_empty() {
        return Err(FieldError::new("contacts", "no contacts"));
    }
    if g.motors.len() != hand.n_motors {
        return Err(FieldError::new("motors", format!("{} motor angles for a hand of {} motors", g.motors.len(), hand.n_motors)));
    }
    // a point of the link segment, its ends included (SPEC §11 puts contacts at α = 0)
    if let Some(i) = g.labels.iter().position(|l| !(l.alpha >= 0.0 && l.alpha <= 1.0)) {
        return Err(FieldError::new("contacts", format!("alpha {} is outside [0, 1]", g.labels[i].alpha)).at(Item::Contact(i + 1)));
    }
    if let Some(i) = g.motors.iter().position(|m| !m.is_finite()) {
        return Err(FieldError::new("motors", format!("{} is not finite", g.motors[i])).at(Item::Entry(i + 1)));
    }
    let fs = hand.posed(&g.motors);
    let mut labels = g.labels.clone();
    let mut given = vec![None; labels.len()];
    for (i, name, p) in &g.link_points {
        let Some(slot) = given.get_mut(*i) else {
            return Err(FieldError::new("contacts", format!("link point of contact {} of {}", i + 1, labels.len())));
        };
        let (finger, link, alpha, point) = link_contact(hand, &g.motors, name, p).map_err(|e| e.at(Item::Contact(i + 1)))?;
        labels[*i] = Label { finger, link, alpha };
        *slot = Some(point);
    }
    let points = labels.iter().zip(&given).enumerate().map(|(i, (l, p))| p.map_or_else(|| label_point(hand, &fs, l, i), Ok)).collect::<Result<Vec<_>, _>>()?;
    let center = g.center.unwrap_or_else(|| points.iter().sum::<Vector3<f64>>() / points.len() as f64);
    let normals = match &g.normals {
        Some(n) if n.len() != points.len() => {
            return Err(FieldError::new("normals", format!("{} normals for {} contacts", n.len(), points.len())));
        }
        Some(n) => n.clone(),
        None => {
            let mut out = Vec::with_capacity(points.len());
            for (i, p) in points.iter().enumerate() {
                let d = center - p;
                if !(d.norm() > 1e-9) {
                    return Err(FieldError::new("center", format!("contact {} lies at the object centre: no normal towards it", i + 1)));
                }
                out.push(d.normalize());
            }
            out
        }
    };
    let finger: Vec<i64> = labels.iter().map(|l| l.finger).collect();
    let link: Vec<i64> = labels.iter().map(|l| l.link).collect();
    let jacobian = hand.jacobian(&fs, &points, &finger, &link)?;
    let flat = |v: &[Vector3<f64>]| Array2::new(v.iter().flat_map(|p| [p.x, p.y, p.z]).collect(), v.len(), 3);
    let parts = GraspParts {
        points: flat(&points),
        normals: flat(&normals),
        center: center.iter().copied().collect(),
        jacobian,
        synergy: hand.synergy(&g.motors),
        mu,
        fmin,
        fmax,
        ..Default::default()
    };
    Ok((parts, points, labels))
}

/// The grasp of an execution in the form `pgr evaluate` takes (Kq, Kz identity, Kc ones).
pub fn grasp_parts(hand: &Hand, object: &Object, e: &Execution, mu: f64, fmin: f64, fmax: f64) -> Result<GraspParts, FieldError> {
    let nc = e.points.len();
    if nc == 0 {
        return Err(FieldError::new("points", "the hand closed without touching the object"));
    }
    let fs = hand.posed(&e.motors);
    let finger: Vec<i64> = e.labels.iter().map(|l| l.finger).collect();
    let link: Vec<i64> = e.labels.iter().map(|l| l.link).collect();
    let jacobian = hand.jacobian(&fs, &e.points, &finger, &link)?;
    let flat = |v: &[Vector3<f64>]| Array2::new(v.iter().flat_map(|p| [p.x, p.y, p.z]).collect(), v.len(), 3);
    Ok(GraspParts {
        points: flat(&e.points),
        normals: flat(&e.normals),
        center: object.center.iter().copied().collect(),
        jacobian,
        synergy: hand.synergy(&e.motors),
        mu,
        fmin,
        fmax,
        ..Default::default()
    })
}
