//! The pyo3 layer: converts Python objects to the crate's types and back, releases the GIL
//! for the numerical work, relays progress and Ctrl-C, and turns every failure (a panic
//! included) into a Python exception. No numerical logic lives here.

use crate::grasp::{Array2, Grasp, GraspError, GraspParts};
use crate::kinematics::{self, Finger};
use crate::objective::{Objective, Solver};
use crate::quasistatic::{Forces, Model, StateTwoFrame};
use crate::search::{self, BatchError, Control, Eval, Scratch, Settings};
use crate::states::{states_string, CombinationSet, Heuristic, COUNT_OVERFLOW};
use nalgebra::{Matrix4, Vector3};
use numpy::{PyArray1, PyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::Ordering;
use std::sync::{mpsc, Mutex};
use std::time::Duration;

pyo3::create_exception!(_core, GraspInputError, PyValueError, "A grasp field is invalid: args = (index, field, message).");
pyo3::create_exception!(
    _core,
    CombinationLimitError,
    PyValueError,
    "An enumeration is larger than max_combinations: args = (index, heuristic, count, limit)."
);

fn grasp_err(py: Python<'_>, index: usize, e: GraspError) -> PyErr {
    let err = GraspInputError::new_err((index, e.field.clone(), e.message.clone()));
    let v = err.value(py);
    let _ = v.setattr("index", index);
    let _ = v.setattr("field", e.field);
    let _ = v.setattr("message", e.message);
    err
}

pyo3::create_exception!(_core, InternalError, PyRuntimeError, "A bug inside pgr's core (a caught panic); please report it.");

fn internal_error(msg: &str) -> PyErr {
    InternalError::new_err(format!("internal error in pgr's core (please report): {}", msg))
}

/// Run `f`, turning a panic into a RuntimeError. Every `#[pyfunction]` runs inside it.
fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|p| Err(internal_error(&search::panic_message(p.as_ref()))))
}

/// Contact counts beyond this are refused by the set functions (their cursors hold nc states).
const MAX_CONTACTS: usize = 1 << 16;

/// The grasp-independent set of a heuristic (not h1), for the set functions.
fn fixed_set(heuristic: &str, nc: usize, kg: usize) -> PyResult<CombinationSet> {
    let h = self::heuristic(heuristic)?;
    if nc > MAX_CONTACTS {
        return Err(PyValueError::new_err(format!("nc = {} contacts is more than {} are supported", nc, MAX_CONTACTS)));
    }
    CombinationSet::for_heuristic(h, nc, kg).ok_or_else(|| PyValueError::new_err("the h1 set depends on the grasp (its PCR optimum)"))
}

/// Fault injection for the tests of the failure path: `PGR_INJECT_PANIC=<k>` makes every
/// search of the k-th grasp of an `evaluate` call panic inside the core.
fn injected_panic() -> Option<usize> {
    std::env::var("PGR_INJECT_PANIC").ok().and_then(|v| v.trim().parse().ok())
}

/// A float array of any shape, in logical (row-major) order, with its shape.
fn float_array(obj: &Bound<'_, PyAny>, field: &str) -> Result<(Vec<f64>, Vec<usize>), GraspError> {
    let arr: PyReadonlyArrayDyn<'_, f64> = match obj.extract() {
        Ok(a) => a,
        Err(_) => {
            let np = obj.py().import("numpy").map_err(|_| GraspError::new(field, "numpy is not importable"))?;
            let conv = np
                .call_method1("asarray", (obj, "float64"))
                .map_err(|_| GraspError::new(field, "not a numeric array (ragged or non-numeric entries?)"))?;
            conv.extract().map_err(|_| GraspError::new(field, "not a numeric array"))?
        }
    };
    let view = arr.as_array();
    Ok((view.iter().copied().collect(), arr.shape().to_vec()))
}

fn matrix(obj: &Bound<'_, PyAny>, field: &str) -> Result<Array2, GraspError> {
    let (data, shape) = float_array(obj, field)?;
    match shape.len() {
        2 => Ok(Array2::new(data, shape[0], shape[1])),
        _ if data.is_empty() => Ok(Array2::new(data, 0, 0)),
        _ => Err(GraspError::new(field, format!("expected a 2-D array, got shape {:?}", shape))),
    }
}

fn vector(obj: &Bound<'_, PyAny>, field: &str) -> Result<Vec<f64>, GraspError> {
    let (data, shape) = float_array(obj, field)?;
    if shape.len() > 1 {
        return Err(GraspError::new(field, format!("expected a 1-D array, got shape {:?}", shape)));
    }
    Ok(data)
}

fn int_vector(obj: &Bound<'_, PyAny>, field: &str) -> Result<Vec<i64>, GraspError> {
    let (data, _) = float_array(obj, field)?;
    data.iter()
        .map(|&v| if v.fract() == 0.0 && v.is_finite() { Ok(v as i64) } else { Err(GraspError::new(field, format!("{} is not an integer", v))) })
        .collect()
}

fn grasp_from_dict(d: &Bound<'_, PyAny>) -> Result<(Grasp, Vec<String>), GraspError> {
    let d = d.downcast::<PyDict>().map_err(|_| GraspError::new("grasp", "a grasp must be a dict"))?;
    let get = |k: &str| -> Option<Bound<'_, PyAny>> { d.get_item(k).ok().flatten().filter(|v| !v.is_none()) };
    let req = |k: &str| get(k).ok_or_else(|| GraspError::new(k, "missing"));
    let scalar = |k: &str| -> Result<f64, GraspError> {
        req(k)?.extract::<f64>().map_err(|_| GraspError::new(k, "not a number"))
    };
    let parts = GraspParts {
        points: matrix(&req("points")?, "points")?,
        normals: matrix(&req("normals")?, "normals")?,
        center: vector(&req("center")?, "center")?,
        jacobian: matrix(&req("jacobian")?, "jacobian")?,
        synergy: matrix(&req("synergy")?, "synergy")?,
        kq: get("kq").map(|v| matrix(&v, "kq")).transpose()?,
        kz: get("kz").map(|v| matrix(&v, "kz")).transpose()?,
        kc: get("kc").map(|v| vector(&v, "kc")).transpose()?,
        wrench: get("wrench").map(|v| vector(&v, "wrench")).transpose()?,
        mu: scalar("mu")?,
        fmin: scalar("fmin")?,
        fmax: scalar("fmax")?,
    };
    Grasp::new(parts)
}

fn parse_states(states: &str, nc: usize) -> PyResult<Vec<u8>> {
    let v: Vec<u8> = states.bytes().map(|b| b.wrapping_sub(b'0')).collect();
    if v.len() != nc || v.iter().any(|&s| !(1..=3).contains(&s)) {
        return Err(PyValueError::new_err(format!("states '{}' must be {} digits from 1 to 3", states, nc)));
    }
    Ok(v)
}

fn heuristic(s: &str) -> PyResult<Heuristic> {
    Heuristic::parse(s).ok_or_else(|| PyValueError::new_err(format!("unknown heuristic '{}' (bf, h1, h2, h3, h4)", s)))
}

fn settings(objective: &str, compat: bool, kg: usize, solver: &str) -> PyResult<Settings> {
    let objective =
        Objective::parse(objective).ok_or_else(|| PyValueError::new_err(format!("unknown objective '{}' (syngrasp, margin)", objective)))?;
    let solver = Solver::parse(solver).ok_or_else(|| PyValueError::new_err(format!("unknown solver '{}' (newton, clarabel)", solver)))?;
    if kg == 0 {
        return Err(PyValueError::new_err("kg must be at least 1"));
    }
    Ok(Settings { objective, solver, frame: if compat { StateTwoFrame::SyngraspZ } else { StateTwoFrame::Normal }, kg })
}

#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION") // cannot panic
}

#[pyfunction]
fn check_grasp(py: Python<'_>, grasp: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    guarded(|| grasp_from_dict(grasp).map(|(_, w)| w).map_err(|e| grasp_err(py, 0, e)))
}

#[pyfunction]
#[pyo3(signature = (heuristic, nc, kg = 3))]
fn count_combinations(heuristic: &str, nc: usize, kg: usize) -> PyResult<u64> {
    guarded(|| Ok(fixed_set(heuristic, nc, kg)?.count()))
}

#[pyfunction]
#[pyo3(signature = (heuristic, nc, kg = 3, start = 0, limit = 100_000))]
fn list_combinations(heuristic: &str, nc: usize, kg: usize, start: u64, limit: u64) -> PyResult<Vec<String>> {
    guarded(|| {
        let set = fixed_set(heuristic, nc, kg)?;
        if set.count() == COUNT_OVERFLOW {
            return Err(PyValueError::new_err(format!("the {} set of {} contacts has more than 2^64 combinations", heuristic, nc)));
        }
        let mut out = Vec::new();
        if start >= set.count() {
            return Ok(out);
        }
        let mut cur = set.cursor(start);
        let end = start.saturating_add(limit).min(set.count());
        for k in start..end {
            if k > start {
                cur.advance();
            }
            out.push(states_string(cur.states()));
        }
        Ok(out)
    })
}

#[pyfunction]
#[pyo3(signature = (grasp, states, objective = "syngrasp", compat = false, solver = "newton"))]
fn combination_quality(
    py: Python<'_>,
    grasp: &Bound<'_, PyAny>,
    states: &str,
    objective: &str,
    compat: bool,
    solver: &str,
) -> PyResult<Option<f64>> {
    guarded(|| {
        let (g, _) = grasp_from_dict(grasp).map_err(|e| grasp_err(py, 0, e))?;
        let st = settings(objective, compat, 3, solver)?;
        let s = parse_states(states, g.nc)?;
        let model = Model::new(&g, st.frame);
        let mut scratch = Scratch::new(&model);
        Ok(match search::evaluate_combination(&model, &s, &st, &mut scratch) {
            Eval::Value(v) => Some(v),
            _ => None,
        })
    })
}

type Basis<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

#[pyfunction]
#[pyo3(signature = (grasp, states, compat = false))]
fn combination_basis<'py>(py: Python<'py>, grasp: &Bound<'py, PyAny>, states: &str, compat: bool) -> PyResult<Option<Basis<'py>>> {
    guarded(|| {
        let (g, _) = grasp_from_dict(grasp).map_err(|e| grasp_err(py, 0, e))?;
        let st = settings("syngrasp", compat, 3, "newton")?;
        let s = parse_states(states, g.nc)?;
        let model = Model::new(&g, st.frame);
        let mut scratch = Scratch::new(&model);
        if scratch.forces.forces(&model, &s) != Forces::Ready {
            return Ok(None);
        }
        let map = scratch.forces.force_map();
        let e = numpy::ndarray::Array2::from_shape_fn((map.m, map.r), |(i, c)| map.e(i, c));
        Ok(Some((PyArray1::from_slice(py, map.lam0), PyArray2::from_owned_array(py, e))))
    })
}

#[pyfunction]
#[pyo3(signature = (grasps, heuristics, objective = "syngrasp", compat = false, kg = 3, solver = "newton", threads = 0, max_combinations = 20_000_000, progress = None))]
#[allow(clippy::too_many_arguments)]
fn evaluate<'py>(
    py: Python<'py>,
    grasps: Vec<Bound<'py, PyAny>>,
    heuristics: Vec<String>,
    objective: &str,
    compat: bool,
    kg: usize,
    solver: &str,
    threads: usize,
    max_combinations: u64,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let st = settings(objective, compat, kg, solver)?;
        let hs: Vec<Heuristic> = heuristics.iter().map(|h| heuristic(h)).collect::<PyResult<_>>()?;
        if hs.is_empty() {
            return Err(PyValueError::new_err("no heuristic given"));
        }
        let mut gs = Vec::with_capacity(grasps.len());
        for (i, g) in grasps.iter().enumerate() {
            let (g, _) = grasp_from_dict(g).map_err(|e| grasp_err(py, i, e))?;
            gs.push(g);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start worker threads: {}", e)))?;
        let control = Control { inject_panic: injected_panic(), ..Control::default() };
        let (tx, rx) = mpsc::channel();
        let rx = Mutex::new(rx);
        let result = std::thread::scope(|scope| -> PyResult<Vec<search::Row>> {
            let (gs, hs, control) = (&gs, &hs, &control);
            scope.spawn(move || {
                let r = catch_unwind(AssertUnwindSafe(|| pool.install(|| search::evaluate_batch(gs, hs, &st, max_combinations, control))));
                let _ = tx.send(r);
            });
            loop {
                let got = py.detach(|| match rx.lock() {
                    Ok(r) => r.recv_timeout(Duration::from_millis(100)),
                    Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
                });
                let got = match got {
                    Ok(r) => Some(r),
                    Err(mpsc::RecvTimeoutError::Timeout) => None,
                    Err(mpsc::RecvTimeoutError::Disconnected) => return Err(PyRuntimeError::new_err("the worker thread vanished")),
                };
                let stop = |e: PyErr| {
                    control.cancel.store(true, Ordering::Relaxed);
                    // wait for the workers to stop (they check every few milliseconds)
                    py.detach(|| {
                        if let Ok(r) = rx.lock() {
                            let _ = r.recv();
                        }
                    });
                    e
                };
                if let Some(r) = got {
                    if let Some(cb) = &progress {
                        let d = control.done.load(Ordering::Relaxed);
                        cb.call1((d, control.total.load(Ordering::Relaxed))).map_err(stop)?;
                    }
                    return match r {
                        Ok(Ok(rows)) => Ok(rows),
                        Ok(Err(BatchError::Limit { index, heuristic, count, limit })) => {
                            let err = CombinationLimitError::new_err((index, heuristic.name(), count, limit));
                            let v = err.value(py);
                            let _ = v.setattr("index", index);
                            let _ = v.setattr("heuristic", heuristic.name());
                            let _ = v.setattr("count", count);
                            let _ = v.setattr("limit", limit);
                            Err(err)
                        }
                        Ok(Err(BatchError::Cancelled)) => Err(PyKeyboardInterrupt::new_err("interrupted")),
                        Err(p) => Err(internal_error(&format!("a worker panicked: {}", search::panic_message(p.as_ref())))),
                    };
                }
                py.check_signals().map_err(stop)?;
                if let Some(cb) = &progress {
                    cb.call1((control.done.load(Ordering::Relaxed), control.total.load(Ordering::Relaxed))).map_err(stop)?;
                }
            }
        })?;
        let out = PyDict::new(py);
        out.set_item("grasp_index", PyArray1::from_iter(py, result.iter().map(|r| r.grasp_index as i64)))?;
        out.set_item("heuristic", result.iter().map(|r| r.heuristic.name()).collect::<Vec<_>>())?;
        out.set_item("pgr", PyArray1::from_iter(py, result.iter().map(|r| r.pgr)))?;
        out.set_item("pcr", PyArray1::from_iter(py, result.iter().map(|r| r.pcr)))?;
        out.set_item("best_states", result.iter().map(|r| r.best_states.clone()).collect::<Vec<_>>())?;
        out.set_item("n_contacts", PyArray1::from_iter(py, result.iter().map(|r| r.n_contacts as i64)))?;
        out.set_item("n_combinations", PyArray1::from_iter(py, result.iter().map(|r| r.n_combinations as i64)))?;
        out.set_item("n_admissible", PyArray1::from_iter(py, result.iter().map(|r| r.n_admissible as i64)))?;
        out.set_item("n_failed", PyArray1::from_iter(py, result.iter().map(|r| r.n_failed as i64)))?;
        out.set_item("seconds", PyArray1::from_iter(py, result.iter().map(|r| r.seconds)))?;
        out.set_item("error", result.iter().map(|r| r.error.clone()).collect::<Vec<_>>())?;
        Ok(out)
    })
}

fn fingers(bases: &[Bound<'_, PyAny>], dh: &[Bound<'_, PyAny>]) -> Result<Vec<Finger>, GraspError> {
    if bases.len() != dh.len() {
        return Err(GraspError::new("bases", format!("{} bases for {} DH tables", bases.len(), dh.len())));
    }
    let mut out = Vec::with_capacity(bases.len());
    for (f, (b, d)) in bases.iter().zip(dh).enumerate() {
        let b = matrix(b, "bases")?;
        if b.rows != 4 || b.cols != 4 {
            return Err(GraspError::new("bases", format!("base of finger {} is {}x{}, expected 4x4", f + 1, b.rows, b.cols)));
        }
        let d = matrix(d, "dh")?;
        if d.cols != 4 {
            return Err(GraspError::new("dh", format!("DH table of finger {} has {} columns, expected 4", f + 1, d.cols)));
        }
        if b.data.iter().chain(&d.data).any(|v| !v.is_finite()) {
            return Err(GraspError::new("dh", format!("finger {} has non-finite entries", f + 1)));
        }
        out.push(Finger {
            base: Matrix4::from_row_slice(&b.data),
            dh: (0..d.rows).map(|r| [d.at(r, 0), d.at(r, 1), d.at(r, 2), d.at(r, 3)]).collect(),
        });
    }
    Ok(out)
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
        let inner = || -> Result<Vec<f64>, GraspError> {
            let fs = fingers(&bases, &dh)?;
            let (f, l, a) = (int_vector(finger, "finger")?, int_vector(link, "link")?, vector(alpha, "alpha")?);
            if f.len() != l.len() || f.len() != a.len() {
                return Err(GraspError::new("finger", "finger, link and alpha need the same length"));
            }
            let mut out = Vec::with_capacity(3 * f.len());
            for i in 0..f.len() {
                out.extend(kinematics::link_point(&fs, f[i], l[i], a[i], i)?.iter());
            }
            Ok(out)
        };
        let data = inner().map_err(|e| grasp_err(py, 0, e))?;
        let n = data.len() / 3;
        let arr = numpy::ndarray::Array2::from_shape_vec((n, 3), data).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(PyArray2::from_owned_array(py, arr))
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
        let inner = || -> Result<Array2, GraspError> {
            let fs = fingers(&bases, &dh)?;
            let p = matrix(points, "points")?;
            if p.cols != 3 && !p.data.is_empty() {
                return Err(GraspError::new("points", format!("shape {}x{}, expected nc x 3", p.rows, p.cols)));
            }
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
        let j = inner().map_err(|e| grasp_err(py, 0, e))?;
        let arr = numpy::ndarray::Array2::from_shape_vec((j.rows, j.cols), j.data).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(PyArray2::from_owned_array(py, arr))
    })
}

/// Panics are caught and reported as exceptions or `error` values; the default hook would also
/// print them to stderr (breaking the one-line error contract), so it only runs when
/// `PGR_DEBUG` is set.
fn quiet_panics() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::env::var_os("PGR_DEBUG").is_some() {
            default(info);
        }
    }));
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    quiet_panics();
    m.add("GraspInputError", m.py().get_type::<GraspInputError>())?;
    m.add("CombinationLimitError", m.py().get_type::<CombinationLimitError>())?;
    m.add("InternalError", m.py().get_type::<InternalError>())?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(check_grasp, m)?)?;
    m.add_function(wrap_pyfunction!(count_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(list_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(combination_quality, m)?)?;
    m.add_function(wrap_pyfunction!(combination_basis, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(link_points, m)?)?;
    m.add_function(wrap_pyfunction!(hand_jacobian, m)?)?;
    register_issue3(m)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Grasp execution and the pose-variation grid (issue 3): hand / object / option dicts → crate
// types, and the results back. Kept together so that merges stay easy.

use crate::execution::{self, Closing, SlowDown};
use crate::hand::{Coupling, FingerModel, Hand, Segment};
use crate::objects::{Object, Shape};
use crate::posevar::{Method, Study, Variation};

fn dict<'a, 'py>(d: &'a Bound<'py, PyAny>, what: &str) -> Result<&'a Bound<'py, PyDict>, GraspError> {
    d.downcast::<PyDict>().map_err(|_| GraspError::new(what, "must be a dict"))
}

fn item<'py>(d: &Bound<'py, PyDict>, k: &str) -> Option<Bound<'py, PyAny>> {
    d.get_item(k).ok().flatten().filter(|v| !v.is_none())
}

fn need<'py>(d: &Bound<'py, PyDict>, k: &str) -> Result<Bound<'py, PyAny>, GraspError> {
    item(d, k).ok_or_else(|| GraspError::new(k, "missing"))
}

fn num<T: for<'py> FromPyObject<'py>>(d: &Bound<'_, PyDict>, k: &str, default: T) -> Result<T, GraspError> {
    match item(d, k) {
        None => Ok(default),
        Some(v) => v.extract::<T>().map_err(|_| GraspError::new(k, "wrong type")),
    }
}

/// `{"n_motors": int, "palm_origin": [x, y, z] (optional), "fingers": [{"base": 4x4, "dh": n x 4 (alpha, a, theta0, d),
/// "motor": [n ints, 0-based], "segments": [n arrays k x 4 (xmin, xmax, slope, b)],
/// "linear" (optional): [n entries, None or [offset, slope per motor]]}]}`
fn hand_from_dict(d: &Bound<'_, PyAny>) -> Result<Hand, GraspError> {
    let d = dict(d, "hand")?;
    let n_motors: usize = num(d, "n_motors", 0)?;
    let mut fingers = Vec::new();
    for (f, fd) in need(d, "fingers")?.try_iter().map_err(|_| GraspError::new("fingers", "not a list"))?.enumerate() {
        let fd = fd.map_err(|_| GraspError::new("fingers", "not a list"))?;
        let fd = dict(&fd, "fingers")?;
        let base = matrix(&need(fd, "base")?, "base")?;
        if (base.rows, base.cols) != (4, 4) {
            return Err(GraspError::new("base", format!("finger {}: {}x{}, expected 4x4", f + 1, base.rows, base.cols)));
        }
        let dh = matrix(&need(fd, "dh")?, "dh")?;
        if dh.cols != 4 {
            return Err(GraspError::new("dh", format!("finger {}: {} columns, expected 4", f + 1, dh.cols)));
        }
        let motors = int_vector(&need(fd, "motor")?, "motor")?;
        let segs: Vec<Bound<'_, PyAny>> = need(fd, "segments")?.extract().map_err(|_| GraspError::new("segments", "not a list"))?;
        // optional, per joint: None, or [offset, slope_1 .. slope_n_motors] of a linear coupling
        let linear: Vec<Bound<'_, PyAny>> = match item(fd, "linear") {
            Some(v) => v.extract().map_err(|_| GraspError::new("linear", "not a list"))?,
            None => Vec::new(),
        };
        if motors.len() != dh.rows || segs.len() != dh.rows || (!linear.is_empty() && linear.len() != dh.rows) {
            return Err(GraspError::new("coupling", format!("finger {}: one motor and one segment table per DH row", f + 1)));
        }
        let mut coupling = Vec::new();
        for (j, (m, s)) in motors.iter().zip(&segs).enumerate() {
            if let Some(lin) = linear.get(j).filter(|v| !v.is_none()) {
                let v = vector(lin, "linear")?;
                if v.is_empty() {
                    return Err(GraspError::new("linear", format!("finger {} joint {}: empty", f + 1, j + 1)));
                }
                coupling.push(Coupling::Linear { offset: v[0], slopes: v[1..].to_vec() });
                continue;
            }
            let t = matrix(s, "segments")?;
            if t.cols != 4 && !t.data.is_empty() {
                return Err(GraspError::new("segments", format!("finger {}: {} columns, expected 4", f + 1, t.cols)));
            }
            if *m < 0 {
                return Err(GraspError::new("motor", format!("finger {}: motor {} < 0", f + 1, m)));
            }
            let segments = (0..t.rows).map(|r| Segment { xmin: t.at(r, 0), xmax: t.at(r, 1), slope: t.at(r, 2), b: t.at(r, 3) }).collect();
            coupling.push(Coupling::Piecewise { motor: *m as usize, segments });
        }
        fingers.push(FingerModel {
            base: Matrix4::from_row_slice(&base.data),
            dh: (0..dh.rows).map(|r| [dh.at(r, 0), dh.at(r, 1), dh.at(r, 2), dh.at(r, 3)]).collect(),
            coupling,
        });
    }
    let mut hand = Hand::new(fingers, n_motors)?;
    let p = three(d, "palm_origin", [0.0; 3])?;
    hand.palm_origin = Vector3::new(p[0], p[1], p[2]);
    Ok(hand)
}

/// `{"type": "cube", "dims": [a, b, c]}`, `{"type": "sphere", "radius": r}`,
/// `{"type": "cylinder", "radius": r, "height": h}`
fn shape_from_dict(d: &Bound<'_, PyDict>) -> Result<Shape, GraspError> {
    let kind: String = need(d, "type")?.extract().map_err(|_| GraspError::new("type", "not a string"))?;
    let pos = |k: &str| -> Result<f64, GraspError> {
        let v: f64 = need(d, k)?.extract().map_err(|_| GraspError::new(k, "not a number"))?;
        if v > 0.0 && v.is_finite() { Ok(v) } else { Err(GraspError::new(k, format!("{} (must be > 0)", v))) }
    };
    match kind.as_str() {
        "cube" => {
            let v = vector(&need(d, "dims")?, "dims")?;
            if v.len() != 3 || v.iter().any(|x| !(*x > 0.0 && x.is_finite())) {
                return Err(GraspError::new("dims", "three edge lengths > 0"));
            }
            Ok(Shape::Cube { dims: [v[0], v[1], v[2]] })
        }
        "sphere" => Ok(Shape::Sphere { radius: pos("radius")? }),
        "cylinder" => Ok(Shape::Cylinder { radius: pos("radius")?, height: pos("height")? }),
        k => Err(GraspError::new("type", format!("unknown object type '{}' (cube, sphere, cylinder)", k))),
    }
}

fn three(d: &Bound<'_, PyDict>, k: &str, default: [f64; 3]) -> Result<[f64; 3], GraspError> {
    match item(d, k) {
        None => Ok(default),
        Some(v) => {
            let v = vector(&v, k)?;
            if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                return Err(GraspError::new(k, "three finite numbers"));
            }
            Ok([v[0], v[1], v[2]])
        }
    }
}

/// A shape dict plus `"center"` and `"rpy"` (rad) or `"matrix"` (4x4 pose).
fn object_from_dict(d: &Bound<'_, PyAny>) -> Result<Object, GraspError> {
    let d = dict(d, "object")?;
    let shape = shape_from_dict(d)?;
    if let Some(m) = item(d, "matrix") {
        let m = matrix(&m, "matrix")?;
        if (m.rows, m.cols) != (4, 4) {
            return Err(GraspError::new("matrix", "expected 4x4"));
        }
        return Ok(Object::from_matrix(shape, &Matrix4::from_row_slice(&m.data)));
    }
    Ok(Object::new(shape, three(d, "center", [0.0; 3])?, three(d, "rpy", [0.0; 3])?))
}

/// `s.field = d["field"]` for each listed field present in the dict.
macro_rules! override_fields {
    ($d:expr, $s:expr, $($f:ident),*) => { $( $s.$f = num($d, stringify!($f), $s.$f)?; )* };
}

/// Closing options; missing keys keep the reference defaults.
fn closing_from_dict(d: Option<&Bound<'_, PyAny>>) -> Result<Closing, GraspError> {
    let mut c = Closing::default();
    let Some(d) = d.filter(|d| !d.is_none()) else { return Ok(c) };
    let d = dict(d, "closing")?;
    c.start = item(d, "start").map(|v| vector(&v, "start")).transpose()?;
    override_fields!(d, c, step, stop_step, max_motor, restart_step, max_rounds, quirk_previous_pose, palm);
    if let Some(v) = item(d, "slow_down") {
        let t = matrix(&v, "slow_down")?;
        if t.cols != 3 && !t.data.is_empty() {
            return Err(GraspError::new("slow_down", "rows of (motor, above, step)"));
        }
        c.slow_down = (0..t.rows).map(|r| SlowDown { motor: t.at(r, 0) as usize, above: t.at(r, 1), step: t.at(r, 2) }).collect();
    }
    if !(c.step > 0.0 && c.stop_step > 0.0 && c.restart_step > 0.0) {
        return Err(GraspError::new("step", "steps must be > 0"));
    }
    Ok(c)
}

fn variation_from_dict(d: Option<&Bound<'_, PyAny>>) -> Result<Variation, GraspError> {
    let mut v = Variation::default();
    let Some(d) = d.filter(|d| !d.is_none()) else { return Ok(v) };
    let d = dict(d, "variation")?;
    if let Some(m) = item(d, "method") {
        let m: String = m.extract().map_err(|_| GraspError::new("method", "not a string"))?;
        v.method = Method::parse(&m).ok_or_else(|| GraspError::new("method", format!("unknown method '{}' (symmetric, window, per_side)", m)))?;
    }
    override_fields!(d, v, pos_step, rot_step, kmax, window_pos_half, window_pos_step, window_rot_half, window_rot_step, psi, precision, palm_lift);
    let steps = [v.pos_step, v.rot_step, v.window_pos_half, v.window_pos_step, v.window_rot_half, v.window_rot_step];
    if steps.iter().any(|s| !(*s > 0.0 && s.is_finite())) || v.kmax == 0 || !v.psi.is_finite() {
        return Err(GraspError::new("variation", "steps and half-widths must be > 0, kmax >= 1, psi finite"));
    }
    Ok(v)
}

fn rows3(v: &[Vector3<f64>]) -> numpy::ndarray::Array2<f64> {
    numpy::ndarray::Array2::from_shape_fn((v.len(), 3), |(i, k)| v[i][k])
}

/// Close the hand on each object; one dict per object: the grasp fields of `pgr evaluate`
/// (`points`, `normals`, `center`, `jacobian`, `synergy`, `finger`, `link`, `alpha`) plus
/// `motors`, `rounds` and `origins` (per finger, its joint origins at the final pose). A grasp
/// without contacts has empty `points` and no `jacobian`/`synergy`.
#[pyfunction]
#[pyo3(signature = (hand, objects, closing = None, mu = 0.8, fmin = 1.0, fmax = 30.0))]
fn execute_grasps<'py>(
    py: Python<'py>,
    hand: &Bound<'py, PyAny>,
    objects: Vec<Bound<'py, PyAny>>,
    closing: Option<Bound<'py, PyAny>>,
    mu: f64,
    fmin: f64,
    fmax: f64,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    guarded(|| {
        let h = hand_from_dict(hand).map_err(|e| grasp_err(py, 0, e))?;
        let c = closing_from_dict(closing.as_ref()).map_err(|e| grasp_err(py, 0, e))?;
        let mut objs = Vec::with_capacity(objects.len());
        for (i, o) in objects.iter().enumerate() {
            objs.push(object_from_dict(o).map_err(|e| grasp_err(py, i, e))?);
        }
        let runs: Vec<(execution::Execution, Option<GraspParts>)> = py.detach(|| {
            use rayon::prelude::*;
            objs.par_iter()
                .map(|o| {
                    let e = execution::execute(&h, o, &c);
                    let g = execution::grasp_parts(&h, o, &e, mu, fmin, fmax).ok();
                    (e, g)
                })
                .collect()
        });
        let mut out = Vec::with_capacity(runs.len());
        for ((e, g), o) in runs.into_iter().zip(&objs) {
            let d = grasp_dict(py, &e.points, &e.normals, o.center.iter().copied(), &e.labels, &e.motors, g.as_ref())?;
            d.set_item("rounds", e.rounds)?;
            let origins: Vec<_> = h.fingers_at(&e.motors).iter().map(|f| PyArray2::from_owned_array(py, rows3(&f.origins()))).collect();
            d.set_item("origins", origins)?;
            out.push(d);
        }
        Ok(out)
    })
}

/// The keys shared by executed and contact grasps: points, normals, center, finger, link, alpha,
/// motors, and (when there is a grasp) its jacobian and synergy.
#[allow(clippy::too_many_arguments)]
fn grasp_dict<'py>(
    py: Python<'py>,
    points: &[Vector3<f64>],
    normals: &[Vector3<f64>],
    center: impl Iterator<Item = f64>,
    labels: &[execution::Label],
    motors: &[f64],
    parts: Option<&GraspParts>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("points", PyArray2::from_owned_array(py, rows3(points)))?;
    d.set_item("normals", PyArray2::from_owned_array(py, rows3(normals)))?;
    d.set_item("center", PyArray1::from_iter(py, center))?;
    d.set_item("finger", PyArray1::from_iter(py, labels.iter().map(|l| l.finger)))?;
    d.set_item("link", PyArray1::from_iter(py, labels.iter().map(|l| l.link)))?;
    d.set_item("alpha", PyArray1::from_iter(py, labels.iter().map(|l| l.alpha)))?;
    d.set_item("motors", PyArray1::from_slice(py, motors))?;
    if let Some(g) = parts {
        let to2 = |a: &Array2| {
            numpy::ndarray::Array2::from_shape_vec((a.rows, a.cols), a.data.clone()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
        };
        d.set_item("jacobian", PyArray2::from_owned_array(py, to2(&g.jacobian)?))?;
        d.set_item("synergy", PyArray2::from_owned_array(py, to2(&g.synergy)?))?;
    }
    Ok(d)
}

/// Grasps given by their contacts (SPEC §11): `grasps` = [{"contacts": nc x 3 (finger, link,
/// alpha), "center": 3 (optional), "normals": nc x 3 (optional)}], the hand at `motors`.
#[pyfunction]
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
        let h = hand_from_dict(hand).map_err(|e| grasp_err(py, 0, e))?;
        let m = vector(motors, "motors").map_err(|e| grasp_err(py, 0, e))?;
        let mut out = Vec::with_capacity(grasps.len());
        for (i, g) in grasps.iter().enumerate() {
            let parse = || -> Result<execution::ContactGrasp, GraspError> {
                let d = dict(g, "grasp")?;
                let c = matrix(&need(d, "contacts")?, "contacts")?;
                if c.cols != 3 && !c.data.is_empty() {
                    return Err(GraspError::new("contacts", format!("{} columns, expected 3 (finger, link, alpha)", c.cols)));
                }
                let labels = (0..c.rows)
                    .map(|r| {
                        let (f, l) = (c.at(r, 0), c.at(r, 1));
                        if f.fract() != 0.0 || l.fract() != 0.0 {
                            return Err(GraspError::new("contacts", format!("contact {}: finger and link must be integers", r + 1)));
                        }
                        Ok(execution::Label { finger: f as i64, link: l as i64, alpha: c.at(r, 2) })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                let center = item(d, "center").map(|v| vector(&v, "center")).transpose()?;
                let center = match center {
                    Some(v) if v.len() != 3 => return Err(GraspError::new("center", "expected 3 coordinates")),
                    Some(v) => Some(Vector3::new(v[0], v[1], v[2])),
                    None => None,
                };
                let normals = item(d, "normals").map(|v| matrix(&v, "normals")).transpose()?;
                let normals = match normals {
                    Some(n) if n.cols != 3 => return Err(GraspError::new("normals", "expected nc x 3")),
                    Some(n) => Some((0..n.rows).map(|r| Vector3::new(n.at(r, 0), n.at(r, 1), n.at(r, 2))).collect()),
                    None => None,
                };
                Ok(execution::ContactGrasp { motors: m.clone(), labels, center, normals })
            };
            let cg = parse().map_err(|e| grasp_err(py, i, e))?;
            let (parts, points) = execution::contact_grasp_parts(&h, &cg, mu, fmin, fmax).map_err(|e| grasp_err(py, i, e))?;
            let normals: Vec<Vector3<f64>> = (0..parts.normals.rows).map(|r| Vector3::new(parts.normals.at(r, 0), parts.normals.at(r, 1), parts.normals.at(r, 2))).collect();
            out.push(grasp_dict(py, &points, &normals, parts.center.iter().copied(), &cg.labels, &cg.motors, Some(&parts))?);
        }
        Ok(out)
    })
}

/// The pose-variation grid: one entry per column of the GRID table (see `_core.pyi`).
#[pyfunction]
#[pyo3(signature = (hand, object, centers, closing = None, variation = None, heuristic = "bf", objective = "syngrasp",
                    compat = false, kg = 3, solver = "newton", mu = 0.8, fmin = 1.0, fmax = 30.0, threads = 0, progress = None))]
#[allow(clippy::too_many_arguments)]
fn posegrid<'py>(
    py: Python<'py>,
    hand: &Bound<'py, PyAny>,
    object: &Bound<'py, PyAny>,
    centers: &Bound<'py, PyAny>,
    closing: Option<Bound<'py, PyAny>>,
    variation: Option<Bound<'py, PyAny>>,
    heuristic: &str,
    objective: &str,
    compat: bool,
    kg: usize,
    solver: &str,
    mu: f64,
    fmin: f64,
    fmax: f64,
    threads: usize,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let settings = settings(objective, compat, kg, solver)?;
        let h = self::heuristic(heuristic)?;
        let study = guarded(|| {
            let e = |e| grasp_err(py, 0, e);
            let od = dict(object, "object").map_err(e)?;
            Ok(Study {
                hand: hand_from_dict(hand).map_err(e)?,
                shape: shape_from_dict(od).map_err(e)?,
                rpy: three(od, "rpy", [0.0; 3]).map_err(e)?,
                closing: closing_from_dict(closing.as_ref()).map_err(e)?,
                settings,
                heuristic: h,
                mu,
                fmin,
                fmax,
                variation: variation_from_dict(variation.as_ref()).map_err(e)?,
            })
        })?;
        let c = matrix(centers, "centers").map_err(|e| grasp_err(py, 0, e))?;
        if c.cols != 3 && !c.data.is_empty() {
            return Err(PyValueError::new_err("centers must be n x 3"));
        }
        let cs: Vec<[f64; 3]> = (0..c.rows).map(|i| [c.at(i, 0), c.at(i, 1), c.at(i, 2)]).collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start worker threads: {}", e)))?;
        let control = Control::default();
        let cells = std::thread::scope(|scope| -> PyResult<Vec<crate::posevar::Cell>> {
            let (study, cs, control) = (&study, &cs, &control);
            let job = scope.spawn(move || catch_unwind(AssertUnwindSafe(|| pool.install(|| study.grid(cs, control)))));
            let stop = |e: PyErr| {
                control.cancel.store(true, Ordering::Relaxed);
                e
            };
            let mut failure = None;
            while !job.is_finished() {
                py.detach(|| std::thread::sleep(Duration::from_millis(100)));
                if failure.is_some() {
                    continue;
                }
                if let Err(e) = py.check_signals() {
                    failure = Some(stop(e));
                    continue;
                }
                if let Some(cb) = &progress {
                    if let Err(e) = cb.call1((control.done.load(Ordering::Relaxed), cs.len() as u64)) {
                        failure = Some(stop(e));
                    }
                }
            }
            let r = job.join().map_err(|_| PyRuntimeError::new_err("the worker thread vanished"))?;
            if let Some(e) = failure {
                return Err(e);
            }
            if let Some(cb) = &progress {
                cb.call1((control.done.load(Ordering::Relaxed), cs.len() as u64))?;
            }
            match r {
                Ok(Some(cells)) => Ok(cells),
                Ok(None) => Err(PyKeyboardInterrupt::new_err("interrupted")),
                Err(p) => Err(internal_error(&format!("a worker panicked: {}", search::panic_message(p.as_ref())))),
            }
        })?;
        let out = PyDict::new(py);
        let col = |f: &dyn Fn(&crate::posevar::Cell) -> f64| PyArray1::from_iter(py, cells.iter().map(f));
        out.set_item("x_mm", col(&|c| c.center[0]))?;
        out.set_item("y_mm", col(&|c| c.center[1]))?;
        out.set_item("z_mm", col(&|c| c.center[2]))?;
        out.set_item("n_contacts", PyArray1::from_iter(py, cells.iter().map(|c| c.score.n_contacts as i64)))?;
        out.set_item("pgr", col(&|c| c.score.pgr))?;
        out.set_item("best_states", cells.iter().map(|c| c.score.best_states.clone()).collect::<Vec<_>>())?;
        out.set_item("pos_var_x_mm", col(&|c| c.pos_var[0]))?;
        out.set_item("pos_var_y_mm", col(&|c| c.pos_var[1]))?;
        out.set_item("pos_var_z_mm", col(&|c| c.pos_var[2]))?;
        out.set_item("pos_var_mm", col(&|c| c.pos_var_norm))?;
        out.set_item("roll_var_rad", col(&|c| c.rot_var[0]))?;
        out.set_item("pitch_var_rad", col(&|c| c.rot_var[1]))?;
        out.set_item("yaw_var_rad", col(&|c| c.rot_var[2]))?;
        out.set_item("rot_var_rad", col(&|c| c.rot_var_norm))?;
        out.set_item("pgr_pose_var", col(&|c| c.pgr_pose_var))?;
        out.set_item("seconds", col(&|c| c.seconds))?;
        Ok(out)
    })
}

fn register_issue3(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(execute_grasps, m)?)?;
    m.add_function(wrap_pyfunction!(posegrid, m)?)?;
    m.add_function(wrap_pyfunction!(contact_grasps, m)?)?;
    Ok(())
}
