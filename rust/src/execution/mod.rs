//! Grasp execution (SPEC §8): close the hand's motors on an object until its links touch, then
//! add palm contacts, normals, the Jacobian (SPEC §2 rule) and the synergy matrix of the final
//! pose.
//!
//! Two detections ([`Detection`]):
//! * `Reference`, the procedure of SPEC §8 (here): per round, each active motor tries one
//!   step; a try that makes a link of one of its fingers enter the inflated object halves the
//!   step and is rejected, unless the step is already at or below the stop step, in which case
//!   the move is accepted, the motor stops and every touching link gets a contact. With
//!   [`Closing::reference_quirks`] the reference's quirks hold: the fingers of a motor after its
//!   first (Vizzy: the ring finger, driven with the middle) are tested at the hand's previous
//!   pose, a cube face parallel to a link stops the face loop, a link whose end lies inside a
//!   sphere touches at its end.
//! * `Surface` ([`surface`]), what a simulator's contact detection does: capsule links against
//!   the exact object, conservative advancement (no tunnelling), the joint limits, one contact
//!   per touching link at the object's surface with its normal.

mod contacts;
pub mod links;
mod reference;
pub mod surface;

pub use contacts::{contact_grasp_parts, label_point, link_contact, ContactGrasp, ContactParts};

use crate::control::Control;
use crate::error::{FieldError, Item};
use crate::grasp::{Array2, GraspParts};
use crate::hand::Hand;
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

/// How links touch the object while the hand closes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detection {
    /// SPEC §8's procedure: segments entering the inflated object, step halving
    Reference,
    /// capsules against the exact surface, conservative advancement ([`surface`])
    Surface,
}

impl Detection {
    pub const ALL: [Detection; 2] = [Detection::Reference, Detection::Surface];

    pub fn name(self) -> &'static str {
        match self {
            Detection::Reference => "reference",
            Detection::Surface => "surface",
        }
    }

    pub fn parse(s: &str) -> Option<Detection> {
        Self::ALL.into_iter().find(|d| d.name() == s)
    }
}

/// Parameters of the closing procedure. The defaults are surface detection without quirks;
/// [`Closing::reference`] is SPEC §8's procedure, less the Vizzy thumb's slow-down, which
/// belongs to that hand (its hand file, [`SlowDown`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Closing {
    pub detection: Detection,
    /// starting motor angles (None: all zero)
    pub start: Option<Vec<f64>>,
    /// reference detection: the first try of each motor (surface detection moves a motor at
    /// most an eighth of its travel per round, and never farther than is safe)
    pub step: f64,
    /// reference detection: a touching try at or below this step is accepted
    pub stop_step: f64,
    /// reference detection: the motors' limit; surface detection: the travel of a motor whose
    /// joints have no limit in its direction (rad or mm)
    pub max_motor: f64,
    /// reference detection: the step after a try beyond `max_motor`
    pub restart_step: f64,
    /// rounds of tries (every active motor one try per round)
    pub max_rounds: usize,
    /// per motor, a smaller step above a motor value (both detections)
    pub slow_down: Vec<SlowDown>,
    /// the reference's quirks (reference detection): a motor's fingers after its first tested
    /// at the previous pose, the cube's face loop stopped by a parallel face, a sphere touched
    /// at a link's end inside it
    pub reference_quirks: bool,
    /// add palm contacts (segment from the hand's palm origin to each finger base)
    pub palm: bool,
    /// surface detection: each motor's closing direction, ±1 (0 or missing: the side of the
    /// start with more room before the joint limits)
    pub direction: Vec<f64>,
    /// surface detection: a link within this distance of the object touches it (mm)
    pub tolerance: f64,
    /// surface detection: contacts closer than this are one (mm)
    pub merge_distance: f64,
}

// 3.14 is the reference's motor limit, not an approximation of π
#[allow(clippy::approx_constant)]
impl Default for Closing {
    fn default() -> Self {
        Closing {
            detection: Detection::Surface,
            start: None,
            step: 90.0 * 0.0087,
            stop_step: 0.00875,
            max_motor: 3.14,
            restart_step: 0.0175,
            max_rounds: 1000,
            slow_down: Vec::new(),
            reference_quirks: false,
            palm: true,
            direction: Vec::new(),
            tolerance: DEFAULT_TOLERANCE,
            merge_distance: DEFAULT_MERGE_DISTANCE,
        }
    }
}

/// Surface detection's contact tolerance (mm).
pub const DEFAULT_TOLERANCE: f64 = 1e-3;
/// Surface detection's merge distance (mm).
pub const DEFAULT_MERGE_DISTANCE: f64 = 1.0;

impl Closing {
    /// SPEC §8's procedure with its quirks.
    pub fn reference() -> Closing {
        Closing { detection: Detection::Reference, reference_quirks: true, ..Closing::default() }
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
        for (k, v) in [("tolerance", self.tolerance), ("merge_distance", self.merge_distance)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(FieldError::new(k, format!("{} (must be finite and >= 0)", v)));
            }
        }
        if self.tolerance == 0.0 {
            return Err(FieldError::new("tolerance", "must be > 0"));
        }
        if !self.direction.is_empty() && self.direction.len() != n_motors {
            return Err(FieldError::new("direction", format!("{} values for a hand of {} motors", self.direction.len(), n_motors)));
        }
        if let Some(i) = self.direction.iter().position(|v| ![-1.0, 0.0, 1.0].contains(v)) {
            return Err(
                FieldError::new("direction", format!("{} (a direction is 1, -1 or 0: from the joint limits)", self.direction[i])).at(Item::Entry(i + 1))
            );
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
                return Err(
                    FieldError::new("slow_down", format!("motor {} does not exist, the hand has motors 1..{}", sd.motor + 1, n_motors)).at(Item::Entry(i + 1))
                );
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

/// How the closing of one pose ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    Ok,
    /// the hand closed without touching the object
    NoContact,
    /// links (by name) inside the object at the start posture
    Overlap(Vec<String>),
    /// the start posture is outside the joint limits (the message names the joint)
    Start(String),
}

impl Status {
    /// "ok", or what went wrong, in one line.
    pub fn describe(&self) -> String {
        match self {
            Status::Ok => "ok".into(),
            Status::NoContact => "no contact: the hand closed without touching the object".into(),
            Status::Overlap(l) => format!("overlap: the object overlaps the open hand at {}", l.join(", ")),
            Status::Start(m) => format!("start: {}", m),
        }
    }
}

/// The result of closing the hand on an object.
#[derive(Clone, Debug)]
pub struct Execution {
    pub motors: Vec<f64>,
    /// the joint values at the final posture (the hand's joint order; a DH hand's wrist first)
    pub joints: Vec<f64>,
    pub rounds: usize,
    pub labels: Vec<Label>,
    pub points: Vec<Vector3<f64>>,
    pub normals: Vec<Vector3<f64>>,
    pub status: Status,
}

impl Execution {
    /// A pose that failed before closing: no contacts, the hand at `motors`.
    pub fn failed(hand: &Hand, motors: Vec<f64>, status: Status) -> Execution {
        Execution { joints: hand.joint_angles(&motors), motors, rounds: 0, labels: Vec::new(), points: Vec::new(), normals: Vec::new(), status }
    }
}

/// Round-robin closing: each round every active motor `i` gets one try (`motor_try(i,
/// active)`, which may stop motors), until none is active or `max_rounds` rounds ran. The
/// rounds run; None when `control` is cancelled (checked every round).
fn rounds(c: &Closing, control: &Control, active: &mut [bool], mut motor_try: impl FnMut(usize, &mut [bool])) -> Option<usize> {
    let mut rounds = 0;
    while rounds < c.max_rounds && active.iter().any(|&a| a) {
        if control.cancelled() {
            return None;
        }
        rounds += 1;
        for i in 0..active.len() {
            if active[i] {
                motor_try(i, active);
            }
        }
    }
    Some(rounds)
}

/// Surface detection's start posture lies within the joint limits (or can be brought into
/// them); reference detection starts where it is told.
pub fn check_start(hand: &Hand, c: &Closing) -> Result<(), FieldError> {
    if c.detection == Detection::Surface {
        links::start_and_direction(hand, c.start.as_deref(), &c.direction, c.max_motor)?;
    }
    Ok(())
}

/// Reference detection takes the analytic shapes only.
pub fn check_detection(c: &Closing, object: &Object) -> Result<(), FieldError> {
    use crate::objects::Shape;
    if c.detection == Detection::Reference && matches!(object.shape, Shape::Mesh(_) | Shape::Capsule { .. }) {
        let kind = if matches!(object.shape, Shape::Mesh(_)) { "mesh" } else { "capsule" };
        return Err(FieldError::new("type", format!("a {kind} object needs surface detection (the hand file's closing.detection: surface)")));
    }
    Ok(())
}

/// Close `hand` on `object` by the closing's detection; None when `control` is cancelled
/// (checked every round).
pub fn execute(hand: &Hand, object: &Object, c: &Closing, control: &Control) -> Option<Execution> {
    match c.detection {
        Detection::Reference => reference::execute(hand, object, c, control),
        Detection::Surface => surface::execute(hand, object, c, control),
    }
}

/// The grasp of an execution in the form `pgr evaluate` takes (Kq, Kz identity, Kc ones).
pub fn grasp_parts(hand: &Hand, object: &Object, e: &Execution, mu: f64, fmin: f64, fmax: f64) -> Result<GraspParts, FieldError> {
    let nc = e.points.len();
    if nc == 0 || e.status != Status::Ok {
        return Err(FieldError::new("points", e.status.describe()));
    }
    parts_at(hand, &e.motors, &e.points, &e.normals, &e.labels, &object.center, (mu, fmin, fmax))
}

/// A grasp's parts for `pgr evaluate` (Kq, Kz identity, Kc ones): contacts at `points` with
/// `normals` and `labels`, the hand at `motors` (its Jacobian and S there), the object's
/// reference point `center`, the bounds (mu, fmin, fmax).
pub fn parts_at(
    hand: &Hand,
    motors: &[f64],
    points: &[Vector3<f64>],
    normals: &[Vector3<f64>],
    labels: &[Label],
    center: &Vector3<f64>,
    bounds: (f64, f64, f64),
) -> Result<GraspParts, FieldError> {
    let fs = hand.posed(motors);
    let finger: Vec<i64> = labels.iter().map(|l| l.finger).collect();
    let link: Vec<i64> = labels.iter().map(|l| l.link).collect();
    let jacobian = hand.jacobian(&fs, points, &finger, &link)?;
    let flat = |v: &[Vector3<f64>]| Array2::new(v.iter().flat_map(|p| [p.x, p.y, p.z]).collect(), v.len(), 3);
    let (mu, fmin, fmax) = bounds;
    Ok(GraspParts {
        points: flat(points),
        normals: flat(normals),
        center: center.iter().copied().collect(),
        jacobian,
        synergy: hand.synergy(motors),
        mu,
        fmin,
        fmax,
        ..Default::default()
    })
}
