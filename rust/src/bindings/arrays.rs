//! Rust → numpy: the arrays that the functions of `_core` return (the other way, Python objects
//! → crate types, is [`super::convert`]).

use crate::grasp::Array2;
use nalgebra::Vector3;
use numpy::PyArray2;
use pyo3::prelude::*;

/// Points (or vectors) as the rows of an n x 3 array.
pub fn points_rows(v: &[Vector3<f64>]) -> numpy::ndarray::Array2<f64> {
    numpy::ndarray::Array2::from_shape_fn((v.len(), 3), |(i, k)| v[i][k])
}

/// A row-major matrix of the crate as a 2-D numpy array.
pub fn matrix_array<'py>(py: Python<'py>, a: &Array2) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let arr = numpy::ndarray::Array2::from_shape_vec((a.rows, a.cols), a.data.clone()).map_err(|e| super::errors::internal_error(&e.to_string()))?;
    Ok(PyArray2::from_owned_array(py, arr))
}
