//! Contacts given by their labels or by a point in a link's frame, and the grasps of contact
//! lists (SPEC §11).

use super::Label;
use crate::error::{FieldError, Item};
use crate::grasp::GraspParts;
use crate::hand::{Fingers, Hand, Posed};
use nalgebra::Vector3;

/// The world point of a contact label with the fingers posed as `fs`: on link l of a finger,
/// fraction α of the segment between joint origins l-1 and l; on the palm (link 0), fraction α
/// of the segment from the palm origin to the finger's base.
pub fn label_point(hand: &Hand, fs: &Posed, l: &Label, i: usize) -> Result<Vector3<f64>, FieldError> {
    if l.link == 0 {
        if l.finger < 1 || l.finger as usize > hand.n_fingers() {
            return Err(FieldError::new("contacts", format!("contact {} names finger {}, the hand has fingers 1..{}", i + 1, l.finger, hand.n_fingers())));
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
                        if d.norm_squared() > 0.0 {
                            ((world - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
                        } else {
                            0.0
                        }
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
    let parts = super::parts_at(hand, &g.motors, &points, &normals, &labels, &center, (mu, fmin, fmax))?;
    Ok((parts, points, labels))
}
