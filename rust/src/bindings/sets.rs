//! The combination sets of the grasp-independent heuristics: counts and listings.

use super::errors::option_error;
use super::heuristics;
use super::run::guarded;
use crate::states::{states_string, CombinationSet, COUNT_OVERFLOW};
use pyo3::prelude::*;

/// Contact counts beyond this are refused by the set functions (their cursors hold nc states).
const MAX_CONTACTS: usize = 1 << 16;

fn check_contacts(py: Python<'_>, nc: usize) -> PyResult<()> {
    if nc > MAX_CONTACTS {
        return Err(option_error(py, "nc", format!("{} contacts is more than {} are supported", nc, MAX_CONTACTS)));
    }
    Ok(())
}

/// The set of a heuristic (a name or a spec, not h1) for `nc` contacts; a learned one's is the
/// set of its patterns (BF when none fits `nc`, as `evaluate` runs it).
fn set_of(py: Python<'_>, heuristic: &Bound<'_, PyAny>, nc: usize, kg: usize) -> PyResult<(CombinationSet, String)> {
    let h = heuristics::heuristic(py, heuristic)?;
    check_contacts(py, nc)?;
    let set = CombinationSet::for_heuristic_with(h.heuristic, nc, kg, &h.patterns)
        .ok_or_else(|| option_error(py, "heuristic", "the h1 set depends on the grasp (its PCR optimum)"))?;
    Ok((set, h.label))
}

#[pyfunction]
#[pyo3(signature = (heuristic, nc, kg = crate::settings::DEFAULT_KG))]
fn count_combinations(py: Python<'_>, heuristic: &Bound<'_, PyAny>, nc: usize, kg: usize) -> PyResult<u64> {
    guarded(|| Ok(set_of(py, heuristic, nc, kg)?.0.count()))
}

#[pyfunction]
#[pyo3(signature = (heuristic, nc, kg = crate::settings::DEFAULT_KG, start = 0, limit = 100_000))]
fn list_combinations(py: Python<'_>, heuristic: &Bound<'_, PyAny>, nc: usize, kg: usize, start: u64, limit: u64) -> PyResult<Vec<String>> {
    guarded(|| {
        let (set, label) = set_of(py, heuristic, nc, kg)?;
        if set.count() == COUNT_OVERFLOW {
            return Err(option_error(py, "nc", format!("the {} set of {} contacts has more than 2^64 combinations", label, nc)));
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

/// The index of each combination (a digit string) in the enumeration order of a heuristic's set
/// for `nc` contacts, `None` when the set does not hold it; "learned" names the set of
/// `patterns` (BF when none fits `nc`, as `evaluate` runs it).
#[pyfunction]
#[pyo3(signature = (heuristic, nc, states, kg = crate::settings::DEFAULT_KG))]
fn rank_combinations(py: Python<'_>, heuristic: &Bound<'_, PyAny>, nc: usize, states: Vec<String>, kg: usize) -> PyResult<Vec<Option<u64>>> {
    guarded(|| {
        let (set, _) = set_of(py, heuristic, nc, kg)?;
        Ok(states.iter().map(|s| set.rank(&s.bytes().map(|b| b.wrapping_sub(b'0')).collect::<Vec<u8>>())).collect())
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(count_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(list_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(rank_combinations, m)?)?;
    Ok(())
}
