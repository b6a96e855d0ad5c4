//! `posegrid` (the pose-variation grid, SPEC §9) and `pose_noise` (the Monte Carlo noise of
//! single poses).

use super::convert::{self, matrix};
use super::errors::{input_error, limit_error, located};
use super::heuristics::heuristic_or_bf;
use super::options::{self, call_options};
use super::run::{guarded, run_interruptible};
use crate::control::Control;
use crate::error::{FieldError, Input};
use crate::noise::NoiseStats;
use crate::posevar::{Cell, GridError, NoisyPose, Study};
use numpy::PyArray1;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The study of a grid (every check of its inputs passed) and the call's worker threads.
#[allow(clippy::too_many_arguments)]
fn study_of<'py>(
    py: Python<'py>,
    hand: &Bound<'py, PyAny>,
    object: &Bound<'py, PyAny>,
    closing: Option<&Bound<'py, PyAny>>,
    variation: Option<&Bound<'py, PyAny>>,
    heuristic: Option<&Bound<'py, PyAny>>,
    weight: Option<&Bound<'py, PyAny>>,
    noise: Option<&Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Study, usize, String)> {
    let weight = options::weight(weight).map_err(located(py, Input::Options))?;
    let noise = options::noise(noise).map_err(located(py, Input::Noise))?;
    let opts = call_options(options, &options::OPTION_NAMES).map_err(located(py, Input::Options))?;
    let h = heuristic_or_bf(py, heuristic)?;
    let hand = super::hands::hand(hand).map_err(located(py, Input::Hand))?;
    let od = convert::dict(object, "object").map_err(located(py, Input::Object(0)))?;
    let shape = convert::shape(od).map_err(located(py, Input::Object(0)))?;
    let rpy = convert::three(od, "rpy", [0.0; 3]).map_err(located(py, Input::Object(0)))?;
    let closing = convert::closing(closing, hand.n_motors).map_err(located(py, Input::Closing))?;
    crate::execution::check_start(&hand, &closing).map_err(located(py, Input::Closing))?;
    crate::execution::check_detection(&closing, &crate::objects::Object::new(shape.clone(), [0.0; 3], rpy)).map_err(located(py, Input::Object(0)))?;
    let variation = convert::variation(variation).map_err(located(py, Input::Variation))?;
    let b = opts.bounds;
    let study = Study {
        hand,
        shape,
        rpy,
        closing,
        settings: opts.settings,
        heuristic: h.heuristic,
        patterns: h.patterns,
        mu: b.mu,
        fmin: b.fmin,
        fmax: b.fmax,
        variation,
        max_combinations: opts.max_combinations,
        weight,
        noise,
    };
    study.validate().map_err(located(py, Input::Options))?;
    Ok((study, opts.threads, h.label))
}

/// The pose-variation grid: one entry per column of the GRID table (see `_core.pyi`).
#[pyfunction]
#[pyo3(signature = (hand, object, centers, closing = None, variation = None, heuristic = None, *, weight = None, noise = None, progress = None, first_cell = 0, **options))]
#[allow(clippy::too_many_arguments)]
fn posegrid<'py>(
    py: Python<'py>,
    hand: &Bound<'py, PyAny>,
    object: &Bound<'py, PyAny>,
    centers: &Bound<'py, PyAny>,
    closing: Option<Bound<'py, PyAny>>,
    variation: Option<Bound<'py, PyAny>>,
    heuristic: Option<Bound<'py, PyAny>>,
    weight: Option<Bound<'py, PyAny>>,
    noise: Option<Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
    first_cell: usize,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let (study, threads, label) =
            study_of(py, hand, object, closing.as_ref(), variation.as_ref(), heuristic.as_ref(), weight.as_ref(), noise.as_ref(), options)?;
        let c = matrix(centers, "centers").map_err(located(py, Input::Centers))?;
        if c.cols != 3 && !c.data.is_empty() {
            return Err(input_error(py, FieldError::new("centers", "must be n x 3").of(Input::Centers)));
        }
        let cs: Vec<[f64; 3]> = (0..c.rows).map(|i| [c.at(i, 0), c.at(i, 1), c.at(i, 2)]).collect();
        let control = Control::per_item();
        let cells = run_interruptible(py, threads, &control, progress.as_ref(), |c| study.grid_from(&cs, first_cell, c))?.map_err(|e| match e {
            GridError::Limit { cell, count, limit, .. } => limit_error(py, cell, 0, &label, count, limit),
            GridError::Cancelled => PyKeyboardInterrupt::new_err("interrupted"),
        })?;
        grid_dict(py, &cells)
    })
}

/// Every check of [`posegrid`]'s inputs but the centres, without running a cell: a grid cut
/// into units (a cluster) is refused before any unit starts.
#[pyfunction]
#[pyo3(signature = (hand, object, closing = None, variation = None, heuristic = None, *, weight = None, noise = None, **options))]
#[allow(clippy::too_many_arguments)]
fn check_posegrid<'py>(
    py: Python<'py>,
    hand: &Bound<'py, PyAny>,
    object: &Bound<'py, PyAny>,
    closing: Option<Bound<'py, PyAny>>,
    variation: Option<Bound<'py, PyAny>>,
    heuristic: Option<Bound<'py, PyAny>>,
    weight: Option<Bound<'py, PyAny>>,
    noise: Option<Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<()> {
    guarded(|| study_of(py, hand, object, closing.as_ref(), variation.as_ref(), heuristic.as_ref(), weight.as_ref(), noise.as_ref(), options).map(|_| ()))
}

fn grid_dict<'py>(py: Python<'py>, cells: &[Cell]) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let col = |f: &dyn Fn(&Cell) -> f64| PyArray1::from_iter(py, cells.iter().map(f));
    out.set_item("x_mm", col(&|c| c.center[0]))?;
    out.set_item("y_mm", col(&|c| c.center[1]))?;
    out.set_item("z_mm", col(&|c| c.center[2]))?;
    out.set_item("n_contacts", PyArray1::from_iter(py, cells.iter().map(|c| c.score.n_contacts as i64)))?;
    out.set_item("pgr", col(&|c| c.score.pgr))?;
    out.set_item("best_states", cells.iter().map(|c| c.score.best_states.clone()).collect::<Vec<_>>())?;
    out.set_item("status", cells.iter().map(|c| c.score.status.clone()).collect::<Vec<_>>())?;
    out.set_item("pos_var_x_mm", col(&|c| c.pos_var[0]))?;
    out.set_item("pos_var_y_mm", col(&|c| c.pos_var[1]))?;
    out.set_item("pos_var_z_mm", col(&|c| c.pos_var[2]))?;
    out.set_item("pos_var_mm", col(&|c| c.pos_var_norm))?;
    out.set_item("roll_var_rad", col(&|c| c.rot_var[0]))?;
    out.set_item("pitch_var_rad", col(&|c| c.rot_var[1]))?;
    out.set_item("yaw_var_rad", col(&|c| c.rot_var[2]))?;
    out.set_item("rot_var_rad", col(&|c| c.rot_var_norm))?;
    out.set_item("pgr_pose_var", col(&|c| c.pgr_pose_var))?;
    if cells.iter().any(|c| c.noise.is_some()) {
        noise_columns(py, &out, &cells.iter().map(|c| c.noise.as_ref()).collect::<Vec<_>>())?;
    }
    out.set_item("seconds", col(&|c| c.seconds))?;
    Ok(out)
}

/// The noise statistics columns (NaN where a row has none).
fn noise_columns(py: Python<'_>, out: &Bound<'_, PyDict>, stats: &[Option<&NoiseStats>]) -> PyResult<()> {
    let nz = |f: &dyn Fn(&NoiseStats) -> f64| PyArray1::from_iter(py, stats.iter().map(|s| s.map_or(f64::NAN, f)));
    out.set_item("noise_pgr_mean", nz(&|n| n.mean))?;
    out.set_item("noise_pgr_q05", nz(&|n| n.q05))?;
    out.set_item("noise_pgr_q50", nz(&|n| n.q50))?;
    out.set_item("noise_pgr_q95", nz(&|n| n.q95))?;
    out.set_item("p_success", nz(&|n| n.p_success))?;
    out.set_item("p_success_lo", nz(&|n| n.p_success_ci.0))?;
    out.set_item("p_success_hi", nz(&|n| n.p_success_ci.1))?;
    out.set_item("p_hold", nz(&|n| n.p_hold))?;
    out.set_item("p_hold_lo", nz(&|n| n.p_hold_ci.0))?;
    out.set_item("p_hold_hi", nz(&|n| n.p_hold_ci.1))?;
    Ok(())
}

/// Single poses under Monte Carlo noise: each object dict (shape, `center`, `rpy` rad) grasped
/// and scored, with the statistics of its noisy poses.
#[pyfunction]
#[pyo3(signature = (hand, objects, noise, closing = None, heuristic = None, *, weight = None, progress = None, **options))]
#[allow(clippy::too_many_arguments)]
fn pose_noise<'py>(
    py: Python<'py>,
    hand: &Bound<'py, PyAny>,
    objects: Vec<Bound<'py, PyAny>>,
    noise: &Bound<'py, PyAny>,
    closing: Option<Bound<'py, PyAny>>,
    heuristic: Option<Bound<'py, PyAny>>,
    weight: Option<Bound<'py, PyAny>>,
    progress: Option<Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let weight = options::weight(weight.as_ref()).map_err(located(py, Input::Options))?;
        let noise = options::noise(Some(noise))
            .map_err(located(py, Input::Noise))?
            .ok_or_else(|| input_error(py, FieldError::new("noise", "required").of(Input::Noise)))?;
        let opts = call_options(options, &options::OPTION_NAMES).map_err(located(py, Input::Options))?;
        let h = heuristic_or_bf(py, heuristic.as_ref())?;
        let hand = super::hands::hand(hand).map_err(located(py, Input::Hand))?;
        let closing = convert::closing(closing.as_ref(), hand.n_motors).map_err(located(py, Input::Closing))?;
        crate::execution::check_start(&hand, &closing).map_err(located(py, Input::Closing))?;
        let mut poses = Vec::with_capacity(objects.len());
        let mut meshes = convert::Meshes::default();
        for (k, o) in objects.iter().enumerate() {
            let d = convert::dict(o, "object").map_err(located(py, Input::Object(k)))?;
            let shape = convert::shape_with(d, &mut meshes).map_err(located(py, Input::Object(k)))?;
            let center = convert::three(d, "center", [0.0; 3]).map_err(located(py, Input::Object(k)))?;
            let rpy = convert::three(d, "rpy", [0.0; 3]).map_err(located(py, Input::Object(k)))?;
            let o = crate::objects::Object::new(shape.clone(), center, rpy);
            o.validate().map_err(located(py, Input::Object(k)))?;
            crate::execution::check_detection(&closing, &o).map_err(located(py, Input::Object(k)))?;
            poses.push(NoisyPose { shape, center, rpy });
        }
        let Some(first) = poses.first() else {
            return Err(input_error(py, FieldError::new("objects", "no pose given").of(Input::Options)));
        };
        let b = opts.bounds;
        let study = Study {
            hand,
            shape: first.shape.clone(),
            rpy: first.rpy,
            closing,
            settings: opts.settings,
            heuristic: h.heuristic,
            patterns: h.patterns,
            mu: b.mu,
            fmin: b.fmin,
            fmax: b.fmax,
            variation: Default::default(),
            max_combinations: opts.max_combinations,
            weight,
            noise: Some(noise),
        };
        study.validate().map_err(located(py, Input::Options))?;
        let control = Control::per_item();
        let cells = run_interruptible(py, opts.threads, &control, progress.as_ref(), |c| study.noisy_poses(&noise, &poses, c))?.map_err(|e| match e {
            GridError::Limit { cell, count, limit, .. } => limit_error(py, cell, 0, &h.label, count, limit),
            GridError::Cancelled => PyKeyboardInterrupt::new_err("interrupted"),
        })?;
        let out = PyDict::new(py);
        out.set_item("pgr", PyArray1::from_iter(py, cells.iter().map(|c| c.0.pgr)))?;
        out.set_item("best_states", cells.iter().map(|c| c.0.best_states.clone()).collect::<Vec<_>>())?;
        out.set_item("n_contacts", PyArray1::from_iter(py, cells.iter().map(|c| c.0.n_contacts as i64)))?;
        out.set_item("status", cells.iter().map(|c| c.0.status.clone()).collect::<Vec<_>>())?;
        noise_columns(py, &out, &cells.iter().map(|c| Some(&c.1)).collect::<Vec<_>>())?;
        Ok(out)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(posegrid, m)?)?;
    m.add_function(wrap_pyfunction!(check_posegrid, m)?)?;
    m.add_function(wrap_pyfunction!(pose_noise, m)?)?;
    Ok(())
}
