//! A tree given link by link (what pgr reads from a compiled MJCF model) → the `urdf_rs::Robot`
//! the URDF path reads, so one builder and its checks serve both. Conversion only.
//!
//! `{"links": [(name, [(kind, sizes, xyz, rpy, mesh), ...]), ...], "joints": [(name, kind,
//! parent, child, axis, lower, upper, mimic), ...]}`: lengths in metres, angles in radians as in
//! a URDF; `kind` of a shape is "box" (full sizes), "cylinder" or "capsule" (radius, length),
//! "sphere" (radius) or "mesh" (`mesh` names its vertices in the hand dict's "meshes"); of a
//! joint "revolute", "continuous", "prismatic" or "fixed"; `mimic` is None or (leader,
//! multiplier, offset). Joint origins are the hand dict's "origins" (mm, verbatim).

use super::convert::{need, Conv};
use crate::error::{FieldError, Item};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use urdf_rs::{Axis, Collision, Geometry, Inertial, Joint, JointLimit, JointType, Link, LinkName, Mimic, Pose, Robot, Vec3};

type Shape = (String, Vec<f64>, [f64; 3], [f64; 3], String);
type JointRow = (String, String, String, String, [f64; 3], f64, f64, Option<(String, f64, f64)>);

fn bad(kind: &'static str, name: &str, msg: &str) -> FieldError {
    FieldError::new("urdf", msg).at(Item::Named(kind, name.to_string()))
}

fn geometry(link: &str, (kind, s, _, _, mesh): &Shape) -> Conv<Geometry> {
    let size = |n: usize| if s.len() == n { Ok(()) } else { Err(bad("link", link, &format!("a {kind} takes {n} sizes, got {}", s.len()))) };
    Ok(match kind.as_str() {
        "box" => size(3).map(|_| Geometry::Box { size: Vec3([s[0], s[1], s[2]]) })?,
        "cylinder" => size(2).map(|_| Geometry::Cylinder { radius: s[0], length: s[1] })?,
        "capsule" => size(2).map(|_| Geometry::Capsule { radius: s[0], length: s[1] })?,
        "sphere" => size(1).map(|_| Geometry::Sphere { radius: s[0] })?,
        "mesh" => Geometry::Mesh { filename: mesh.clone(), scale: None },
        other => return Err(bad("link", link, &format!("shape kind '{other}' (box, cylinder, capsule, sphere, mesh)"))),
    })
}

/// The robot of a tree dict.
pub fn robot(tree: &Bound<'_, PyAny>) -> Conv<Robot> {
    let d = tree.downcast::<PyDict>().map_err(|_| FieldError::new("urdf", "the tree is not a dict"))?;
    let links: Vec<(String, Vec<Shape>)> = need(d, "links")?.extract().map_err(|_| FieldError::new("urdf", "links: a list of (name, shapes)"))?;
    let joints: Vec<JointRow> = need(d, "joints")?.extract().map_err(|_| FieldError::new("urdf", "joints: a list of joint rows"))?;
    let mut out =
        Robot { name: String::new(), version: None, links: Vec::with_capacity(links.len()), joints: Vec::with_capacity(joints.len()), materials: Vec::new() };
    for (name, shapes) in links {
        let mut collision = Vec::with_capacity(shapes.len());
        for s in &shapes {
            collision.push(Collision { name: None, origin: Pose { xyz: Vec3(s.2), rpy: Vec3(s.3) }, geometry: geometry(&name, s)? });
        }
        out.links.push(Link { name, inertial: Inertial::default(), visual: Vec::new(), collision });
    }
    for (name, kind, parent, child, axis, lower, upper, mimic) in joints {
        let joint_type = match kind.as_str() {
            "revolute" => JointType::Revolute,
            "continuous" => JointType::Continuous,
            "prismatic" => JointType::Prismatic,
            "fixed" => JointType::Fixed,
            other => return Err(bad("joint", &name, &format!("joint kind '{other}' (revolute, continuous, prismatic, fixed)"))),
        };
        let limit = JointLimit { lower, upper, effort: 0.0, velocity: 0.0, acceleration: f64::INFINITY, deceleration: f64::INFINITY, jerk: f64::INFINITY };
        let mimic = mimic.map(|(joint, m, o)| Mimic { joint, multiplier: Some(m), offset: Some(o) });
        out.joints.push(Joint {
            name,
            joint_type,
            origin: Pose::default(),
            parent: LinkName { link: parent },
            child: LinkName { link: child },
            axis: Axis { xyz: Vec3(axis) },
            limit,
            calibration: None,
            dynamics: None,
            mimic,
            safety_controller: None,
        });
    }
    Ok(out)
}
