//! The exception classes of `_core` and how core errors become them.
//!
//! `InputError` carries the structured location of [`crate::error::InputError`]: `input` (grasp,
//! object, hand, closing, variation, centers, options), `index` (of a grasp or object, else
//! None), `item` (e.g. "finger 2 joint 1", or None) and `where_` (the same as a tuple:
//! ("joint", 2, 1)), `field` and `message` (the core's message, no position in it; the
//! exception's text puts the item in front); the front end turns them into file, row or line
//! and key.

use crate::error::panic_message;
use crate::error::{FieldError, Input, InputError as CoreInputError, Item};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    pgr_cli._core,
    InputError,
    PyValueError,
    "An input of the call is invalid: attributes input, index, item, field, message; args = (index, field, message)."
);
pyo3::create_exception!(
    pgr_cli._core,
    CombinationLimitError,
    PyValueError,
    "An enumeration is larger than max_combinations: args = (index, heuristic, count, limit)."
);
pyo3::create_exception!(pgr_cli._core, InternalError, PyRuntimeError, "A bug inside pgr's core (a caught panic); please report it.");

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("CombinationLimitError", py.get_type::<CombinationLimitError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}

/// The Python exception of an input error.
pub fn input_error(py: Python<'_>, e: CoreInputError) -> PyErr {
    let index = e.input.index();
    // the exception's text names the item; its `message` attribute is the core's message alone
    let full = match &e.error.item {
        Some(item) => format!("{}: {}", item, e.error.message),
        None => e.error.message.clone(),
    };
    let err = InputError::new_err((index.unwrap_or(0), e.error.field.clone(), full));
    let v = err.value(py);
    let _ = v.setattr("input", e.input.kind());
    let _ = v.setattr("index", index);
    let _ = v.setattr("item", e.error.item.as_ref().map(|i| i.to_string()));
    let _ = v.setattr("where_", item_tuple(py, e.error.item.as_ref()));
    let _ = v.setattr("field", e.error.field);
    let _ = v.setattr("message", e.error.message);
    err
}

/// The item as a tuple: ("finger", f), ("joint", f, j), ("contact", c), ("entry", k), or None.
fn item_tuple<'py>(py: Python<'py>, item: Option<&Item>) -> Option<Bound<'py, pyo3::types::PyTuple>> {
    use pyo3::types::PyTuple;
    let t = match item? {
        Item::Finger(f) => PyTuple::new(py, [("finger").into_pyobject(py).ok()?.into_any(), f.into_pyobject(py).ok()?.into_any()]),
        Item::Joint { finger, joint } => PyTuple::new(
            py,
            [("joint").into_pyobject(py).ok()?.into_any(), finger.into_pyobject(py).ok()?.into_any(), joint.into_pyobject(py).ok()?.into_any()],
        ),
        Item::Contact(c) => PyTuple::new(py, [("contact").into_pyobject(py).ok()?.into_any(), c.into_pyobject(py).ok()?.into_any()]),
        Item::Entry(k) => PyTuple::new(py, [("entry").into_pyobject(py).ok()?.into_any(), k.into_pyobject(py).ok()?.into_any()]),
        Item::Named(kind, name) => PyTuple::new(py, [format!("urdf_{}", kind), name.clone()]),
    };
    t.ok()
}

/// `f` on a field error of `input`.
pub fn located(py: Python<'_>, input: Input) -> impl Fn(FieldError) -> PyErr + '_ {
    move |e| input_error(py, e.of(input))
}

/// A bad option of the call (the `options` input, no index).
pub fn option_error(py: Python<'_>, field: &str, message: impl Into<String>) -> PyErr {
    input_error(py, FieldError::new(field, message).of(Input::Options))
}

pub fn limit_error(py: Python<'_>, index: usize, position: usize, heuristic: &str, count: u64, limit: u64) -> PyErr {
    let err = CombinationLimitError::new_err((index, heuristic.to_string(), count, limit));
    let v = err.value(py);
    let _ = v.setattr("index", index);
    let _ = v.setattr("position", position);
    let _ = v.setattr("heuristic", heuristic);
    let _ = v.setattr("count", count);
    let _ = v.setattr("limit", limit);
    err
}

pub fn internal_error(msg: &str) -> PyErr {
    InternalError::new_err(format!("internal error in pgr's core (please report): {}", msg))
}

/// The internal error of a caught panic payload.
pub fn panicked(what: &str, p: &(dyn std::any::Any + Send)) -> PyErr {
    internal_error(&format!("{}: {}", what, panic_message(p)))
}
