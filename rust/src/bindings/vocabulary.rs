//! The option names and defaults the core owns, for the front end (`pgr_cli.vocabulary`):
//! nothing is spelled or defaulted twice.

use crate::execution::Closing;
use crate::objective::{Objective, Solver};
use crate::posevar::{Method, Variation};
use crate::quasistatic::StateTwoFrame;
use crate::settings::{DEFAULT_KG, DEFAULT_MAX_COMBINATIONS};
use crate::states::Heuristic;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `d[name] = s.name` for each listed field.
macro_rules! fields_dict {
    ($d:expr, $s:expr, $($f:ident),*) => { $( $d.set_item(stringify!($f), $s.$f)?; )* };
}

/// `{"heuristic": [...], "objective": [...], "solver": [...], "compat": [...], "method": [...],
/// "object": [...]}`: every accepted name, in documentation order.
#[pyfunction]
fn names(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("heuristic", Heuristic::ALL.map(|h| h.name()).to_vec())?;
    d.set_item("objective", Objective::ALL.map(|o| o.name()).to_vec())?;
    d.set_item("solver", Solver::ALL.map(|s| s.name()).to_vec())?;
    d.set_item("compat", StateTwoFrame::ALL.map(|f| f.compat_name()).to_vec())?;
    d.set_item("method", Method::ALL.map(|m| m.name()).to_vec())?;
    d.set_item("object", crate::objects::Shape::KINDS.to_vec())?;
    Ok(d)
}

/// The defaults of the scoring options, the bounds, the closing procedure (motor indices
/// 0-based) and the variation study (mm, rad).
#[pyfunction]
fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("heuristic", Heuristic::H4.name())?;
    d.set_item("objective", Objective::Syngrasp.name())?;
    d.set_item("solver", Solver::Newton.name())?;
    d.set_item("compat", StateTwoFrame::Normal.compat_name())?;
    d.set_item("kg", DEFAULT_KG)?;
    d.set_item("threads", 0)?;
    d.set_item("max_threads", crate::control::MAX_THREADS_PER_CORE * crate::control::cores())?;
    d.set_item("max_threads_per_core", crate::control::MAX_THREADS_PER_CORE)?;
    d.set_item("max_combinations", DEFAULT_MAX_COMBINATIONS)?;
    d.set_item("mu", crate::grasp::DEFAULT_MU)?;
    d.set_item("fmin", crate::grasp::DEFAULT_FMIN)?;
    d.set_item("fmax", crate::grasp::DEFAULT_FMAX)?;
    d.set_item("gravity", crate::load::DEFAULT_GRAVITY.to_vec())?;
    d.set_item("max_mass_cap", crate::capacity::DEFAULT_MASS_CAP_KG)?;
    d.set_item("syngrasp_feasible_floor", crate::objective::index::FEASIBLE_FLOOR)?;
    let c = Closing::default();
    let closing = PyDict::new(py);
    fields_dict!(closing, c, step, stop_step, max_motor, restart_step, max_rounds, reference_quirks, palm, tolerance, merge_distance);
    closing.set_item("detection", c.detection.name())?;
    closing.set_item("slow_down", c.slow_down.iter().map(|s| (s.motor, s.above, s.step)).collect::<Vec<_>>())?;
    d.set_item("closing", closing)?;
    let v = Variation::default();
    let variation = PyDict::new(py);
    variation.set_item("method", v.method.name())?;
    fields_dict!(variation, v, pos_step, rot_step, kmax, window_pos_half, window_pos_step, window_rot_half, window_rot_step, psi, precision, palm_lift);
    d.set_item("variation", variation)?;
    d.set_item("fault_injection", crate::control::Control::FAULT_INJECTION)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(names, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    Ok(())
}
