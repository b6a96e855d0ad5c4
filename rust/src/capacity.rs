//! The load a grasp holds (`evaluate --max-mass`): the mass at which it first fails as
//! its weight grows from 0 along gravity.
//!
//! *Failure* is the same for both objectives: no combination of the heuristic's set has a force
//! distribution that meets every constraint of SPEC §4 (normal force ≥ fmin, |λ| ≤ fmax, inside
//! the friction cone), i.e. the margin PGR (SPEC §4b, Clarabel) is negative or nothing is
//! admissible. These are exactly the constraints σ ≤ 0 that the SynGrasp index penalises; the
//! index itself never reaches 0 (its barrier is finite past σ = −k), so it cannot mark the point.
//!
//! The search: the margin PGR at 0 (a grasp that fails unloaded holds 0 kg), then at masses
//! growing geometrically from [`MassSearch::start_kg`] by [`MassSearch::growth`] up to the cap;
//! between the last mass held and the first that fails, bisection to
//! [`MassSearch::resolution_kg`]. PGR need not be monotone in the mass (a load can press a
//! contact harder), so the march from 0 finds the first failure unless the grasp fails and
//! recovers again between two consecutive probes (a window narrower than the growth factor).
//! A grasp that holds the cap is reported at the cap.

use crate::control::Control;
use crate::error::FieldError;
use crate::grasp::Grasp;
use crate::load::Weight;
use crate::objective::Objective;
use crate::score::{ScoreError, Scorer};
use crate::settings::Settings;
use crate::states::{Heuristic, Pattern};

/// How the mass is searched (the defaults are documented in the README).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassSearch {
    /// gravity (m/s², world frame) and centre-of-mass offset (mm, world frame)
    pub gravity: [f64; 3],
    pub com_offset_mm: [f64; 3],
    /// the first mass probed after 0
    pub start_kg: f64,
    /// ratio of consecutive probes of the march
    pub growth: f64,
    /// the bracket's width at the end of the bisection
    pub resolution_kg: f64,
    /// the largest mass probed; a grasp that holds it is reported at it
    pub cap_kg: f64,
}

pub const DEFAULT_MASS_CAP_KG: f64 = 100.0;

impl Default for MassSearch {
    fn default() -> Self {
        MassSearch {
            gravity: crate::load::DEFAULT_GRAVITY,
            com_offset_mm: [0.0; 3],
            start_kg: 0.001,
            growth: 1.25,
            resolution_kg: 0.001,
            cap_kg: DEFAULT_MASS_CAP_KG,
        }
    }
}

impl MassSearch {
    /// Finite gravity, not zero, and offset; a cap from `start_kg` to 1e9 kg; growth > 1, start
    /// and resolution > 0. The error names the field: `gravity`, `com_offset_mm`, `cap_kg`, `search`.
    pub fn validate(&self) -> Result<(), FieldError> {
        Weight { mass_kg: 0.0, gravity: self.gravity, com_offset_mm: self.com_offset_mm }.validate()?;
        if self.gravity.iter().all(|&g| g == 0.0) {
            return Err(FieldError::new("gravity", "must not be zero: no mass would load the grasp"));
        }
        if !(self.cap_kg >= self.start_kg && self.cap_kg <= 1e9) {
            return Err(FieldError::new("cap_kg", format!("must be between {} and 1e9 kg, got {:?}", self.start_kg, self.cap_kg)));
        }
        if !(self.growth > 1.0 && self.growth.is_finite() && self.start_kg > 0.0 && self.resolution_kg > 0.0) {
            return Err(FieldError::new("search", "growth > 1, start and resolution > 0"));
        }
        Ok(())
    }
}

/// The outcome of the search for one (grasp, heuristic) pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaxMass {
    /// the largest mass found held, kg (the cap when `capped`)
    pub kg: f64,
    /// the first failing mass found, ≤ `kg` + the resolution (NaN when capped)
    pub fails_kg: f64,
    /// whether the grasp still held at the cap
    pub capped: bool,
    /// margin searches made
    pub probes: u32,
}

/// The margin PGR of `grasp` loaded with its own wrench plus the weight of `kg` (its
/// combinations are added to the progress total before they are searched).
#[allow(clippy::too_many_arguments)]
pub fn margin_under(
    grasp: &Grasp,
    kg: f64,
    search: &MassSearch,
    h: Heuristic,
    patterns: &[Pattern],
    settings: &Settings,
    limit: u64,
    control: &Control,
) -> Result<f64, ScoreError> {
    let w = Weight { mass_kg: kg, gravity: search.gravity, com_offset_mm: search.com_offset_mm }.wrench();
    let mut g = grasp.clone();
    for (a, b) in g.wrench.iter_mut().zip(w) {
        *a += b;
    }
    let st = Settings { objective: Objective::Margin, ..*settings };
    let scorer = Scorer::new(&g, &st);
    let set = scorer.set_with(h, st.kg, patterns);
    control.plan_combinations(st.budget.enumerated(set.count(), set.nc()));
    Ok(scorer.search_set(h, &set, &st, limit, control)?.pgr)
}

/// The largest mass the grasp holds with the set of `h` (see the module documentation).
pub fn max_mass(
    grasp: &Grasp,
    h: Heuristic,
    patterns: &[Pattern],
    settings: &Settings,
    search: &MassSearch,
    limit: u64,
    control: &Control,
) -> Result<MaxMass, ScoreError> {
    let mut probes = 0;
    let holds = |kg: f64, probes: &mut u32| -> Result<bool, ScoreError> {
        *probes += 1;
        // NaN (nothing admissible) fails too
        Ok(margin_under(grasp, kg, search, h, patterns, settings, limit, control)? >= 0.0)
    };
    if !holds(0.0, &mut probes)? {
        return Ok(MaxMass { kg: 0.0, fails_kg: 0.0, capped: false, probes });
    }
    let (mut lo, mut hi) = (0.0, search.start_kg.min(search.cap_kg));
    loop {
        if !holds(hi, &mut probes)? {
            break;
        }
        if hi >= search.cap_kg {
            return Ok(MaxMass { kg: search.cap_kg, fails_kg: f64::NAN, capped: true, probes });
        }
        lo = hi;
        hi = (hi * search.growth).min(search.cap_kg);
    }
    while hi - lo > search.resolution_kg {
        let mid = 0.5 * (lo + hi);
        if holds(mid, &mut probes)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(MaxMass { kg: lo, fails_kg: hi, capped: false, probes })
}
