//! How combinations are scored: one settings object per call, with its defaults and
//! `validate()`. The names of the options (heuristics, objectives, solvers, frames) are the
//! enums' `ALL` and `name()`; the front end gets them, and these defaults, from the core.

use crate::error::FieldError;
use crate::objective::syngrasp::MinimiserSettings;
use crate::objective::{Objective, Solver};
use crate::quasistatic::StateTwoFrame;
use crate::search::Budget;

/// Contacts in state 1 for H2 / H3 by default (SPEC §5).
pub const DEFAULT_KG: usize = 3;
/// Largest enumeration evaluated without the user raising the limit.
pub const DEFAULT_MAX_COMBINATIONS: u64 = 20_000_000;

/// How combinations are scored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    pub objective: Objective,
    pub solver: Solver,
    /// the state-2 frame (`--compat syngrasp`: world z)
    pub frame: StateTwoFrame,
    /// contacts in state 1 for H2 / H3
    pub kg: usize,
    /// tolerances of the minimisers and the conic solver
    pub minimiser: MinimiserSettings,
    /// how much of each set is enumerated (`--budget`; default all of it)
    pub budget: Budget,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            objective: Objective::Syngrasp,
            solver: Solver::Newton,
            frame: StateTwoFrame::Normal,
            kg: DEFAULT_KG,
            minimiser: MinimiserSettings::default(),
            budget: Budget::Exhaustive,
        }
    }
}

impl Settings {
    pub fn validate(&self) -> Result<(), FieldError> {
        if self.kg == 0 {
            return Err(FieldError::new("kg", "must be at least 1"));
        }
        self.budget.validate().map_err(|m| FieldError::new("budget", m))?;
        self.minimiser.validate().map_err(|m| FieldError::new("minimiser", m))
    }
}
