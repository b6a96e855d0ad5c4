//! The combination sets of the grasp-independent heuristics: counts and listings.

use super::convert;
use super::errors::{located, option_error};
use super::evaluate::{heuristics_of, PatternArg};
use super::run::guarded;
use crate::error::Input;
use crate::states::{states_string, CombinationSet, Heuristic, COUNT_OVERFLOW};
use pyo3::prelude::*;

/// Contact counts beyond this are refused by the set functions (their cursors hold nc states).
const MAX_CONTACTS: usize = 1 << 16;

fn check_contacts(py: Python<'_>, nc: usize) -> PyResult<()> {
    if nc > MAX_CONTACTS {
        return Err(option_error(py, "nc", format!("{} contacts is more than {} are supported", nc, MAX_CONTACTS)));
    }
    Ok(())
}

/// The grasp-independent set of a heuristic (not h1).
fn fixed_set(py: Python<'_>, heuristic: &str, nc: usize, kg: usize) -> PyResult<CombinationSet> {
    let h = convert::heuristic(heuristic).map_err(located(py, Input::Options))?;
    check_contacts(py, nc)?;
    CombinationSet::for_heuristic(h, nc, kg).ok_or_else(|| option_error(py, "heuristic", "the h1 set depends on the grasp (its PCR optimum)"))
}

/// The set of a heuristic for `nc` contacts; "learned" names the set of `patterns` (BF when
/// none fits `nc`, as `evaluate` runs it).
fn set_of(py: Python<'_>, heuristic: &str, nc: usize, kg: usize, patterns: PatternArg) -> PyResult<CombinationSet> {
    if heuristic == Heuristic::Learned.name() {
        let (_, ps) = heuristics_of(py, &[heuristic.to_string()], patterns)?;
        check_contacts(py, nc)?;
        return Ok(CombinationSet::for_heuristic_with(Heuristic::Learned, nc, kg, &ps).expect("a learned set always exists"));
    }
    if patterns.is_some() {
        return Err(option_error(py, "patterns", format!("patterns are for the heuristic 'learned', not '{}'", heuristic)));
    }
    fixed_set(py, heuristic, nc, kg)
}

#[pyfunction]
#[pyo3(signature = (heuristic, nc, kg = crate::settings::DEFAULT_KG, *, patterns = None))]
fn count_combinations(py: Python<'_>, heuristic: &str, nc: usize, kg: usize, patterns: PatternArg) -> PyResult<u64> {
    guarded(|| Ok(set_of(py, heuristic, nc, kg, patterns)?.count()))
}

#[pyfunction]
#[pyo3(signature = (heuristic, nc, kg = crate::settings::DEFAULT_KG, start = 0, limit = 100_000, *, patterns = None))]
fn list_combinations(py: Python<'_>, heuristic: &str, nc: usize, kg: usize, start: u64, limit: u64, patterns: PatternArg) -> PyResult<Vec<String>> {
    guarded(|| {
        let set = set_of(py, heuristic, nc, kg, patterns)?;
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

/// The index of each combination (a digit string) in the enumeration order of a heuristic's set
/// for `nc` contacts, `None` when the set does not hold it; "learned" names the set of
/// `patterns` (BF when none fits `nc`, as `evaluate` runs it).
#[pyfunction]
#[pyo3(signature = (heuristic, nc, states, kg = crate::settings::DEFAULT_KG, *, patterns = None))]
fn rank_combinations(py: Python<'_>, heuristic: &str, nc: usize, states: Vec<String>, kg: usize, patterns: PatternArg) -> PyResult<Vec<Option<u64>>> {
    guarded(|| {
        let set = set_of(py, heuristic, nc, kg, patterns)?;
        Ok(states.iter().map(|s| set.rank(&s.bytes().map(|b| b.wrapping_sub(b'0')).collect::<Vec<u8>>())).collect())
    })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(count_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(list_combinations, m)?)?;
    m.add_function(wrap_pyfunction!(rank_combinations, m)?)?;
    Ok(())
}
