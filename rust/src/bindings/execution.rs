//! Hands at work: link points and the hand Jacobian (SynGrasp import), grasp execution
//! (`execute_grasps`), grasps given by their contacts (`contact_grasps`) and the pose grid
//! (`posegrid`). Every grasp these produce has passed [`Grasp::new`], the validator of
//! `pgr evaluate`, so what they write `evaluate` accepts.

use super::arrays::{matrix_array, points_rows};
use super::convert::{self, int_vector, matrix_cols, vector};
use super::errors::{input_error, located};
use super::options;
use super::run::{guarded, run_interruptible};
use crate::control::Control;
use crate::error::{FieldError, Input};
use crate::execution::{self, Execution, Label};
use crate::grasp::{Array2, Grasp, GraspParts, DEFAULT_FMAX, DEFAULT_FMIN, DEFAULT_MU};
use crate::kinematics;
use crate::load::load_grasp;
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

/// Validate produced grasp parts with `evaluate`'s validator: a bound (mu, fmin, fmax) is an
/// option of the call, anything else belongs to `input`.
fn validated(py: Python<'_>, parts: &GraspParts, input: Input) -> PyResult<()> {
    match Grasp::new(parts.clone()) {
        Ok(_) => Ok(()),
        Err(e) if ["mu", "fmin", "fmax"].contains(&e.field.as_str()) => Err(input_error(py, e.of(Input::Options))),
        Err(e) => Err(input_error(py, e.of(input))),
    }
}

#[pyfunction]
fn link_points<'py>(
    py: Python<'py>,
    bases: Vec<Bound<'py, PyAny>>,
    dh: Vec<Bound<'py, PyAny>>,
    finger: &Bound<'py, PyAny>,
    link: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guarded(|| {
        let inner = || -> Result<Vec<Vector3<f64>>, FieldError> {
            let fs = convert::fingers(&bases, &dh)?;
            let (f, l, a) = (int_vector(finger, "finger")?, int_vector(link, "link")?, vector(alpha, "alpha")?);
            if f.len() != l.len() || f.len() != a.len() {
                return Err(FieldError::new("finger", "finger, link and alpha need the same length"));
            }
            (0..f.len()).map(|i| kinematics::link_point(&fs, f[i], l[i], a[i], i)).collect()
        };
        let points = inner().map_err(located(py, Input::Hand))?;
        Ok(PyArray2::from_owned_array(py, points_rows(&points)))
    })
}

#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn hand_jacobian<'py>(
    py: Python<'py>,
    bases: Vec<Bound<'py, PyAny>>,
    dh: Vec<Bound<'py, PyAny>>,
    joint_finger: &Bound<'py, PyAny>,
    joint_index: &Bound<'py, PyAny>,
    points: &Bound<'py, PyAny>,
    finger: &Bound<'py, PyAny>,
    link: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guarded(|| {
        let inner = || -> Result<Array2, FieldError> {
            let fs = convert::fingers(&bases, &dh)?;
            let p = matrix_cols(points, "points", 3, "nc x 3")?;
            let pts: Vec<Vector3<f64>> = (0..p.rows).map(|i| Vector3::new(p.at(i, 0), p.at(i, 1), p.at(i, 2))).collect();
            kinematics::hand_jacobian(
                &fs,
                &int_vector(joint_finger, "joint_finger")?,
                &int_vector(joint_index, "joint_index")?,
                &pts,
                &int_vector(finger, "finger")?,
                &int_vector(link, "link")?,
            )
        };
        let j = inner().map_err(located(py, Input::Hand))?;
        matrix_array(py, &j)
    })
}

/// The keys shared by executed and contact grasps: points, normals, center, finger, link, alpha,
/// motors, and (when there is a grasp) its jacobian and synergy.
#[allow(clippy::too_many_arguments)]
fn grasp_dict<'py>(
    py: Python<'py>,
    points: &[Vector3<f64>],
    normals: &[Vector3<f64>],
    center: &[f64],
    labels: &[Label],
    motors: &[f64],
    parts: Option<&GraspParts>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("points", PyArray2::from_owned_array(py, points_rows(points)))?;
    d.set_item("normals", PyArray2::from_owned_array(py, points_rows(normals)))?;
    d.set_item("center", PyArray1::from_slice(py, center))?;
    d.set_item("finger", PyArray1::from_iter(py, labels.iter().map(|l| l.finger)))?;
    d.set_item("link", PyArray1::from_iter(py, labels.iter().map(|l| l.link)))?;
    d.set_item("alpha", PyArray1::from_iter(py, labels.iter().map(|l| l.alpha)))?;
    d.set_item("motors", PyArray1::from_slice(py, motors))?;
    if let Some(g) = parts {
        d.set_item("jacobian", matrix_array(py, &g.jacobian)?)?;
        d.set_item("synergy", matrix_array(py, &g.synergy)?)?;
        if let Some(w) = &g.wrench {
            d.set_item("wrench", PyArray1::from_slice(py, w))?;
        }
    }
    Ok(d)
}

/// Close the hand on each object; one dict per object: the grasp fields of `pgr evaluate`
/// (`points`, `normals`, `center`, `jacobian`, `synergy`, `finger`, `link`, `alpha`) plus
/// `motors`, `rounds`, `rotation` (the object's 3x3 orientation) and `origins` (per finger, its
/// joint origins at the final pose). A grasp
/// without contacts has empty `points` and no `jacobian`/`synergy`.
#[pyfunction]
#[pyo3(signature = (hand, objects, closing = None, mu = DEFAULT_MU, fmin = DEFAULT_FMIN, fmax = DEFAULT_FMAX, *, weight = None, threads = 0, progress = None))]
#[allow(clippy::too_many_arguments)]
fn execute_grasps<'py>(
    py: Python<'py>,
    hand: &Bound<'py, PyAny>,
    objects: Vec<Bound<'py, PyAny>>,
    closing: Option<Bound<'py, PyAny>>,
    mu: f64,
    fmin: f64,
    fmax: f64,
    weight: Option<Bound<'py, PyAny>>,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    guarded(|| {
        let h = super::hands::hand(hand).map_err(located(py, Input::Hand))?;
        let weight = options::weight(weight.as_ref()).map_err(located(py, Input::Options))?;
        let c = convert::closing(closing.as_ref(), h.n_motors).map_err(located(py, Input::Closing))?;
        execution::check_start(&h, &c).map_err(located(py, Input::Closing))?;
        let threads = crate::control::thread_count(threads).map_err(located(py, Input::Options))?;
        let mut meshes = convert::Meshes::default();
        let objs = objects
            .iter()
            .enumerate()
            .map(|(i, o)| convert::object(o, &mut meshes).and_then(|o| execution::check_detection(&c, &o).map(|_| o)).map_err(located(py, Input::Object(i))))
            .collect::<PyResult<Vec<_>>>()?;
        let control = Control::per_item();
        control.add_total(objs.len() as u64);
        type Run = (Execution, Option<GraspParts>);
        let runs: Option<Vec<Run>> = run_interruptible(py, threads, &control, progress.as_ref(), |control| {
            objs.par_iter()
                .with_max_len(1)
                .map(|o| {
                    let e = execution::execute(&h, o, &c, control)?;
                    let g = execution::grasp_parts(&h, o, &e, mu, fmin, fmax).ok().map(|mut g| {
                        load_grasp(&mut g, &weight, o);
                        g
                    });
                    control.add_done(1);
                    Some((e, g))
                })
                .collect()
        })?;
        let runs = runs.ok_or_else(|| PyKeyboardInterrupt::new_err("interrupted"))?;
        let mut out = Vec::with_capacity(runs.len());
        for (i, ((e, g), o)) in runs.into_iter().zip(&objs).enumerate() {
            if let Some(g) = &g {
                validated(py, g, Input::Object(i))?;
            }
            let center: Vec<f64> = o.center.iter().copied().collect();
            let d = grasp_dict(py, &e.points, &e.normals, &center, &e.labels, &e.motors, g.as_ref())?;
            d.set_item("rounds", e.rounds)?;
            d.set_item("status", e.status.describe())?;
            d.set_item("joints", PyArray1::from_slice(py, &e.joints))?;
            let r = &o.rot;
            d.set_item("rotation", PyArray2::from_owned_array(py, numpy::ndarray::Array2::from_shape_fn((3, 3), |(i, j)| r[(i, j)])))?;
            let posed = h.posed(&e.motors);
            let origins: Vec<_> = (0..h.n_fingers()).map(|f| PyArray2::from_owned_array(py, points_rows(&posed.origins(f)))).collect();
            d.set_item("origins", origins)?;
            out.push(d);
        }
        Ok(out)
    })
}

/// Grasps given by their contacts (SPEC §11): `grasps` = [{"contacts": nc x 3 (finger, link,
/// alpha), "center": 3 (optional), "normals": nc x 3 (optional)}], the hand at `motors`.
#[pyfunction]
#[pyo3(signature = (hand, motors, grasps, mu = DEFAULT_MU, fmin = DEFAULT_FMIN, fmax = DEFAULT_FMAX))]
fn contact_grasps<'py>(
    py: Python<'py>,
    hand: &Bound<'py, PyAny>,
    motors: &Bound<'py, PyAny>,
    grasps: Vec<Bound<'py, PyAny>>,
    mu: f64,
    fmin: f64,
    fmax: f64,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    guarded(|| {
        let h = super::hands::hand(hand).map_err(located(py, Input::Hand))?;
        let m = vector(motors, "motors").map_err(located(py, Input::Options))?;
        let mut out = Vec::with_capacity(grasps.len());
        for (i, g) in grasps.iter().enumerate() {
            let input = Input::Grasp(i);
            let cg = convert::contact_grasp(g, &m).map_err(located(py, input))?;
            let (parts, points, labels) = execution::contact_grasp_parts(&h, &cg, mu, fmin, fmax).map_err(located(py, input))?;
            validated(py, &parts, input)?;
            let n = &parts.normals;
            let normals: Vec<Vector3<f64>> = (0..n.rows).map(|r| Vector3::new(n.at(r, 0), n.at(r, 1), n.at(r, 2))).collect();
            out.push(grasp_dict(py, &points, &normals, &parts.center, &labels, &cg.motors, Some(&parts))?);
        }
        Ok(out)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(link_points, m)?)?;
    m.add_function(wrap_pyfunction!(hand_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(execute_grasps, m)?)?;
    m.add_function(wrap_pyfunction!(contact_grasps, m)?)?;
    Ok(())
}
