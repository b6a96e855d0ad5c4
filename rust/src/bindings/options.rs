//! The options of the core's calls: the scoring options (`**options`), the budget, the load
//! (a weight, the `--max-mass` search) and the pose noise, each validated by its core type.

use super::convert::{dict, num, three, Conv};
use crate::capacity::MassSearch;
use crate::error::FieldError;
use crate::load::Weight;
use crate::noise::Noise;
use crate::objective::{Objective, Solver};
use crate::quasistatic::StateTwoFrame;
use crate::search::Budget;
use crate::settings::{Settings, DEFAULT_MAX_COMBINATIONS};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The scoring options of a call (`**options` of `evaluate`, `posegrid`, ...), by name; every
/// key must be known. Missing keys keep the core's defaults.
pub struct CallOptions {
    pub settings: Settings,
    pub threads: usize,
    pub max_combinations: u64,
    /// friction and force bounds (execution and posegrid calls)
    pub bounds: Bounds,
}

/// mu, fmin, fmax written into executed grasps.
#[derive(Clone, Copy, Debug)]
pub struct Bounds {
    pub mu: f64,
    pub fmin: f64,
    pub fmax: f64,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds { mu: crate::grasp::DEFAULT_MU, fmin: crate::grasp::DEFAULT_FMIN, fmax: crate::grasp::DEFAULT_FMAX }
    }
}

/// `{"mass_kg": m, "gravity": [gx, gy, gz] (m/s², default 0, 0, −9.81), "com_offset_mm": [x, y, z]
/// (object frame, default 0)}` or None (no load).
pub fn weight(d: Option<&Bound<'_, PyAny>>) -> Conv<Weight> {
    let mut w = Weight::default();
    if let Some(d) = d.filter(|d| !d.is_none()) {
        let d = dict(d, "weight")?;
        w.mass_kg = num(d, "mass_kg", 0.0)?;
        w.gravity = three(d, "gravity", w.gravity)?;
        w.com_offset_mm = three(d, "com_offset_mm", [0.0; 3])?;
    }
    w.validate()?;
    Ok(w)
}

/// `{"gravity": [gx, gy, gz] (m/s², default 0, 0, −9.81), "com_offset_mm": [x, y, z] (world
/// frame, default 0), "cap_kg": c (default 100)}`: the search of `--max-mass`.
pub fn mass_search(d: &Bound<'_, PyAny>) -> Conv<MassSearch> {
    let d = dict(d, "max_mass")?;
    let mut s = MassSearch::default();
    s.gravity = three(d, "gravity", s.gravity)?;
    s.com_offset_mm = three(d, "com_offset_mm", s.com_offset_mm)?;
    s.cap_kg = num(d, "cap_kg", s.cap_kg)?;
    s.validate().map_err(|m| FieldError::new("max_mass", m))?;
    Ok(s)
}

/// `{"pos_sigma_mm": [3], "rot_sigma": [3] (rad), "samples": n, "seed": s, "psi": ψ}` or None.
pub fn noise(d: Option<&Bound<'_, PyAny>>) -> Conv<Option<Noise>> {
    let Some(d) = d.filter(|d| !d.is_none()) else {
        return Ok(None);
    };
    let d = dict(d, "noise")?;
    let n = Noise {
        pos_sigma_mm: three(d, "pos_sigma_mm", [0.0; 3])?,
        rot_sigma: three(d, "rot_sigma", [0.0; 3])?,
        samples: num(d, "samples", 0)?,
        seed: num(d, "seed", 0)?,
        psi: num(d, "psi", 0.0)?,
    };
    n.validate()?;
    Ok(Some(n))
}

/// The option names [`call_options`] takes (a call takes the subset it documents).
pub const OPTION_NAMES: [&str; 11] =
    ["objective", "compat", "kg", "solver", "threads", "max_combinations", "mu", "fmin", "fmax", "budget_combinations", "budget_fraction"];

/// The budget of `--budget N` (`combinations`) or `--budget F` (`fraction` of BF's count);
/// neither: the whole set.
pub fn budget(combinations: Option<u64>, fraction: Option<f64>) -> Conv<Budget> {
    let b = match (combinations, fraction) {
        (None, None) => Budget::Exhaustive,
        (Some(n), None) => Budget::Combinations(n),
        (None, Some(f)) => Budget::FractionOfBf(f),
        (Some(_), Some(_)) => return Err(FieldError::new("budget", "give a number of combinations or a fraction, not both")),
    };
    b.validate().map_err(|m| FieldError::new("budget", m))?;
    Ok(b)
}

pub fn call_options(options: Option<&Bound<'_, PyDict>>, allowed: &[&str]) -> Conv<CallOptions> {
    let mut out = CallOptions { settings: Settings::default(), threads: 0, max_combinations: DEFAULT_MAX_COMBINATIONS, bounds: Bounds::default() };
    let Some(d) = options else { return Ok(out) };
    let (mut budget_n, mut budget_f) = (None, None);
    for (k, v) in d.iter() {
        let k: String = k.extract().map_err(|_| FieldError::new("options", "option names are strings"))?;
        if !allowed.contains(&k.as_str()) {
            return Err(FieldError::new(&k, format!("unknown option (this call takes {})", allowed.join(", "))));
        }
        let wrong = |what: &str| FieldError::new(&k, format!("must be {}", what));
        let name = |v: &Bound<'_, PyAny>| -> Conv<String> { v.extract().map_err(|_| wrong("a string")) };
        match k.as_str() {
            "objective" => {
                let s = name(&v)?;
                let names: Vec<_> = Objective::ALL.iter().map(|o| o.name()).collect();
                out.settings.objective =
                    Objective::parse(&s).ok_or_else(|| FieldError::new("objective", format!("unknown objective '{}' ({})", s, names.join(", "))))?;
            }
            "solver" => {
                let s = name(&v)?;
                let names: Vec<_> = Solver::ALL.iter().map(|o| o.name()).collect();
                out.settings.solver = Solver::parse(&s).ok_or_else(|| FieldError::new("solver", format!("unknown solver '{}' ({})", s, names.join(", "))))?;
            }
            "compat" => out.settings.frame = StateTwoFrame::from_compat(v.extract().map_err(|_| wrong("a bool"))?),
            "kg" => out.settings.kg = v.extract().map_err(|_| wrong("a non-negative integer"))?,
            "threads" => out.threads = v.extract().map_err(|_| wrong("a non-negative integer"))?,
            "max_combinations" => out.max_combinations = v.extract().map_err(|_| wrong("a non-negative integer"))?,
            "mu" => out.bounds.mu = v.extract().map_err(|_| wrong("a number"))?,
            "fmin" => out.bounds.fmin = v.extract().map_err(|_| wrong("a number"))?,
            "fmax" => out.bounds.fmax = v.extract().map_err(|_| wrong("a number"))?,
            "budget_combinations" => budget_n = v.extract::<Option<u64>>().map_err(|_| wrong("a non-negative integer"))?,
            "budget_fraction" => budget_f = v.extract::<Option<f64>>().map_err(|_| wrong("a number"))?,
            _ => unreachable!("listed in OPTION_NAMES"),
        }
    }
    out.settings.budget = budget(budget_n, budget_f)?;
    out.settings.validate()?;
    out.threads = crate::control::thread_count(out.threads)?;
    Ok(out)
}
