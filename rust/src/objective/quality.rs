//! The result of one quality evaluation.

/// The quality of one combination, or why there is none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Quality {
    Value(f64),
    /// The minimiser or the conic solver did not reach a solution (counted, not a maximum).
    Failed,
}
