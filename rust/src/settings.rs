//! How combinations are scored: one settings object per call, with its defaults and
//! `validate()`. The names of the options (heuristics, objectives, solvers, frames) are the
//! enums' `ALL` and `name()`; the front end gets them, and these defaults, from the core.

use crate::error::FieldError;
use crate::objective::syngrasp::MinimiserSettings;
use crate::objective::{Objective, Solver};
use crate::quasistatic::StateTwoFrame;
use crate::states::CombinationSet;

/// Contacts in state 1 for H2 / H3 by default (SPEC §5).
pub const DEFAULT_KG: usize = 3;
/// Largest enumeration evaluated without the user raising the limit.
pub const DEFAULT_MAX_COMBINATIONS: u64 = 20_000_000;
/// Largest `kg` (a 32-bit count of contacts, far beyond any grasp).
pub const MAX_KG: usize = 1 << 32;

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
    /// the local search after each set but BF's (`--local-search`, [`crate::local`]): its
    /// budget of combinations; None: no local search
    pub local: Option<Budget>,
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
            local: None,
        }
    }
}

impl Settings {
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(1..=MAX_KG).contains(&self.kg) {
            return Err(FieldError::new("kg", format!("must be between 1 and {}, got {}", MAX_KG, self.kg)));
        }
        self.budget.validate().map_err(|m| FieldError::new("budget", m))?;
        match self.local {
            Some(Budget::Exhaustive) => {
                return Err(FieldError::new("local_search", "a local search needs a budget: a number of combinations N or a fraction F of BF's"))
            }
            Some(b) => b.validate().map_err(|m| FieldError::new("local_search", m))?,
            None => {}
        }
        self.minimiser.validate().map_err(|m| FieldError::new("minimiser", m))
    }
}

/// How much of a set a search enumerates (`--budget`): all of it, or a prefix of it in its
/// enumeration order (a learned heuristic's order is by training frequency, so a prefix is an
/// anytime estimate).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Budget {
    /// the whole set
    #[default]
    Exhaustive,
    /// at most this many combinations (≥ 1)
    Combinations(u64),
    /// at most this fraction (0 < f ≤ 1) of BF's 3^nc combinations, rounded down, at least 1
    FractionOfBf(f64),
}

impl Budget {
    /// The combinations enumerated of a set of `count` combinations of `nc` contacts.
    pub fn enumerated(&self, count: u64, nc: usize) -> u64 {
        let cap = match *self {
            Budget::Exhaustive => return count,
            Budget::Combinations(n) => n.max(1),
            // a u64 cast saturates; 3^nc is exact in f64 up to nc = 33
            Budget::FractionOfBf(f) => ((CombinationSet::bf(nc).count() as f64 * f).floor() as u64).max(1),
        };
        count.min(cap)
    }

    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Budget::Combinations(0) => Err(format!("a number of combinations must be between 1 and {}, got 0", u64::MAX)),
            Budget::FractionOfBf(f) if !(f > 0.0 && f <= 1.0) => Err(format!("a fraction of BF's combinations must be in (0, 1], got {:?}", f)),
            _ => Ok(()),
        }
    }
}
