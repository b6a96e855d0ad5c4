//! The combination sets of the grasp-independent heuristics: counts and listings.

use super::convert;
use super::errors::{located, option_error};
use super::run::guarded;
use crate::error::Input;
use crate::states::{states_string, CombinationSet, COUNT_OVERFLOW};
use pyo3::prelude::*;

/// Contact counts beyond this are refused by the set functions (their cursors hold nc states).
const MAX_CONTACTS: usize = 1 << 16;

/// The grasp-independent set of a heuristic (not h1).
fn fixed_set(py: Python<'_>, heuristic: &str, nc: usize, kg: usize) -> PyResult<CombinationSet> {
    let h = convert::heuristic(heuristic).map_err(located(py, Input::Options))?;
    if nc > MAX_CONTACTS {
        return Err(option_error(py, "nc", format!("{} contacts is more than {} are supported", nc, MAX_CONTACTS)));
    }
    CombinationSet::for_heuristic(h, nc, kg).ok_or_else(|| option_error(py, "heuristic", "the h1 set depends on the grasp (its PCR optimum)"))
}

#[pyfunction]
#[pyo3(signature = (heuristic, nc, kg = crate::settings::DEFAULT_KG))]
fn count_combinations(py: Python<'_>, heuristic: &str, nc: usize, kg: usize) -> PyResult<u64> {
    guarded(|| Ok(fixed_set(py, heuristic, nc, kg)?.count()))
}

#[pyfunction]
#[pyo3(signature = (heuristic, nc, kg = crate::settings::DEFAULT_KG, start = 0, limit = 100_000))]
fn list_combinations(py: Python<'_>, heuristic: &str, nc: usize, kg: usize, start: u64, limit: u64) -> PyResult<Vec<String>> {
    guarded(|| {
        let set = fixed_set(py, heuristic, nc, kg)?;
        if set.count() == COUNT_OVERFLOW {
            return Err(option_error(py, "nc", format!("the {} set of {} contacts has more than 2^64 combinations", heuristic, nc)));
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

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(count_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(list_combinations, m)?)?;
    Ok(())
}
