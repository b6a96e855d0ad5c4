//! Reference detection: SPEC §8's closing procedure (the module header of [`super`]).

use super::{label_point, Closing, Execution, Label, Status};
use crate::control::Control;
use crate::hand::Hand;
use crate::objects::Object;
use nalgebra::Vector3;

/// Links of finger `f` (0-based) at motors `m` that enter the object: (link, α).
fn touching(hand: &Hand, object: &Object, f: usize, m: &[f64], quirks: bool, out: &mut Vec<Label>) {
    for (l, (a, b)) in hand.finger_segments(f, m).iter().enumerate() {
        if let Some(alpha) = object.entry(a, b, quirks) {
            out.push(Label { finger: f as i64 + 1, link: l as i64 + 1, alpha });
        }
    }
}

/// SPEC §8's procedure.
pub fn execute(hand: &Hand, object: &Object, c: &Closing, control: &Control) -> Option<Execution> {
    let nm = hand.n_motors;
    let mut m = c.start.clone().unwrap_or_else(|| vec![0.0; nm]);
    m.resize(nm, 0.0);
    let mut step = vec![c.step; nm];
    let mut active = vec![true; nm];
    let fingers: Vec<Vec<usize>> = (0..nm).map(|i| hand.fingers_of(i)).collect();
    // what each finger's links are tested against: the object, grown by the link radius
    let bodies: Vec<Object> =
        (0..hand.n_fingers()).map(|f| if hand.link_radius(f) > 0.0 { object.grown(hand.link_radius(f)) } else { object.clone() }).collect();
    for (i, f) in fingers.iter().enumerate() {
        if f.is_empty() {
            active[i] = false;
        }
    }
    let mut labels = Vec::new();
    let mut touch = Vec::new();
    let mut tried = m.clone();
    let rounds = super::rounds(c, control, &mut active, |i, active| {
        let t = m[i] + step[i];
        tried.copy_from_slice(&m);
        tried[i] = t;
        // a URDF joint limit: the step halves until it is below the stop step
        if t <= c.max_motor && !hand.within_limits_of(i, &tried) {
            if step[i] < c.stop_step {
                active[i] = false;
            } else {
                step[i] /= 2.0;
            }
            return;
        }
        if t > c.max_motor {
            if step[i] < c.stop_step {
                active[i] = false;
            } else {
                step[i] = c.restart_step;
            }
            return;
        }
        for s in &c.slow_down {
            if s.motor == i && t > s.above && step[i] > s.step {
                step[i] = s.step;
            }
        }
        touch.clear();
        for (k, &f) in fingers[i].iter().enumerate() {
            let pose = if k > 0 && c.reference_quirks { &m } else { &tried };
            touching(hand, &bodies[f], f, pose, c.reference_quirks, &mut touch);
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
    })?;
    if c.palm {
        for f in 0..hand.n_fingers() {
            let b = hand.base_origin(f);
            if let Some(a) = object.entry(&hand.palm_origin, &b, c.reference_quirks) {
                labels.push(Label { finger: f as i64 + 1, link: 0, alpha: a });
            }
        }
    }
    let fs = hand.posed(&m);
    let points: Vec<Vector3<f64>> = labels.iter().enumerate().map(|(i, l)| label_point(hand, &fs, l, i).expect("a label of this hand")).collect();
    let normals = points.iter().map(|p| object.normal(p)).collect();
    let status = if labels.is_empty() { Status::NoContact } else { Status::Ok };
    Some(Execution { joints: hand.joint_angles(&m), motors: m, rounds, labels, points, normals, status })
}
