//! Python objects → crate types. Only type and shape conversion happens here; what a value
//! must satisfy is checked by the core's constructors and `validate()` methods.

use crate::error::{FieldError, Item};
use crate::execution::{Closing, ContactGrasp, Detection, Label, SlowDown};
use crate::grasp::{Array2, GraspParts};
use crate::hand::{Coupling, FingerModel, Hand, Segment};
use crate::kinematics::Finger;
use crate::objects::{Object, Shape};
use crate::posevar::{Method, Variation};
use crate::states::Heuristic;
use nalgebra::{Matrix4, Vector3};
use numpy::{PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub type Conv<T> = Result<T, FieldError>;

/// A float array of any shape, in logical (row-major) order, with its shape.
fn float_array(obj: &Bound<'_, PyAny>, field: &str) -> Conv<(Vec<f64>, Vec<usize>)> {
    let arr: PyReadonlyArrayDyn<'_, f64> = match obj.extract() {
        Ok(a) => a,
        Err(_) => {
            let np = obj.py().import("numpy").map_err(|_| FieldError::new(field, "numpy is not importable"))?;
            let conv =
                np.call_method1("asarray", (obj, "float64")).map_err(|_| FieldError::new(field, "not a numeric array (ragged or non-numeric entries?)"))?;
            conv.extract().map_err(|_| FieldError::new(field, "not a numeric array"))?
        }
    };
    let view = arr.as_array();
    Ok((view.iter().copied().collect(), arr.shape().to_vec()))
}

pub fn matrix(obj: &Bound<'_, PyAny>, field: &str) -> Conv<Array2> {
    let (data, shape) = float_array(obj, field)?;
    match shape.len() {
        2 => Ok(Array2::new(data, shape[0], shape[1])),
        _ if data.is_empty() => Ok(Array2::new(data, 0, 0)),
        _ => Err(FieldError::new(field, format!("expected a 2-D array, got shape {:?}", shape))),
    }
}

/// A matrix of `cols` columns (an empty one of any shape is 0 x cols).
pub fn matrix_cols(obj: &Bound<'_, PyAny>, field: &str, cols: usize, what: &str) -> Conv<Array2> {
    let m = matrix(obj, field)?;
    if m.data.is_empty() {
        return Ok(Array2::new(Vec::new(), 0, cols));
    }
    if m.cols != cols {
        return Err(FieldError::new(field, format!("{} columns, expected {} ({})", m.cols, cols, what)));
    }
    Ok(m)
}

pub fn vector(obj: &Bound<'_, PyAny>, field: &str) -> Conv<Vec<f64>> {
    let (data, shape) = float_array(obj, field)?;
    if shape.len() > 1 {
        return Err(FieldError::new(field, format!("expected a 1-D array, got shape {:?}", shape)));
    }
    Ok(data)
}

pub fn int_vector(obj: &Bound<'_, PyAny>, field: &str) -> Conv<Vec<i64>> {
    let (data, _) = float_array(obj, field)?;
    data.iter()
        .map(|&v| if v.fract() == 0.0 && v.is_finite() { Ok(v as i64) } else { Err(FieldError::new(field, format!("{} is not an integer", v))) })
        .collect()
}

fn vectors3(m: &Array2) -> Vec<Vector3<f64>> {
    (0..m.rows).map(|r| Vector3::new(m.at(r, 0), m.at(r, 1), m.at(r, 2))).collect()
}

pub fn matrix4(obj: &Bound<'_, PyAny>, field: &str) -> Conv<Matrix4<f64>> {
    let m = matrix(obj, field)?;
    if (m.rows, m.cols) != (4, 4) {
        return Err(FieldError::new(field, format!("{}x{}, expected 4x4", m.rows, m.cols)));
    }
    Ok(Matrix4::from_row_slice(&m.data))
}

/// A dict (or the error naming `what`).
pub fn dict<'a, 'py>(d: &'a Bound<'py, PyAny>, what: &str) -> Conv<&'a Bound<'py, PyDict>> {
    d.downcast::<PyDict>().map_err(|_| FieldError::new(what, "must be a dict"))
}

/// `d[k]` unless missing or None.
pub fn item<'py>(d: &Bound<'py, PyDict>, k: &str) -> Option<Bound<'py, PyAny>> {
    d.get_item(k).ok().flatten().filter(|v| !v.is_none())
}

pub fn need<'py>(d: &Bound<'py, PyDict>, k: &str) -> Conv<Bound<'py, PyAny>> {
    item(d, k).ok_or_else(|| FieldError::new(k, "missing"))
}

/// `d[k]` converted, or `default` when missing.
pub fn num<T: for<'py> FromPyObject<'py>>(d: &Bound<'_, PyDict>, k: &str, default: T) -> Conv<T> {
    match item(d, k) {
        None => Ok(default),
        Some(v) => v.extract::<T>().map_err(|_| FieldError::new(k, "wrong type")),
    }
}

fn list<'py>(obj: &Bound<'py, PyAny>, field: &str) -> Conv<Vec<Bound<'py, PyAny>>> {
    obj.extract().map_err(|_| FieldError::new(field, "not a list"))
}

/// `s.field = d["field"]` for each listed field present in the dict.
macro_rules! override_fields {
    ($d:expr, $s:expr, $($f:ident),*) => { $( $s.$f = num($d, stringify!($f), $s.$f)?; )* };
}

/// A grasp dict (see `_core.pyi`: GraspDict) → its raw parts.
pub fn grasp_parts(d: &Bound<'_, PyAny>) -> Conv<GraspParts> {
    let d = dict(d, "grasp")?;
    let scalar = |k: &str| -> Conv<f64> { need(d, k)?.extract::<f64>().map_err(|_| FieldError::new(k, "not a number")) };
    Ok(GraspParts {
        points: matrix(&need(d, "points")?, "points")?,
        normals: matrix(&need(d, "normals")?, "normals")?,
        center: vector(&need(d, "center")?, "center")?,
        jacobian: matrix(&need(d, "jacobian")?, "jacobian")?,
        synergy: matrix(&need(d, "synergy")?, "synergy")?,
        kq: item(d, "kq").map(|v| matrix(&v, "kq")).transpose()?,
        kz: item(d, "kz").map(|v| matrix(&v, "kz")).transpose()?,
        kc: item(d, "kc").map(|v| vector(&v, "kc")).transpose()?,
        wrench: item(d, "wrench").map(|v| vector(&v, "wrench")).transpose()?,
        mu: scalar("mu")?,
        fmin: scalar("fmin")?,
        fmax: scalar("fmax")?,
    })
}

/// Per finger: base (4x4) and DH table (n x 4), as `_core.hand_jacobian` takes them.
pub fn fingers(bases: &[Bound<'_, PyAny>], dh: &[Bound<'_, PyAny>]) -> Conv<Vec<Finger>> {
    if bases.len() != dh.len() {
        return Err(FieldError::new("bases", format!("{} bases for {} DH tables", bases.len(), dh.len())));
    }
    let mut out = Vec::with_capacity(bases.len());
    for (f, (b, d)) in bases.iter().zip(dh).enumerate() {
        let base = matrix4(b, "bases").map_err(|e| e.at(Item::Finger(f + 1)))?;
        let d = matrix_cols(d, "dh", 4, "alpha, a, theta, d").map_err(|e| e.at(Item::Finger(f + 1)))?;
        out.push(Finger { base, dh: (0..d.rows).map(|r| [d.at(r, 0), d.at(r, 1), d.at(r, 2), d.at(r, 3)]).collect() });
    }
    Ok(out)
}

/// `{"n_motors": int, "palm_origin": [x, y, z] (optional), "fingers": [{"base": 4x4, "dh": n x 4
/// (alpha, a, theta0, d), "motor": [n ints, 0-based], "segments": [n arrays k x 4 (xmin, xmax,
/// slope, b)], "linear" (optional): [n entries, None or [offset, slope per motor]]}]}`
pub fn hand(d: &Bound<'_, PyAny>) -> Conv<Hand> {
    let d = dict(d, "hand")?;
    let n_motors: usize = num(d, "n_motors", 0)?;
    let mut fingers = Vec::new();
    for (f, fd) in list(&need(d, "fingers")?, "fingers")?.iter().enumerate() {
        let at = Item::Finger(f + 1);
        let fd = dict(fd, "fingers").map_err(|e| e.at(at.clone()))?;
        let finger = || -> Conv<FingerModel> {
            let base = matrix4(&need(fd, "base")?, "base")?;
            let dh = matrix_cols(&need(fd, "dh")?, "dh", 4, "alpha, a, theta0, d")?;
            let motors = int_vector(&need(fd, "motor")?, "motor")?;
            let segs = list(&need(fd, "segments")?, "segments")?;
            // optional, per joint: None, or [offset, slope_1 .. slope_n_motors] of a linear coupling
            let linear = match item(fd, "linear") {
                Some(v) => list(&v, "linear")?,
                None => Vec::new(),
            };
            if motors.len() != dh.rows || segs.len() != dh.rows || (!linear.is_empty() && linear.len() != dh.rows) {
                return Err(FieldError::new("coupling", "one motor and one segment table per DH row"));
            }
            let mut coupling = Vec::new();
            for (j, (m, s)) in motors.iter().zip(&segs).enumerate() {
                let joint = Item::Joint { finger: f + 1, joint: j + 1 };
                if let Some(lin) = linear.get(j).filter(|v| !v.is_none()) {
                    let v = vector(lin, "linear").map_err(|e| e.at(joint.clone()))?;
                    let Some((offset, slopes)) = v.split_first() else {
                        return Err(FieldError::new("linear", "empty").at(joint));
                    };
                    coupling.push(Coupling::Linear { offset: *offset, slopes: slopes.to_vec() });
                    continue;
                }
                let t = matrix_cols(s, "segments", 4, "xmin, xmax, slope, b").map_err(|e| e.at(joint.clone()))?;
                let motor = usize::try_from(*m).map_err(|_| FieldError::new("motor", format!("{} < 0", m)).at(joint))?;
                let segments = (0..t.rows).map(|r| Segment { xmin: t.at(r, 0), xmax: t.at(r, 1), slope: t.at(r, 2), b: t.at(r, 3) }).collect();
                coupling.push(Coupling::Piecewise { motor, segments });
            }
            Ok(FingerModel { base, dh: (0..dh.rows).map(|r| [dh.at(r, 0), dh.at(r, 1), dh.at(r, 2), dh.at(r, 3)]).collect(), coupling })
        };
        fingers.push(finger().map_err(|e| if e.item.is_none() { e.at(at) } else { e })?);
    }
    let p = three(d, "palm_origin", [0.0; 3])?;
    Hand::new(fingers, n_motors)?.with_palm_origin(Vector3::from(p))
}

/// `{"type": "cube", "dims": [a, b, c]}`, `{"type": "sphere", "radius": r}`,
/// `{"type": "cylinder", "radius": r, "height": h}`, `{"type": "capsule", "radius": r, "length": l}`, `{"type": "mesh", "vertices": n x 3 (mm),
/// "faces": m x 3 (vertex indices)}`
pub fn shape(d: &Bound<'_, PyDict>) -> Conv<Shape> {
    shape_with(d, &mut Meshes::default())
}

/// The meshes built so far in one call, by the Python objects of their vertices and faces: the
/// poses of one mesh object share its arrays, so its BVH is built once.
#[derive(Default)]
pub struct Meshes(Vec<(usize, usize, std::sync::Arc<crate::mesh::Mesh>)>);

/// [`shape`], a mesh taken from `meshes` when its arrays were seen before.
pub fn shape_with(d: &Bound<'_, PyDict>, meshes: &mut Meshes) -> Conv<Shape> {
    let kind: String = need(d, "type")?.extract().map_err(|_| FieldError::new("type", "not a string"))?;
    let size = |k: &str| -> Conv<f64> { need(d, k)?.extract().map_err(|_| FieldError::new(k, "not a number")) };
    let shape = match kind.as_str() {
        "cube" => {
            let v = vector(&need(d, "dims")?, "dims")?;
            let dims: [f64; 3] = v.try_into().map_err(|_| FieldError::new("dims", "three edge lengths"))?;
            Shape::Cube { dims }
        }
        "sphere" => Shape::Sphere { radius: size("radius")? },
        "cylinder" => Shape::Cylinder { radius: size("radius")?, height: size("height")? },
        "capsule" => Shape::Capsule { radius: size("radius")?, length: size("length")? },
        "mesh" => {
            let key = (need(d, "vertices")?.as_ptr() as usize, need(d, "faces")?.as_ptr() as usize);
            if let Some((_, _, m)) = meshes.0.iter().find(|(v, f, _)| (*v, *f) == key) {
                return Ok(Shape::Mesh(m.clone()));
            }
            let v = matrix_cols(&need(d, "vertices")?, "vertices", 3, "n x 3, mm")?;
            let f = matrix_cols(&need(d, "faces")?, "faces", 3, "m x 3 vertex indices")?;
            let faces = (0..f.rows)
                .map(|r| {
                    let t = [f.at(r, 0), f.at(r, 1), f.at(r, 2)];
                    if t.iter().all(|x| *x >= 0.0 && x.fract() == 0.0 && *x < u32::MAX as f64) {
                        Ok(t.map(|x| x as u32))
                    } else {
                        Err(FieldError::new("faces", format!("triangle {}: {:?} are not vertex indices", r + 1, t)))
                    }
                })
                .collect::<Conv<Vec<_>>>()?;
            let vertices = (0..v.rows).map(|r| [v.at(r, 0), v.at(r, 1), v.at(r, 2)]).collect();
            let mesh = std::sync::Arc::new(crate::mesh::Mesh::new(vertices, faces)?);
            meshes.0.push((key.0, key.1, mesh.clone()));
            Shape::Mesh(mesh)
        }
        k => return Err(FieldError::new("type", format!("unknown object type '{}' ({})", k, Shape::KINDS.join(", ")))),
    };
    shape.validate()?;
    Ok(shape)
}

pub fn three(d: &Bound<'_, PyDict>, k: &str, default: [f64; 3]) -> Conv<[f64; 3]> {
    match item(d, k) {
        None => Ok(default),
        Some(v) => vector(&v, k)?.try_into().map_err(|_| FieldError::new(k, "three numbers")),
    }
}

/// A shape dict plus `"center"` and `"rpy"` (rad) or `"matrix"` (4x4 pose).
pub fn object(d: &Bound<'_, PyAny>, meshes: &mut Meshes) -> Conv<Object> {
    let d = dict(d, "object")?;
    let shape = shape_with(d, meshes)?;
    let o = match item(d, "matrix") {
        Some(m) => Object::from_matrix(shape, &matrix4(&m, "matrix")?),
        None => Object::new(shape, three(d, "center", [0.0; 3])?, three(d, "rpy", [0.0; 3])?),
    };
    o.validate()?;
    Ok(o)
}

/// Closing options of a hand of `n_motors` motors; missing keys keep the defaults of the
/// detection (surface unless `detection` is "reference": SPEC §8's, quirks on).
pub fn closing(d: Option<&Bound<'_, PyAny>>, n_motors: usize) -> Conv<Closing> {
    let mut c = Closing::default();
    if d.is_some_and(|d| d.downcast::<PyDict>().is_ok_and(|d| item(d, "detection").is_some_and(|v| v.extract::<String>().is_ok_and(|s| s == "reference")))) {
        c = Closing::reference();
    }
    if let Some(d) = d.filter(|d| !d.is_none()) {
        let d = dict(d, "closing")?;
        c.start = item(d, "start").map(|v| vector(&v, "start")).transpose()?;
        override_fields!(d, c, step, stop_step, max_motor, restart_step, max_rounds, reference_quirks, palm, tolerance, merge_distance);
        if let Some(v) = item(d, "detection") {
            let name: String = v.extract().map_err(|_| FieldError::new("detection", "not a string"))?;
            let names: Vec<_> = Detection::ALL.iter().map(|d| d.name()).collect();
            c.detection =
                Detection::parse(&name).ok_or_else(|| FieldError::new("detection", format!("unknown detection '{}' ({})", name, names.join(", "))))?;
        }
        if let Some(v) = item(d, "direction") {
            c.direction = vector(&v, "direction")?;
        }
        if let Some(v) = item(d, "slow_down") {
            let t = matrix_cols(&v, "slow_down", 3, "motor, above, step")?;
            c.slow_down = (0..t.rows)
                .map(|r| {
                    let m = t.at(r, 0);
                    if !(m >= 0.0 && m.fract() == 0.0 && m < usize::MAX as f64) {
                        return Err(FieldError::new("slow_down", format!("motor {} is not a motor index", m)).at(Item::Entry(r + 1)));
                    }
                    Ok(SlowDown { motor: m as usize, above: t.at(r, 1), step: t.at(r, 2) })
                })
                .collect::<Conv<_>>()?;
        }
    }
    c.validate(n_motors)?;
    Ok(c)
}

pub fn variation(d: Option<&Bound<'_, PyAny>>) -> Conv<Variation> {
    let mut v = Variation::default();
    if let Some(d) = d.filter(|d| !d.is_none()) {
        let d = dict(d, "variation")?;
        if let Some(m) = item(d, "method") {
            let m: String = m.extract().map_err(|_| FieldError::new("method", "not a string"))?;
            let names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
            v.method = Method::parse(&m).ok_or_else(|| FieldError::new("method", format!("unknown method '{}' ({})", m, names.join(", "))))?;
        }
        override_fields!(d, v, pos_step, rot_step, kmax, window_pos_half, window_pos_step, window_rot_half, window_rot_step, psi, precision, palm_lift);
    }
    v.validate()?;
    Ok(v)
}

/// One contact grasp `{"contacts": nc x 3 (finger, link, alpha), "center": 3 (optional),
/// "normals": nc x 3 (optional)}` with the hand at `motors`.
pub fn contact_grasp(g: &Bound<'_, PyAny>, motors: &[f64]) -> Conv<ContactGrasp> {
    let d = dict(g, "grasp")?;
    let c = matrix_cols(&need(d, "contacts")?, "contacts", 3, "finger, link, alpha")?;
    let labels = (0..c.rows)
        .map(|r| {
            let (f, l) = (c.at(r, 0), c.at(r, 1));
            if f.fract() != 0.0 || l.fract() != 0.0 || !f.is_finite() || !l.is_finite() {
                return Err(FieldError::new("contacts", "finger and link must be integers").at(Item::Contact(r + 1)));
            }
            Ok(Label { finger: f as i64, link: l as i64, alpha: c.at(r, 2) })
        })
        .collect::<Conv<Vec<_>>>()?;
    let center = item(d, "center").map(|v| vector(&v, "center")).transpose()?;
    let center = match center {
        Some(v) => {
            let c: [f64; 3] = v.try_into().map_err(|_| FieldError::new("center", "expected 3 coordinates"))?;
            Some(Vector3::from(c))
        }
        None => None,
    };
    let normals = item(d, "normals").map(|v| matrix_cols(&v, "normals", 3, "nc x 3")).transpose()?.map(|n| vectors3(&n));
    let link_points = item(d, "link_points")
        .map(|v| {
            v.extract::<Vec<(usize, String, [f64; 3])>>()
                .map_err(|_| FieldError::new("contacts", "link points: a list of (contact index, link name, [x, y, z])"))
        })
        .transpose()?
        .unwrap_or_default()
        .into_iter()
        .map(|(i, n, p)| (i, n, Vector3::from(p)))
        .collect();
    Ok(ContactGrasp { motors: motors.to_vec(), labels, center, normals, link_points })
}

/// A heuristic name.
pub fn heuristic(s: &str) -> Conv<Heuristic> {
    let names: Vec<_> = Heuristic::ALL.iter().map(|h| h.name()).collect();
    Heuristic::parse(s).ok_or_else(|| FieldError::new("heuristic", format!("unknown heuristic '{}' ({})", s, names.join(", "))))
}
