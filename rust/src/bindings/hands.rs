//! Hands: the hand dict of every call (a DH hand or a URDF hand) and `hand_info`,
//! what a hand is (for `pgr hand show` and the check of a hand file when it is loaded).

use super::arrays::{matrix_array, points_rows};
use super::convert::{self, item, matrix4, need, three, vector, Conv};
use super::errors::{input_error, located};
use super::run::guarded;
use super::tree;
use crate::error::{FieldError, Input, Item};
use crate::hand::{Fingers, Hand, Segment};
use crate::urdf::{self, MotorSpec, UrdfHand, UrdfSpec};
use nalgebra::{Matrix4, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Whether a hand dict is a tree hand: a URDF text ("urdf") or a tree given link by link ("tree").
fn is_tree(d: &Bound<'_, PyAny>) -> bool {
    convert::dict(d, "hand").is_ok_and(|d| item(d, "urdf").is_some() || item(d, "tree").is_some())
}

/// The hand of a call: a tree hand when the dict has "urdf" or "tree", else a DH hand.
pub fn hand(d: &Bound<'_, PyAny>) -> Conv<Hand> {
    if is_tree(d) {
        return Ok(urdf_hand(d)?.hand);
    }
    convert::hand(d)
}

/// A tree hand: `{"urdf": the URDF text (or "tree": the links and joints, [`super::tree`]), "palm": link, "tips": [links] (optional), "motors":
/// [(name, [(leader joint, weight), ...]), ...] (optional), "fixed": [(joint, value), ...]
/// (optional), "base": 4x4 (optional), "origins": [(joint, 4x4 or 3x4 mm)] (optional, replacing
/// the URDF's), "palm_origin": [x, y, z] (optional), "tables": [(joint,
/// motor, k x 4 segments)] (optional), "wrist": bool (optional), "radius": mm (optional, every
/// finger), "radii": [(tip link, mm)] (optional), "tip_points": [(tip link, [x, y, z] mm in its
/// frame)] (optional), "collision": bool (optional: links from the URDF's collision shapes),
/// "meshes": [(mesh file name as the URDF spells it, n x 3 vertices in the file's units)]
/// (optional: the collision meshes read)}`
pub fn urdf_hand(d: &Bound<'_, PyAny>) -> Conv<UrdfHand> {
    let d = convert::dict(d, "hand")?;
    let robot = match item(d, "tree") {
        Some(t) => tree::robot(&t)?,
        None => urdf::parse(&need(d, "urdf")?.extract::<String>().map_err(|_| FieldError::new("urdf", "not a string"))?)?,
    };
    let palm: String = need(d, "palm")?.extract().map_err(|_| FieldError::new("palm", "not a string"))?;
    let tips = item(d, "tips").map(|v| v.extract::<Vec<String>>().map_err(|_| FieldError::new("tips", "a list of link names"))).transpose()?;
    let motors = item(d, "motors")
        .map(|v| v.extract::<Vec<(String, Vec<(String, f64)>)>>().map_err(|_| FieldError::new("motors", "a list of (name, [(joint, weight), ...])")))
        .transpose()?
        .map(|m| m.into_iter().map(|(name, weights)| MotorSpec { name, weights }).collect());
    let fixed = item(d, "fixed")
        .map(|v| v.extract::<Vec<(String, f64)>>().map_err(|_| FieldError::new("fixed", "a list of (joint, value)")))
        .transpose()?
        .unwrap_or_default();
    let base = item(d, "base").map(|v| matrix4(&v, "base")).transpose()?;
    let mut origins = Vec::new();
    for (joint, m) in item(d, "origins")
        .map(|v| v.extract::<Vec<(String, Bound<'_, PyAny>)>>().map_err(|_| FieldError::new("origins", "a list of (joint, matrix)")))
        .transpose()?
        .unwrap_or_default()
    {
        let at = |e: FieldError| e.at(Item::Named("joint", joint.clone()));
        let m = convert::matrix(&m, "origins").map_err(at)?;
        let rows = match (m.rows, m.cols) {
            (3, 4) => [&m.data[..], &[0.0, 0.0, 0.0, 1.0]].concat(),
            (4, 4) => m.data,
            (r, c) => return Err(at(FieldError::new("origins", format!("its origin matrix is {}x{}, expected 4x4 or 3x4", r, c)))),
        };
        origins.push((joint, Matrix4::from_row_slice(&rows)));
    }
    let mut tables = Vec::new();
    for t in item(d, "tables")
        .map(|v| v.extract::<Vec<(String, String, Bound<'_, PyAny>)>>().map_err(|_| FieldError::new("couplings", "a list of (joint, motor, segments)")))
        .transpose()?
        .unwrap_or_default()
    {
        let m = convert::matrix_cols(&t.2, "couplings", 4, "xmin, xmax, slope, b").map_err(|e| e.at(Item::Named("joint", t.0.clone())))?;
        let segments = (0..m.rows).map(|r| Segment { xmin: m.at(r, 0), xmax: m.at(r, 1), slope: m.at(r, 2), b: m.at(r, 3) }).collect();
        tables.push((t.0, t.1, segments));
    }
    let wrist = item(d, "wrist").map(|v| v.extract::<bool>().map_err(|_| FieldError::new("wrist", "true or false"))).transpose()?.unwrap_or(false);
    let radius = item(d, "radius").map(|v| v.extract::<f64>().map_err(|_| FieldError::new("link_radius", "a number"))).transpose()?.unwrap_or(0.0);
    let radii = item(d, "radii")
        .map(|v| v.extract::<Vec<(String, f64)>>().map_err(|_| FieldError::new("link_radius", "a list of (tip link, radius)")))
        .transpose()?
        .unwrap_or_default();
    let tip_points = item(d, "tip_points")
        .map(|v| v.extract::<Vec<(String, [f64; 3])>>().map_err(|_| FieldError::new("tip", "a list of (tip link, [x, y, z])")))
        .transpose()?
        .unwrap_or_default();
    let collision =
        item(d, "collision").map(|v| v.extract::<bool>().map_err(|_| FieldError::new("link_geometry", "true or false"))).transpose()?.unwrap_or(false);
    let mut meshes = Vec::new();
    for (file, v) in item(d, "meshes")
        .map(|v| v.extract::<Vec<(String, Bound<'_, PyAny>)>>().map_err(|_| FieldError::new("link_geometry", "a list of (mesh file, vertices)")))
        .transpose()?
        .unwrap_or_default()
    {
        let m = convert::matrix_cols(&v, "link_geometry", 3, "x, y, z").map_err(|e| e.at(Item::Named("mesh", file.clone())))?;
        meshes.push((file, (0..m.rows).map(|r| [m.at(r, 0), m.at(r, 1), m.at(r, 2)]).collect()));
    }
    let mut h = urdf::tree_hand(&robot, &UrdfSpec { palm, tips, motors, fixed, base, origins, tables, wrist, radius, radii, tip_points, collision, meshes })?;
    let p = three(d, "palm_origin", [0.0; 3])?;
    h.hand = h.hand.with_palm_origin(Vector3::from(p))?;
    Ok(h)
}

/// What a hand is (for `pgr hand show` and the checks of a hand file): joints, fingers, motors,
/// limits, S, q and the finger points at `motors` (default zeros); a URDF hand also its link
/// names, parents and world frames.
#[pyfunction]
#[pyo3(signature = (hand, motors = None))]
fn hand_info<'py>(py: Python<'py>, hand: &Bound<'py, PyAny>, motors: Option<Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let (h, urdf) = if is_tree(hand) {
            let u = urdf_hand(hand).map_err(located(py, Input::Hand))?;
            (u.hand.clone(), Some(u))
        } else {
            (convert::hand(hand).map_err(located(py, Input::Hand))?, None)
        };
        let m = match &motors {
            Some(v) => vector(v, "motors").map_err(located(py, Input::Options))?,
            None => vec![0.0; h.n_motors],
        };
        if m.len() != h.n_motors || m.iter().any(|v| !v.is_finite()) {
            return Err(input_error(
                py,
                FieldError::new("motors", format!("{} finite motor values for a hand of {} motors", m.len(), h.n_motors)).of(Input::Options),
            ));
        }
        let d = PyDict::new(py);
        let posed = h.posed(&m);
        d.set_item("n_motors", h.n_motors)?;
        d.set_item("joint_angles", PyArray1::from_vec(py, h.joint_angles(&m)))?;
        d.set_item("synergy", matrix_array(py, &h.synergy(&m))?)?;
        d.set_item("origins", (0..h.n_fingers()).map(|f| PyArray2::from_owned_array(py, points_rows(&posed.origins(f)))).collect::<Vec<_>>())?;
        d.set_item("within_limits", h.within_limits(&m))?;
        match (&h.fingers, &urdf) {
            (Fingers::Tree(t), Some(u)) => {
                d.set_item("kind", "urdf")?;
                // with the virtual wrist, joint 0 is the wrist and the tree's joints follow
                let w = t.wrist as usize;
                let pre = |v: &str| -> Vec<String> {
                    if t.wrist {
                        vec![v.to_string()]
                    } else {
                        Vec::new()
                    }
                };
                let lim = |v: f64, l: &[f64]| -> Vec<f64> { (0..w).map(|_| v).chain(l.iter().copied()).collect() };
                d.set_item("joints", [pre("wrist"), t.names.clone()].concat())?;
                d.set_item("joint_kinds", [pre("revolute"), u.kinds.iter().map(|k| k.to_string()).collect()].concat())?;
                d.set_item("mimic", (0..w).map(|_| None).chain(u.mimic.iter().cloned()).collect::<Vec<_>>())?;
                d.set_item("lower", PyArray1::from_vec(py, lim(f64::NEG_INFINITY, &t.lower)))?;
                d.set_item("upper", PyArray1::from_vec(py, lim(f64::INFINITY, &t.upper)))?;
                d.set_item("motors", u.motor_names.clone())?;
                d.set_item("has_geometry", u.has_geometry)?;
                d.set_item("ignored_meshes", u.ignored_meshes.clone())?;
                d.set_item("collision_parts", t.parts.iter().map(|f| f.iter().map(|l| l.len()).collect::<Vec<_>>()).collect::<Vec<_>>())?;
                d.set_item("link_shapes", link_shapes(py, t, &m)?)?;
                d.set_item("link_radius", t.radius.clone())?;
                // fingers whose last link has no length at rest (no frame after the last joint)
                let q0 = vec![0.0; t.coupling.len()];
                let short: Vec<String> = t
                    .chains
                    .iter()
                    .filter(|c| t.tree.pose(c, &q0).segments().last().is_some_and(|(a, b)| (b - a).norm() < 1e-9))
                    .map(|c| t.tree.links[c.tip].clone())
                    .collect();
                d.set_item("zero_length_tips", short)?;
                let finger_joints: Vec<Vec<usize>> =
                    t.chains.iter().map(|c| c.path.iter().filter_map(|&k| t.tree.joints[k].column.map(|j| j + w)).collect()).collect();
                d.set_item("finger_joints", finger_joints)?;
                let finger_links: Vec<Vec<String>> = t
                    .chains
                    .iter()
                    .map(|c| c.path.iter().filter(|&&k| t.tree.joints[k].column.is_some()).map(|&k| t.tree.links[t.tree.joints[k].child].clone()).collect())
                    .collect();
                d.set_item("finger_links", finger_links)?;
                d.set_item("tips", t.chains.iter().map(|c| t.tree.links[c.tip].clone()).collect::<Vec<_>>())?;
                d.set_item("links", t.tree.links.clone())?;
                let mut parents = vec![-1i64; t.tree.links.len()];
                for j in &t.tree.joints {
                    parents[j.child] = j.parent as i64;
                }
                d.set_item("link_parents", parents)?;
                let frames = t.tree.frames(&t.angles(&m));
                let arr = numpy::ndarray::Array3::from_shape_fn((frames.len(), 4, 4), |(l, r, c)| frames[l][(r, c)]);
                d.set_item("link_frames", numpy::PyArray3::from_owned_array(py, arr))?;
            }
            _ => {
                d.set_item("kind", "dh")?;
                let nq = h.nq();
                let names: Vec<String> = (0..nq)
                    .map(|j| if h.joint_finger[j] == 0 { "wrist".to_string() } else { format!("finger {} joint {}", h.joint_finger[j], h.joint_index[j]) })
                    .collect();
                d.set_item("joints", names)?;
                d.set_item("joint_kinds", vec!["revolute"; nq])?;
                d.set_item("mimic", vec![None::<(String, f64, f64)>; nq])?;
                d.set_item("lower", PyArray1::from_vec(py, vec![f64::NEG_INFINITY; nq]))?;
                d.set_item("upper", PyArray1::from_vec(py, vec![f64::INFINITY; nq]))?;
                let finger_joints: Vec<Vec<usize>> = (1..=h.n_fingers() as i64).map(|f| (0..nq).filter(|&j| h.joint_finger[j] == f).collect()).collect();
                d.set_item("finger_joints", finger_joints)?;
            }
        }
        Ok(d)
    })
}

/// One posed collision part of `hand_info`'s "link_shapes".
type PosedShape<'py> = (usize, usize, &'static str, Vec<f64>, Bound<'py, PyArray2<f64>>, Option<Bound<'py, PyArray2<f64>>>);

/// Every collision part at motor angles `m`: (finger, link from 1, kind, sizes (mm: a box's
/// half edges, a cylinder's or capsule's radius and half length, a sphere's radius), its pose in
/// the world (4x4; cylinder and capsule axis on local z), a hull's vertices in that pose's frame).
fn link_shapes<'py>(py: Python<'py>, t: &crate::hand::TreeModel, m: &[f64]) -> PyResult<Vec<PosedShape<'py>>> {
    use crate::geometry::LinkShape;
    let frames = t.tree.frames(&t.angles(m));
    let mut out = Vec::new();
    for (f, links) in t.parts.iter().enumerate() {
        for (l, parts) in links.iter().enumerate() {
            for (link, origin, shape) in parts {
                let w = frames[*link] * origin;
                let pose = PyArray2::from_owned_array(py, numpy::ndarray::Array2::from_shape_fn((4, 4), |(r, c)| w[(r, c)]));
                let (kind, sizes, hull) = match shape {
                    LinkShape::Box { half } => ("box", half.to_vec(), None),
                    LinkShape::Cylinder { radius, half_length } => ("cylinder", vec![*radius, *half_length], None),
                    LinkShape::Capsule { radius, half_length } => ("capsule", vec![*radius, *half_length], None),
                    LinkShape::Sphere { radius } => ("sphere", vec![*radius], None),
                    LinkShape::Hull(h) => {
                        let p = h.0.points();
                        ("hull", Vec::new(), Some(PyArray2::from_owned_array(py, numpy::ndarray::Array2::from_shape_fn((p.len(), 3), |(r, c)| p[r][c]))))
                    }
                };
                out.push((f, l + 1, kind, sizes, pose, hull));
            }
        }
    }
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(hand_info, m)?)?;
    Ok(())
}
