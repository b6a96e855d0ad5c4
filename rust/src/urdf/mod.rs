//! URDF hands: a URDF text (parsed by the `urdf-rs` crate, no XML of our own) or a tree given
//! link by link (an MJCF model read by MuJoCo), and what it does not carry (palm link, tips,
//! motors, fixed joints, the palm's pose) become a tree [`Hand`].
//!
//! * The hand is the palm link's subtree; its world frame is the palm's frame (or `base`).
//!   URDF metres become millimetres (origins, prismatic values and limits). A joint's origin
//!   may be given as a matrix (mm) instead, verbatim: a calibration that is not exactly rigid.
//! * Its joints (the columns of J, rows of S) are the subtree's movable joints (revolute,
//!   continuous, prismatic) in file order, mimic joints included.
//! * Mimic: `q_j = multiplier · q_leader + offset`, chains resolved to the root leader (a mimic
//!   of a mimic multiplies the multipliers). The leaders (movable, not mimic) are each a motor by
//!   default, or the named motors, or the synergies over them; a leader may be held fixed at a
//!   value. Every joint is then `q = offset + Σ_i s_i · m_i` (a linear coupling).
//! * Fingers: one chain per tip link (default: every leaf below the palm with a movable joint on
//!   its path, in file order).
//!
//! Every problem is a [`FieldError`] naming the joint or link ([`Item::Named`]).

use crate::error::{FieldError, Item};
use crate::hand::{Coupling, Hand, Segment, TreeModel};
use crate::kinematics::{Chain, Motion, Tree, TreeJoint};
use nalgebra::{Matrix4, Rotation3, Vector3};
use std::collections::HashMap;

/// URDF lengths (m) in the hand's unit (mm).
pub(crate) const MM: f64 = 1000.0;
/// Deeper nesting is refused before urdf-rs, whose parse recurses (a stack overflow otherwise).
pub const MAX_NESTING: usize = 256;

mod checks;
mod collision;
mod spec;
pub use spec::{MotorSpec, UrdfHand, UrdfSpec};

fn named(kind: &'static str, name: &str) -> Item {
    Item::Named(kind, name.to_string())
}

fn joint_err(name: &str, msg: impl Into<String>) -> FieldError {
    FieldError::new("urdf", msg).at(named("joint", name))
}

pub(crate) fn link_err(field: &str, name: &str, msg: impl Into<String>) -> FieldError {
    FieldError::new(field, msg).at(named("link", name))
}

pub(crate) fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The hand of `text` (a URDF document) with the hand file's `spec`.
pub fn hand(text: &str, spec: &UrdfSpec) -> Result<UrdfHand, FieldError> {
    tree_hand(&parse(text)?, spec)
}

/// A URDF document read by urdf-rs (its nesting depth checked first).
pub fn parse(text: &str) -> Result<urdf_rs::Robot, FieldError> {
    let (mut xml, mut depth) = (quick_xml::Reader::from_str(text), 0usize);
    loop {
        use quick_xml::events::Event;
        match xml.read_event() {
            Ok(Event::Start(_)) if depth == MAX_NESTING => {
                return Err(FieldError::new("urdf", format!("not a valid URDF: elements nested deeper than {MAX_NESTING} levels")))
            }
            Ok(Event::Start(_)) => depth += 1,
            Ok(Event::End(_)) => depth = depth.saturating_sub(1),
            Ok(Event::Eof) | Err(_) => break, // a syntax error: urdf-rs names it
            _ => {}
        }
    }
    urdf_rs::read_from_string(text).map_err(|e| {
        let msg = e.to_string().lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ");
        FieldError::new("urdf", format!("not a valid URDF: {}", msg))
    })
}

/// The hand of a tree of links and joints (a URDF read, or a model described link by link,
/// as an MJCF model is) with the hand file's `spec`: every check of the tree and the spec.
pub fn tree_hand(robot: &urdf_rs::Robot, spec: &UrdfSpec) -> Result<UrdfHand, FieldError> {
    let has_geometry = robot.links.iter().any(|l| !l.visual.is_empty() || !l.collision.is_empty());
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    if let Some((_, l)) = robot.links.iter().enumerate().find(|(i, l)| link_index.insert(l.name.as_str(), *i).is_some()) {
        return Err(link_err("urdf", &l.name, "is defined twice"));
    }
    // links and joints: every joint's links exist, every link has at most one parent joint
    let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut joint_index = HashMap::new();
    for (k, j) in robot.joints.iter().enumerate() {
        if joint_index.insert(j.name.as_str(), k).is_some() {
            return Err(joint_err(&j.name, "is defined twice"));
        }
        for (role, l) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !link_index.contains_key(l.as_str()) {
                return Err(joint_err(&j.name, format!("its {} link '{}' does not exist", role, l)));
            }
        }
        let c = link_index[j.child.link.as_str()];
        if let Some(other) = parent_of[c] {
            return Err(joint_err(&j.name, format!("link '{}' is already the child of joint '{}' (not a tree)", j.child.link, robot.joints[other].name)));
        }
        parent_of[c] = Some(k);
        use urdf_rs::JointType as T;
        if matches!(j.joint_type, T::Floating | T::Planar | T::Spherical) {
            return Err(joint_err(&j.name, format!("type {:?} is not supported (revolute, continuous, prismatic, fixed)", j.joint_type).to_lowercase()));
        }
        if !finite(&j.origin.xyz.0) || !finite(&j.origin.rpy.0) || !finite(&j.axis.xyz.0) {
            return Err(joint_err(&j.name, "non-finite number in its origin or axis"));
        }
        if j.joint_type != T::Fixed && checks::unit(j.axis.xyz.0).is_none() {
            return Err(joint_err(&j.name, "its axis is zero"));
        }
        if j.limit.lower.is_nan() || j.limit.upper.is_nan() || (matches!(j.joint_type, T::Revolute | T::Prismatic) && j.limit.lower > j.limit.upper) {
            return Err(joint_err(&j.name, format!("limit lower {} upper {} is not an interval", j.limit.lower, j.limit.upper)));
        }
        if let Some(m) = &j.mimic {
            if !m.multiplier.unwrap_or(1.0).is_finite() || !m.offset.unwrap_or(0.0).is_finite() {
                return Err(joint_err(&j.name, "non-finite mimic multiplier or offset"));
            }
        }
    }
    // origins given by the hand file: a joint of the URDF, finite, affine
    for (name, m) in &spec.origins {
        let problem = match () {
            _ if !joint_index.contains_key(name.as_str()) => "is not a joint of the URDF",
            _ if !finite(m.as_slice()) => "non-finite entries in its origin matrix",
            _ if m.row(3) != Matrix4::identity().row(3) => "the last row of its origin matrix is not 0 0 0 1",
            _ => continue,
        };
        return Err(FieldError::new("origins", problem).at(named("joint", name)));
    }
    if let Some(e) = checks::wrist_clash(spec.wrist, robot.joints.iter().map(|j| j.name.as_str())) {
        return Err(e);
    }
    let roots: Vec<&str> = robot.links.iter().enumerate().filter(|(i, _)| parent_of[*i].is_none()).map(|(_, l)| l.name.as_str()).collect();
    if roots.len() > 1 {
        return Err(link_err("urdf", roots[1], format!("the file has {} roots ({}): a URDF is one tree", roots.len(), checks::few(&roots))));
    }
    // children lists; a link unreachable from the root lies on a cycle
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (k, j) in robot.joints.iter().enumerate() {
        children[link_index[j.parent.link.as_str()]].push(k);
    }
    let reach = |from: usize| -> Vec<usize> {
        // links below `from` (itself first), breadth first, children in file order
        let mut out = vec![from];
        let mut i = 0;
        while i < out.len() {
            for &k in &children[out[i]] {
                out.push(link_index[robot.joints[k].child.link.as_str()]);
            }
            i += 1;
            if out.len() > robot.links.len() {
                break;
            }
        }
        out
    };
    let Some(root) = roots.first() else {
        let name = robot.links.first().map_or("?", |l| l.name.as_str());
        return Err(link_err("urdf", name, "lies on a cycle of joints (the file has no root link)"));
    };
    let reached = reach(link_index[root]);
    if reached.len() != robot.links.len() {
        let lost = (0..robot.links.len()).find(|l| !reached.contains(l)).unwrap_or(0);
        return Err(link_err("urdf", &robot.links[lost].name, "lies on a cycle of joints"));
    }
    // the palm's subtree
    let Some(&palm) = link_index.get(spec.palm.as_str()) else {
        return Err(link_err("palm", &spec.palm, "does not exist in the URDF"));
    };
    let sub = reach(palm);
    let local: HashMap<usize, usize> = sub.iter().enumerate().map(|(i, &l)| (l, i)).collect();
    // the subtree's joints, parent before child (breadth first), and the movable ones in file order
    let order: Vec<usize> = sub[1..].iter().map(|&l| parent_of[l].expect("below the palm")).collect();
    // position of each joint in `order` (None: not below the palm)
    let mut in_order: Vec<Option<usize>> = vec![None; robot.joints.len()];
    order.iter().enumerate().for_each(|(i, &k)| in_order[k] = Some(i));
    let movable: Vec<usize> = (0..robot.joints.len()).filter(|&k| in_order[k].is_some() && robot.joints[k].joint_type != urdf_rs::JointType::Fixed).collect();
    let max = crate::grasp::MAX_JOINTS;
    if movable.len() > max {
        return Err(FieldError::new("urdf", format!("{} movable joints below the palm; at most {} are supported", movable.len(), max)));
    }
    let column: HashMap<usize, usize> = movable.iter().enumerate().map(|(c, &k)| (k, c)).collect();
    let prismatic = |k: usize| robot.joints[k].joint_type == urdf_rs::JointType::Prismatic;
    let scale = |k: usize| if prismatic(k) { MM } else { 1.0 };
    // mimic: direct leader, multiplier and offset in hand units
    let mut direct: Vec<Option<(usize, f64, f64)>> = vec![None; movable.len()];
    for (c, &k) in movable.iter().enumerate() {
        let j = &robot.joints[k];
        let Some(m) = &j.mimic else { continue };
        let Some(&lk) = joint_index.get(m.joint.as_str()) else {
            return Err(joint_err(&j.name, format!("mimics joint '{}', which does not exist", m.joint)));
        };
        let Some(&lc) = column.get(&lk) else {
            return Err(joint_err(&j.name, format!("mimics joint '{}', which is not a movable joint below the palm", m.joint)));
        };
        let mult = m.multiplier.unwrap_or(1.0) * scale(k) / scale(lk);
        direct[c] = Some((lc, mult, m.offset.unwrap_or(0.0) * scale(k)));
    }
    let name_of = |c: usize| robot.joints[movable[c]].name.as_str();
    let col_of_name: HashMap<&str, usize> = (0..movable.len()).map(|c| (name_of(c), c)).collect();
    // coupling tables (a table replaces the joint's mimic)
    let mut table: Vec<Option<(&str, &[Segment])>> = vec![None; movable.len()];
    for (joint, motor, segments) in &spec.tables {
        let Some(&c) = col_of_name.get(joint.as_str()) else {
            return Err(FieldError::new("couplings", format!("'{}' is not a movable joint below the palm", joint)).at(named("joint", joint)));
        };
        if segments.iter().any(|s| s.xmin.is_nan() || s.xmax.is_nan() || !s.slope.is_finite() || !s.b.is_finite()) {
            return Err(FieldError::new("couplings", "a segment has a non-numeric entry").at(named("joint", joint)));
        }
        table[c] = Some((motor.as_str(), segments));
        direct[c] = None;
    }
    // root leader of each joint (or the tabled joint its mimic chain reaches): q_c = ratio · q_root + shift
    let mut resolved: Vec<(usize, f64, f64)> = Vec::with_capacity(movable.len());
    for c in 0..movable.len() {
        let (mut r, mut ratio, mut shift) = (c, 1.0, 0.0);
        let mut steps = 0;
        while let Some((l, a, b)) = direct[r] {
            // q_r = a · q_l + b, so q_c = ratio · (a q_l + b) + shift
            shift += ratio * b;
            ratio *= a;
            r = l;
            steps += 1;
            if steps > movable.len() {
                return Err(joint_err(&robot.joints[movable[c]].name, "its mimic chain is a cycle"));
            }
        }
        resolved.push((r, ratio, shift));
    }
    let leader = |field: &str, name: &str| -> Result<usize, FieldError> {
        match col_of_name.get(name) {
            None => Err(FieldError::new(field, format!("'{}' is not a movable joint below the palm", name)).at(named("joint", name))),
            Some(&c) if direct[c].is_some() => Err(FieldError::new(field, format!("'{}' is a mimic joint; name its leader", name)).at(named("joint", name))),
            Some(&c) if table[c].is_some() => Err(FieldError::new(field, format!("'{}' follows a coupling table", name)).at(named("joint", name))),
            Some(&c) => Ok(c),
        }
    };
    let mut fixed = vec![None; movable.len()];
    for (name, v) in &spec.fixed {
        let c = leader("fixed", name)?;
        if !v.is_finite() {
            return Err(FieldError::new("fixed", format!("{} is not finite", v)).at(named("joint", name)));
        }
        fixed[c] = Some(*v);
    }
    let leaders: Vec<usize> = (0..movable.len()).filter(|&c| direct[c].is_none() && table[c].is_none()).collect();
    let motors: Vec<MotorSpec> = match &spec.motors {
        Some(m) => m.clone(),
        None => leaders
            .iter()
            .filter(|&&c| fixed[c].is_none())
            .map(|&c| MotorSpec { name: name_of(c).to_string(), weights: vec![(name_of(c).to_string(), 1.0)] })
            .collect(),
    };
    if motors.is_empty() {
        return Err(FieldError::new("motors", "the hand has no motor (no movable leader joint that is not fixed)"));
    }
    // weights[leader column][motor]
    let nz = motors.len();
    let mut weights = vec![vec![0.0; nz]; movable.len()];
    for (i, m) in motors.iter().enumerate() {
        // a motor of the coupling tables named like no joint drives no joint directly
        let table_motor = table.iter().flatten().any(|(t, _)| *t == m.name);
        if table_motor && m.weights.iter().all(|(j, _)| *j == m.name && !col_of_name.contains_key(j.as_str())) {
            continue;
        }
        for (name, w) in &m.weights {
            let c = leader("motors", name)?;
            if fixed[c].is_some() {
                return Err(FieldError::new("motors", format!("'{}' is held fixed", name)).at(named("joint", name)));
            }
            if !w.is_finite() {
                return Err(FieldError::new("motors", format!("weight {} is not finite", w)).at(named("joint", name)));
            }
            weights[c][i] = *w;
        }
    }
    let mut coupling: Vec<Coupling> = Vec::with_capacity(movable.len());
    for &(r, ratio, shift) in &resolved {
        coupling.push(match table[r] {
            Some((motor, segments)) => {
                let Some(i) = motors.iter().position(|m| m.name == motor) else {
                    let known: Vec<&str> = motors.iter().map(|m| m.name.as_str()).collect();
                    return Err(
                        FieldError::new("couplings", format!("unknown motor '{}' (motors: {})", motor, known.join(", "))).at(named("joint", name_of(r)))
                    );
                };
                // a mimic of a tabled joint follows its table (on the same segments)
                let segments = segments.iter().map(|s| Segment { slope: ratio * s.slope, b: ratio * s.b + shift, ..*s }).collect();
                Coupling::Piecewise { motor: i, segments }
            }
            None => Coupling::Linear { offset: ratio * fixed[r].unwrap_or(0.0) + shift, slopes: weights[r].iter().map(|w| ratio * w).collect() },
        });
    }
    if let Some(c) = coupling.iter().position(|k| !k.is_finite()) {
        return Err(joint_err(name_of(c), "its mimic chain's multipliers and offsets (with its motor weights) multiply to a non-finite number"));
    }
    let (mut lower, mut upper) = (Vec::new(), Vec::new());
    for &k in &movable {
        let j = &robot.joints[k];
        if j.joint_type == urdf_rs::JointType::Continuous {
            lower.push(f64::NEG_INFINITY);
            upper.push(f64::INFINITY);
        } else {
            lower.push(j.limit.lower * scale(k));
            upper.push(j.limit.upper * scale(k));
        }
    }
    // the tree
    let joints: Vec<TreeJoint> = order
        .iter()
        .map(|&k| {
            let j = &robot.joints[k];
            let [x, y, z] = j.origin.xyz.0;
            let [r, p, w] = j.origin.rpy.0;
            let mut origin = Rotation3::from_euler_angles(r, p, w).to_homogeneous();
            origin.fixed_view_mut::<3, 1>(0, 3).copy_from(&Vector3::new(x * MM, y * MM, z * MM));
            if let Some((_, m)) = spec.origins.iter().find(|(n, _)| *n == j.name) {
                origin = *m;
            }
            let motion = match j.joint_type {
                urdf_rs::JointType::Prismatic => Some(Motion::Prismatic),
                urdf_rs::JointType::Fixed => None,
                _ => Some(Motion::Revolute),
            };
            TreeJoint {
                name: j.name.clone(),
                parent: local[&link_index[j.parent.link.as_str()]],
                child: local[&link_index[j.child.link.as_str()]],
                origin,
                axis: checks::unit(j.axis.xyz.0).unwrap_or_else(Vector3::x),
                motion,
                column: column.get(&k).copied(),
            }
        })
        .collect();
    let base = spec.base.unwrap_or_else(Matrix4::identity);
    if !finite(base.as_slice()) {
        return Err(FieldError::new("base", "non-finite entries"));
    }
    let links: Vec<String> = sub.iter().map(|&l| robot.links[l].name.clone()).collect();
    let mut tree = Tree { base, links, joints };
    // the fingers: the path from the palm to each tip
    let path_to = |tip: usize| -> Vec<usize> {
        let mut path = Vec::new();
        let mut l = tip;
        while l != palm {
            let k = parent_of[l].expect("below the palm");
            path.push(in_order[k].expect("a subtree joint"));
            l = link_index[robot.joints[k].parent.link.as_str()];
        }
        path.reverse();
        path
    };
    let has_movable = |path: &[usize]| path.iter().any(|&k| tree.joints[k].motion.is_some());
    let tips: Vec<usize> = match &spec.tips {
        Some(names) => {
            if let Some(n) = checks::repeated(names) {
                return Err(link_err("tips", n, "is named twice: one finger per tip link"));
            }
            let mut out = Vec::new();
            for n in names {
                let Some(&l) = link_index.get(n.as_str()) else {
                    return Err(link_err("tips", n, "does not exist in the URDF"));
                };
                if !local.contains_key(&l) || l == palm {
                    return Err(link_err("tips", n, format!("is not below the palm '{}'", spec.palm)));
                }
                if !has_movable(&path_to(l)) {
                    return Err(link_err("tips", n, "has no movable joint between it and the palm"));
                }
                out.push(l);
            }
            out
        }
        None => (0..robot.links.len()).filter(|&l| local.contains_key(&l) && l != palm && children[l].is_empty() && has_movable(&path_to(l))).collect(),
    };
    if tips.is_empty() {
        return Err(link_err("tips", &spec.palm, "no link below the palm has a movable joint on its path: the hand has no finger"));
    }
    let mut chains: Vec<Chain> = tips.iter().map(|&l| Chain { tip: local[&l], path: path_to(l) }).collect();
    // a tip point: a fixed joint from the tip link to its finger's end, the chain's last step
    for (name, p) in &spec.tip_points {
        let Some(f) = tips.iter().position(|&l| robot.links[l].name == *name) else {
            return Err(link_err("tip", name, "is not a tip link (a finger's last link) of the hand"));
        };
        if !finite(p) || p.iter().any(|v| v.abs() > 1e6) {
            return Err(link_err("tip", name, format!("{:?} is not a finite point within 1e6 mm", p)));
        }
        tree.add_tip_point(&mut chains[f], name, Vector3::from(*p));
    }
    let mut radius = vec![spec.radius; chains.len()];
    for (tip, r) in &spec.radii {
        let Some(f) = tips.iter().position(|&l| robot.links[l].name == *tip) else {
            return Err(link_err("link_radius", tip, "is not a tip (a finger) of the hand"));
        };
        radius[f] = *r;
    }
    if let Some(&r) = radius.iter().find(|r| !(**r >= 0.0 && r.is_finite())) {
        return Err(FieldError::new("link_radius", format!("{} (a radius is finite and >= 0)", r)));
    }
    let kind = |k: usize| match robot.joints[k].joint_type {
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Continuous => "continuous",
        _ => "revolute",
    };
    let kinds = movable.iter().map(|&k| kind(k)).collect();
    let mimic = direct.iter().map(|d| d.map(|(l, a, b)| (name_of(l).to_string(), a, b))).collect();
    let names = (0..movable.len()).map(|c| name_of(c).to_string()).collect();
    let motor_names = motors.iter().map(|m| m.name.clone()).collect();
    let (parts, ignored_meshes) = if spec.collision { collision::parts(robot, &tree, &chains, &sub, &spec.meshes)? } else { (Vec::new(), Vec::new()) };
    let model = TreeModel { tree, chains, names, coupling, lower, upper, wrist: spec.wrist, radius, parts };
    Ok(UrdfHand { hand: Hand::from_tree(model, nz)?, motor_names, mimic, kinds, has_geometry, ignored_meshes })
}
