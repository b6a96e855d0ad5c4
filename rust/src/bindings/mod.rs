//! The pyo3 layer (feature `python`): it converts Python objects to the crate's types and back,
//! runs long calls interruptibly, and maps every failure (a panic included) to a Python
//! exception. No numerical logic and no validation beyond type conversion live here.
//!
//! * [`errors`] — the exception classes and the mapping of core errors to them;
//! * [`convert`] — arrays, grasp / hand / object dicts → crate types; [`arrays`] — the arrays
//!   returned (crate types → numpy);
//! * [`options`] — the calls' options: scoring options, budget, load, `--max-mass`, noise;
//! * [`run`] — `guarded` (no panic crosses the FFI) and `run_interruptible` (every long call);
//! * [`hands`] — the hand dict (DH or URDF) and `hand_info`; [`tree`] — a tree given link by
//!   link (an MJCF model) → the robot the URDF path reads;
//! * [`evaluate`], [`ranges`], [`execution`], [`posegrid`], [`sets`], [`vocabulary`] — the functions of `_core`.

mod arrays;
mod convert;
mod errors;
mod evaluate;
mod execution;
mod hands;
mod heuristics;
mod options;
mod posegrid;
mod ranges;
mod run;
mod sets;
mod tree;
mod vocabulary;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    run::quiet_panics();
    errors::register(m)?;
    evaluate::register(m)?;
    execution::register(m)?;
    posegrid::register(m)?;
    ranges::register(m)?;
    hands::register(m)?;
    heuristics::register(m)?;
    sets::register(m)?;
    vocabulary::register(m)?;
    Ok(())
}
