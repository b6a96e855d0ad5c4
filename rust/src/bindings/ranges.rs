//! The split search of one (grasp, heuristic) pair: `search_range` (one index range of the
//! pair's set) and `merge_ranges` (the ranges' partials into the pair's result), for work spread
//! over the workers of a cluster. Conversion only: the search and the merge are
//! [`crate::score::Scorer::score_span`] and [`crate::search::Span::merge`].

use super::errors::{limit_error, located, option_error};
use super::evaluate::grasp;
use super::options::call_options;
use super::run::{guarded, run_interruptible};
use crate::control::Control;
use crate::error::Input;
use crate::score::{ScoreError, Scorer};
use crate::search::{Partial, Span};
use crate::states::states_string;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping};
use std::time::Instant;

const RANGE_OPTIONS: [&str; 6] = ["objective", "compat", "kg", "solver", "threads", "max_combinations"];

#[pyfunction]
#[pyo3(signature = (grasp, heuristic, start, stop, *, progress = None, **options))]
#[allow(clippy::too_many_arguments)] // the Python signature
fn search_range<'py>(
    py: Python<'py>,
    grasp: &Bound<'py, PyAny>,
    heuristic: &Bound<'py, PyAny>,
    start: u64,
    stop: u64,
    progress: Option<Bound<'py, PyAny>>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let t = Instant::now();
        let opts = call_options(options, &RANGE_OPTIONS).map_err(located(py, Input::Options))?;
        let h = super::heuristics::heuristic(py, heuristic)?;
        let (g, _) = self::grasp(py, grasp, 0)?;
        let control = Control::default();
        let ((span, count), pcr) = run_interruptible(py, opts.threads, &control, progress.as_ref(), |c| {
            let scorer = Scorer::new(&g, &opts.settings);
            scorer.score_span(h.heuristic, &h.patterns, &opts.settings, opts.max_combinations, start..stop, c).map(|s| (s, scorer.pcr.value))
        })?
        .map_err(|e| match e {
            ScoreError::Limit { count, limit, .. } => limit_error(py, 0, 0, &h.label, count, limit),
            ScoreError::Cancelled => PyKeyboardInterrupt::new_err("interrupted"),
        })?;
        let out = PyDict::new(py);
        out.set_item("best", span.partial.best.map(|(q, _)| q))?;
        out.set_item("best_index", span.partial.best.map(|(_, i)| i))?;
        out.set_item("best_states", span.best.as_deref().map(states_string).unwrap_or_default())?;
        out.set_item("n_admissible", span.partial.admissible)?;
        out.set_item("n_failed", span.partial.failed)?;
        out.set_item("n_undetermined", span.partial.undetermined)?;
        out.set_item("n_combinations", count)?;
        out.set_item("pcr", pcr)?;
        out.set_item("n_contacts", g.nc)?;
        out.set_item("seconds", t.elapsed().as_secs_f64())?;
        Ok(out)
    })
}

/// One range's span from its `search_range` dict.
fn span(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Span> {
    let d = d.downcast::<PyMapping>().map_err(|_| option_error(py, "ranges", "each range is a dict of search_range"))?;
    let get = |k: &str| d.get_item(k).map_err(|_| option_error(py, "ranges", format!("a range lacks '{}'", k)));
    let wrong = |k: &str| option_error(py, "ranges", format!("'{}' of a range has the wrong type", k));
    let best: Option<f64> = get("best")?.extract().map_err(|_| wrong("best"))?;
    let index: Option<u64> = get("best_index")?.extract().map_err(|_| wrong("best_index"))?;
    let states: String = get("best_states")?.extract().map_err(|_| wrong("best_states"))?;
    let admissible: u64 = get("n_admissible")?.extract().map_err(|_| wrong("n_admissible"))?;
    let failed: u64 = get("n_failed")?.extract().map_err(|_| wrong("n_failed"))?;
    let undetermined: u64 = get("n_undetermined")?.extract().map_err(|_| wrong("n_undetermined"))?;
    let best = match (best, index) {
        (Some(q), Some(i)) => Some((q, i)),
        (None, None) => None,
        _ => return Err(option_error(py, "ranges", "'best' and 'best_index' of a range are both given or both None")),
    };
    let digits = best.map(|_| states.bytes().map(|b| b.wrapping_sub(b'0')).collect());
    Ok(Span { partial: Partial { best, admissible, failed, undetermined }, best: digits })
}

#[pyfunction]
#[pyo3(signature = (ranges, **options))]
fn merge_ranges<'py>(py: Python<'py>, ranges: Vec<Bound<'py, PyAny>>, options: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyDict>> {
    guarded(|| {
        let opts = call_options(options, &["objective"]).map_err(located(py, Input::Options))?;
        let merged = ranges.iter().map(|r| span(py, r)).try_fold(Span::default(), |acc, s| s.map(|s| acc.merge(s)))?;
        let out = merged.outcome(0, 0, &opts.settings);
        let d = PyDict::new(py);
        d.set_item("pgr", out.pgr)?;
        d.set_item("best_states", out.best_string())?;
        d.set_item("n_admissible", out.n_admissible)?;
        d.set_item("n_failed", out.n_failed)?;
        d.set_item("n_undetermined", out.n_undetermined)?;
        Ok(d)
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(search_range, m)?)?;
    m.add_function(wrap_pyfunction!(merge_ranges, m)?)?;
    Ok(())
}
