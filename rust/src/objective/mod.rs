//! The quality of one combination (SPEC §4), given its reachable forces `λ0 + E y`.
//!
//! * [`syngrasp`] — the SynGrasp index `1 / min_y V(y)` (SPEC §4a), by a damped Newton method
//!   (default) or by Clarabel's conic form of the same minimum.
//! * [`margin`] — the conic margin index `max t` (SPEC §4b), by Clarabel.

pub mod margin;
pub mod syngrasp;

use crate::grasp::Grasp;
use crate::quasistatic::ForceMap;

/// Which quality to compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    Syngrasp,
    Margin,
}

impl Objective {
    pub fn parse(s: &str) -> Option<Objective> {
        match s {
            "syngrasp" => Some(Objective::Syngrasp),
            "margin" => Some(Objective::Margin),
            _ => None,
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Objective::Syngrasp => "syngrasp",
            Objective::Margin => "margin",
        }
    }
}

/// How the SynGrasp index is minimised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Solver {
    Newton,
    Clarabel,
}

impl Solver {
    pub fn parse(s: &str) -> Option<Solver> {
        match s {
            "newton" => Some(Solver::Newton),
            "clarabel" => Some(Solver::Clarabel),
            _ => None,
        }
    }
}

/// The result of one quality evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Quality {
    Value(f64),
    /// The minimiser or the conic solver did not reach a solution (counted, not a maximum).
    Failed,
}

/// Per-thread scratch space of the objectives (sized for the grasp, reused).
pub struct ObjectiveWorkspace {
    pub newton: syngrasp::NewtonWorkspace,
}

impl ObjectiveWorkspace {
    pub fn new(grasp: &Grasp) -> Self {
        ObjectiveWorkspace { newton: syngrasp::NewtonWorkspace::new(grasp.nz) }
    }
}

/// Quality of the combination whose forces are `map`.
pub fn quality(grasp: &Grasp, map: &ForceMap<'_>, objective: Objective, solver: Solver, ws: &mut ObjectiveWorkspace) -> Quality {
    match objective {
        Objective::Syngrasp => match solver {
            Solver::Newton => syngrasp::newton(grasp, map, &mut ws.newton),
            Solver::Clarabel => syngrasp::conic(grasp, map, &mut ws.newton),
        },
        Objective::Margin => margin::solve(grasp, map),
    }
}

/// An orthonormal tangent basis of the plane normal to `n`.
pub(crate) fn tangents(n: &nalgebra::Vector3<f64>) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
    let a = if n.x.abs() < 0.9 { nalgebra::Vector3::x() } else { nalgebra::Vector3::y() };
    let t1 = n.cross(&a).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}
