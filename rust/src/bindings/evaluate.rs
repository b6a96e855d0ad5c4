//! `evaluate` (the batch service), `check_options`, `check_grasp`, and the per-combination probes
//! `combination_quality` / `combination_basis` used by tests and diagnosis.

use super::convert;
use super::errors::{input_error, limit_error, located, option_error};
use super::heuristics;
use super::options::{self, call_options};
use super::run::{guarded, run_interruptible};
use crate::batch::{self, BatchError, Row};
use crate::control::Control;
use crate::error::{FieldError, Input};
use crate::grasp::Grasp;
use crate::quasistatic::{Forces, GraspTerms};
use crate::search::{self, Eval, Scratch};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The grasp of a grasp dict, with its warnings.
pub(super) fn grasp(py: Python<'_>, d: &Bound<'_, PyAny>, index: usize) -> PyResult<(Grasp, Vec<String>)> {
    convert::grasp_parts(d).and_then(Grasp::new).map_err(|e| input_error(py, e.of(Input::Grasp(index))))
}

/// A combination's states from its digit string.
fn parse_states(py: Python<'_>, states: &str, nc: usize) -> PyResult<Vec<u8>> {
    let v: Vec<u8> = states.bytes().map(|b| b.wrapping_sub(b'0')).collect();
    if v.len() != nc || v.iter().any(|&s| !(1..=3).contains(&s)) {
        return Err(option_error(py, "states", format!("'{}' must be {} digits from 1 to 3", states, nc)));
    }
    Ok(v)
}

const PROBE_OPTIONS: [&str; 3] = ["objective", "compat", "solver"];
const EVALUATE_OPTIONS: [&str; 8] = ["objective", "compat", "kg", "solver", "threads", "max_combinations", "budget", "local_search"];

#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION") // cannot panic
}

/// Every check `evaluate` makes of its options before any work, and nothing else: the
/// scoring options (mu, fmin, fmax given: the rules of a grasp's bounds), the heuristics'
/// names, the pattern profile and the `max_mass` search.
#[pyfunction]
#[pyo3(signature = (heuristics, *, profile = false, max_mass = None, **options))]
fn check_options(
    py: Python<'_>,
    heuristics: Vec<Bound<'_, PyAny>>,
    profile: bool,
    max_mass: Option<Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    guarded(|| evaluation_inputs(py, &heuristics, profile, max_mass, options, &options::OPTION_NAMES).map(|_| ()))
}

/// The options (names in `allowed`), heuristics and extras of an evaluation, with every check
/// `evaluate` makes of them before any work.
fn evaluation_inputs(
    py: Python<'_>,
    heuristics: &[Bound<'_, PyAny>],
    profile: bool,
    max_mass: Option<Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
    allowed: &[&str],
) -> PyResult<(options::CallOptions, heuristics::Heuristics, batch::Extras)> {
    let max_mass = max_mass.filter(|d| !d.is_none()).map(|d| options::mass_search(&d)).transpose().map_err(located(py, Input::Options))?;
    let opts = call_options(options, allowed).map_err(located(py, Input::Options))?;
    let h = heuristics::heuristics(py, heuristics)?;
    let extras = batch::Extras { profile, max_mass };
    extras.validate(&h.hs, opts.settings.budget).map_err(located(py, Input::Options))?;
    Ok((opts, h, extras))
}

#[pyfunction]
fn check_grasp(py: Python<'_>, grasp: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    guarded(|| self::grasp(py, grasp, 0).map(|(_, w)| w))
}

#[pyfunction]
#[pyo3(signature = (grasp, states, **options))]
fn combination_quality(py: Python<'_>, grasp: &Bound<'_, PyAny>, states: &str, options: Option<&Bound<'_, PyDict>>) -> PyResult<Option<f64>> {
    guarded(|| {
        let (g, _) = self::grasp(py, grasp, 0)?;
        let st = call_options(options, &PROBE_OPTIONS).map_err(located(py, Input::Options))?.settings;
        let s = parse_states(py, states, g.nc)?;
        let terms = GraspTerms::new(&g, st.frame);
        let mut scratch = Scratch::new(&terms);
        Ok(match search::evaluate_combination(&terms, &s, &st, &mut scratch) {
            Eval::Value(v) => Some(v),
            _ => None,
        })
    })
}

type Basis<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

#[pyfunction]
#[pyo3(signature = (grasp, states, **options))]
fn combination_basis<'py>(py: Python<'py>, grasp: &Bound<'py, PyAny>, states: &str, options: Option<&Bound<'py, PyDict>>) -> PyResult<Option<Basis<'py>>> {
    guarded(|| {
        let (g, _) = self::grasp(py, grasp, 0)?;
        let st = call_options(options, &["compat"]).map_err(located(py, Input::Options))?.settings;
        let s = parse_states(py, states, g.nc)?;
        let terms = GraspTerms::new(&g, st.frame);
        let mut scratch = Scratch::new(&terms);
        if scratch.forces.forces(&terms, &s) != Forces::Ready {
            return Ok(None);
        }
        let map = scratch.forces.force_map();
        let e = numpy::ndarray::Array2::from_shape_fn((map.m, map.r), |(i, c)| map.e(i, c));
        Ok(Some((PyArray1::from_slice(py, map.lam0), PyArray2::from_owned_array(py, e))))
    })
}

/// Refuse, before any work, grasps (given by their contact counts) whose grasp-independent
/// sets exceed `max_combinations` (the check `evaluate` makes, for inputs read in several calls);
/// returns their total number of combinations (with the local searches of `local_search`).
#[pyfunction]
#[pyo3(signature = (contacts, heuristics, kg = crate::settings::DEFAULT_KG, max_combinations = crate::settings::DEFAULT_MAX_COMBINATIONS, *, budget = None, local_search = None))]
fn plan_combinations(
    py: Python<'_>,
    contacts: Vec<usize>,
    heuristics: Vec<Bound<'_, PyAny>>,
    kg: usize,
    max_combinations: u64,
    budget: Option<Bound<'_, PyAny>>,
    local_search: Option<Bound<'_, PyAny>>,
) -> PyResult<u64> {
    guarded(|| {
        let h = heuristics::heuristics(py, &heuristics)?;
        let budget = options::budget(budget.as_ref()).map_err(located(py, Input::Options))?;
        let local = options::local_search(local_search.as_ref()).map_err(located(py, Input::Options))?;
        batch::plan(&contacts, &h.hs, &h.patterns, kg, (budget, local), max_combinations).map_err(|e| batch_error(py, e, &h.labels))
    })
}

/// The exception of a batch error; `labels` name the call's heuristics by position.
fn batch_error(py: Python<'_>, e: BatchError, labels: &[String]) -> PyErr {
    match e {
        BatchError::Limit { index, position, count, limit, .. } => limit_error(py, index, position, &labels[position], count, limit),
        BatchError::TooFewContacts { index, heuristic, nc, kg } => {
            let msg = format!("{} puts kg = {} contacts in state 1, the grasp has {}; lower --kg", heuristic, kg, nc);
            input_error(py, FieldError::new("kg", msg).of(Input::Grasp(index)))
        }
        BatchError::Cancelled => PyKeyboardInterrupt::new_err("interrupted"),
    }
}

#[pyfunction]
#[pyo3(signature = (grasps, heuristics, *, progress = None, profile = false, max_mass = None, **options))]
fn evaluate<'py>(
    py: Python<'py>,
    grasps: Vec<Bound<'py, PyAny>>,
    heuristics: Vec<Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
    profile: bool,
    max_mass: Option<Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let (opts, h, extras) = evaluation_inputs(py, &heuristics, profile, max_mass, options, &EVALUATE_OPTIONS)?;
        let gs = grasps.iter().enumerate().map(|(i, g)| self::grasp(py, g, i).map(|(g, _)| g)).collect::<PyResult<Vec<_>>>()?;
        let control = Control::from_env();
        let rows = run_interruptible(py, opts.threads, &control, progress.as_ref(), |c| {
            batch::evaluate_batch_full(&gs, &h.hs, &h.patterns, &opts.settings, opts.max_combinations, &extras, c)
        })?
        .map_err(|e| batch_error(py, e, &h.labels))?;
        rows_dict(py, &rows, &h.labels)
    })
}

/// The rows as columns; a row's `heuristic` is the label of its heuristic (`labels`, by position).
fn rows_dict<'py>(py: Python<'py>, rows: &[Row], labels: &[String]) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let ints = |f: &dyn Fn(&Row) -> i64| PyArray1::from_iter(py, rows.iter().map(f));
    let floats = |f: &dyn Fn(&Row) -> f64| PyArray1::from_iter(py, rows.iter().map(f));
    out.set_item("grasp_index", ints(&|r| r.grasp_index as i64))?;
    out.set_item("heuristic", rows.iter().map(|r| labels[r.position].as_str()).collect::<Vec<_>>())?;
    out.set_item("heuristic_index", ints(&|r| r.position as i64))?;
    out.set_item("pgr", floats(&|r| r.pgr))?;
    out.set_item("pcr", floats(&|r| r.pcr))?;
    out.set_item("best_states", rows.iter().map(|r| r.best_states.clone()).collect::<Vec<_>>())?;
    out.set_item("n_contacts", ints(&|r| r.n_contacts as i64))?;
    out.set_item("n_combinations", ints(&|r| r.n_combinations as i64))?;
    out.set_item("n_admissible", ints(&|r| r.n_admissible as i64))?;
    out.set_item("n_failed", ints(&|r| r.n_failed as i64))?;
    out.set_item("n_undetermined", ints(&|r| r.n_undetermined as i64))?;
    out.set_item("seconds", floats(&|r| r.seconds))?;
    out.set_item("exhaustive", PyArray1::from_iter(py, rows.iter().map(|r| r.exhaustive)))?;
    out.set_item("max_mass_kg", floats(&|r| r.max_mass.map_or(f64::NAN, |m| m.kg)))?;
    out.set_item("pattern_pgr", rows.iter().map(|r| r.profile.as_ref().map(|p| PyArray1::from_slice(py, p))).collect::<Vec<_>>())?;
    out.set_item("error", rows.iter().map(|r| r.error.clone()).collect::<Vec<_>>())?;
    Ok(out)
}

/// The wrench (N, N·mm; force, moment about the object centre) of a mass under gravity whose
/// centre of mass is `com_offset_mm` from the centre (world frame): [`crate::load::Weight`].
#[pyfunction]
#[pyo3(signature = (mass_kg, gravity = crate::load::DEFAULT_GRAVITY, com_offset_mm = [0.0; 3]))]
fn weight_wrench(py: Python<'_>, mass_kg: f64, gravity: [f64; 3], com_offset_mm: [f64; 3]) -> PyResult<[f64; 6]> {
    guarded(|| {
        let w = crate::load::Weight { mass_kg, gravity, com_offset_mm };
        w.validate().map_err(located(py, Input::Options))?;
        Ok(w.wrench())
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(weight_wrench, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(check_grasp, m)?)?;
    m.add_function(wrap_pyfunction!(check_options, m)?)?;
    m.add_function(wrap_pyfunction!(combination_quality, m)?)?;
    m.add_function(wrap_pyfunction!(combination_basis, m)?)?;
    m.add_function(wrap_pyfunction!(plan_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    Ok(())
}
