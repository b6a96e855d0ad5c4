//! The quality of one combination (SPEC §4), given its reachable forces `λ0 + E y`.
//!
//! * [`index`] — the SynGrasp index `V(y)` itself (SPEC §4a); `index_lanes`, the same V for the
//!   Newton minimiser, four contacts per lane register;
//! * [`syngrasp`] — its minimisers: damped Newton (default) and Clarabel's conic form;
//! * [`margin`] — the conic margin index `max t` (SPEC §4b), by Clarabel;
//! * [`conic`] — the Clarabel row builder, settings, run and status rule both conic programs share.
//!
//! Dependencies run one way: `margin → conic`, `syngrasp → index, index_lanes, conic`,
//! `index_lanes → index`; nothing calls back.

pub mod conic;
pub mod index;
mod index_lanes;
pub mod margin;
pub mod syngrasp;

use crate::grasp::Grasp;
use crate::quasistatic::ForceMap;
use syngrasp::{MinimiserSettings, NewtonWorkspace};

/// The quality of one combination, or why there is none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Quality {
    Value(f64),
    /// The minimiser or the conic solver did not reach a solution (counted, not a maximum).
    Failed,
}

/// Which quality to compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    Syngrasp,
    Margin,
}

impl Objective {
    /// Every objective, by name (the front end's vocabulary).
    pub const ALL: [Objective; 2] = [Objective::Syngrasp, Objective::Margin];

    pub fn parse(s: &str) -> Option<Objective> {
        Self::ALL.into_iter().find(|o| o.name() == s)
    }
    pub fn name(&self) -> &'static str {
        match self {
            Objective::Syngrasp => "syngrasp",
            Objective::Margin => "margin",
        }
    }
    /// PGR when no combination is admissible: the SynGrasp index of an inadmissible
    /// combination is 0 (SPEC §3); the margin of one is undefined (NaN).
    pub fn empty_value(&self) -> f64 {
        match self {
            Objective::Syngrasp => 0.0,
            Objective::Margin => f64::NAN,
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
    pub const ALL: [Solver; 2] = [Solver::Newton, Solver::Clarabel];

    pub fn parse(s: &str) -> Option<Solver> {
        Self::ALL.into_iter().find(|o| o.name() == s)
    }
    pub fn name(&self) -> &'static str {
        match self {
            Solver::Newton => "newton",
            Solver::Clarabel => "clarabel",
        }
    }
}

/// Per-thread scratch space of the objectives (sized for the grasp, reused).
pub struct ObjectiveWorkspace {
    pub newton: NewtonWorkspace,
    /// Clarabel solvers of the margin objective by problem shape
    pub conic: conic::SolverCache,
}

impl ObjectiveWorkspace {
    pub fn new(grasp: &Grasp) -> Self {
        ObjectiveWorkspace { newton: NewtonWorkspace::new(grasp.nz, grasp.nc), conic: conic::SolverCache::new() }
    }
    /// Resize for a grasp with `nz` synergies (allocates only when it grows).
    pub fn fit(&mut self, grasp: &Grasp) {
        let (nz, nc) = self.newton.size();
        if nz < grasp.nz || nc < grasp.nc {
            self.newton = NewtonWorkspace::new(grasp.nz.max(nz), grasp.nc.max(nc));
        }
    }
}

/// Quality of the combination whose forces are `map`.
pub fn quality(grasp: &Grasp, map: &ForceMap<'_>, objective: Objective, solver: Solver, st: &MinimiserSettings, ws: &mut ObjectiveWorkspace) -> Quality {
    match objective {
        Objective::Syngrasp => match solver {
            Solver::Newton => syngrasp::newton(grasp, map, &mut ws.newton, &st.newton),
            Solver::Clarabel => syngrasp::conic(grasp, map, &mut ws.newton, st),
        },
        Objective::Margin => margin::solve(grasp, map, &st.conic, Some(&mut ws.conic)),
    }
}
