//! The options of the core's calls: the scoring options (`**options`), the budget, the load
//! (a weight, the `--max-mass` search) and the pose noise, each validated by its core type.

use super::convert::{dict, num, three, Conv};
use crate::capacity::MassSearch;
use crate::control::{thread_limit, thread_range};
use crate::error::FieldError;
use crate::load::Weight;
use crate::noise::Noise;
use crate::objective::{Objective, Solver};
use crate::quasistatic::StateTwoFrame;
use crate::search::Budget;
use crate::settings::{Settings, DEFAULT_MAX_COMBINATIONS, MAX_KG};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt};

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
    Ok(s) // checked with the call's other extras (`batch::Extras::validate`)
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
pub const OPTION_NAMES: [&str; 11] = ["objective", "compat", "kg", "solver", "threads", "max_combinations", "mu", "fmin", "fmax", "budget", "local_search"];

/// The budget (`--budget`): None (the whole set), an integer N (at most N combinations) or a
/// float F (at most the fraction F of BF's 3^nc).
pub fn budget(v: Option<&Bound<'_, PyAny>>) -> Conv<Budget> {
    combinations("budget", v)
}

/// The local search's budget (`--local-search`, same forms as [`budget`]): None, no local search.
pub fn local_search(v: Option<&Bound<'_, PyAny>>) -> Conv<Option<Budget>> {
    Ok(match combinations("local_search", v)? {
        Budget::Exhaustive => None,
        b => Some(b),
    })
}

/// A number of combinations of option `field`: None (every one), an integer N or a fraction F
/// of BF's 3^nc.
fn combinations(field: &str, v: Option<&Bound<'_, PyAny>>) -> Conv<Budget> {
    let wrong = |v: &Bound<'_, PyAny>| FieldError::new(field, format!("a number of combinations N or a fraction F of BF's, got {}", shown(v)));
    let b = match v.filter(|v| !v.is_none()) {
        None => Budget::Exhaustive,
        Some(v) if v.is_instance_of::<PyBool>() => return Err(wrong(v)),
        Some(v) if v.is_instance_of::<PyInt>() => match v.extract::<u64>() {
            Ok(n) => Budget::Combinations(n),
            Err(_) => return Err(FieldError::new(field, format!("a number of combinations must be between 1 and {}, got {}", u64::MAX, shown(v)))),
        },
        Some(v) if v.is_instance_of::<PyFloat>() => Budget::FractionOfBf(v.extract().map_err(|_| wrong(v))?),
        Some(v) => return Err(wrong(v)),
    };
    b.validate().map_err(|m| FieldError::new(field, m))?;
    Ok(b)
}

/// A value as Python shows it (`repr`), for messages.
fn shown(v: &Bound<'_, PyAny>) -> String {
    v.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into())
}

/// The scoring options `options` (names in `allowed`), each checked by the rule of its core
/// type; mu, fmin and fmax given as None are each grasp's own (the bounds keep the defaults).
pub fn call_options(options: Option<&Bound<'_, PyDict>>, allowed: &[&str]) -> Conv<CallOptions> {
    let mut out = CallOptions { settings: Settings::default(), threads: 0, max_combinations: DEFAULT_MAX_COMBINATIONS, bounds: Bounds::default() };
    let Some(d) = options else { return Ok(out) };
    let mut given: [Option<f64>; 3] = [None; 3];
    for (k, v) in d.iter() {
        let k: String = k.extract().map_err(|_| FieldError::new("options", "option names are strings"))?;
        if !allowed.contains(&k.as_str()) {
            return Err(FieldError::new(&k, format!("unknown option (this call takes {})", allowed.join(", "))));
        }
        let wrong = |what: &str| FieldError::new(&k, format!("must be {}, got {}", what, shown(&v)));
        let name = |v: &Bound<'_, PyAny>| -> Conv<String> { v.extract().map_err(|_| wrong("a string")) };
        // an integer (a Python int beyond i128 saturates), checked against the option's range
        let count = |v: &Bound<'_, PyAny>, lo: i128, hi: i128, range: String| -> Conv<i128> {
            let n = match v.extract::<i128>() {
                _ if v.is_instance_of::<PyBool>() => return Err(wrong("an integer")),
                Ok(n) => n,
                Err(_) if v.is_instance_of::<PyInt>() => {
                    if v.gt(0).unwrap_or(false) {
                        i128::MAX
                    } else {
                        i128::MIN
                    }
                }
                Err(_) => return Err(wrong("an integer")),
            };
            if !(lo..=hi).contains(&n) {
                return Err(FieldError::new(&k, format!("must be between {}, got {}", range, shown(v))));
            }
            Ok(n)
        };
        let bound = |v: &Bound<'_, PyAny>| -> Conv<Option<f64>> { v.extract().map_err(|_| wrong("a number")) };
        match k.as_str() {
            "objective" => {
                let s = name(&v)?;
                let names: Vec<_> = Objective::ALL.iter().map(|o| o.name()).collect();
                out.settings.objective =
                    Objective::parse(&s).ok_or_else(|| FieldError::new("objective", format!("unknown value '{}' (choose from {})", s, names.join(", "))))?;
            }
            "solver" => {
                let s = name(&v)?;
                let names: Vec<_> = Solver::ALL.iter().map(|o| o.name()).collect();
                out.settings.solver =
                    Solver::parse(&s).ok_or_else(|| FieldError::new("solver", format!("unknown value '{}' (choose from {})", s, names.join(", "))))?;
            }
            "compat" => out.settings.frame = StateTwoFrame::from_compat(v.extract().map_err(|_| wrong("a bool"))?),
            "kg" => out.settings.kg = count(&v, 1, MAX_KG as i128, format!("1 and {}", MAX_KG))? as usize,
            "threads" => out.threads = count(&v, 0, thread_limit() as i128, thread_range())? as usize,
            "max_combinations" => out.max_combinations = count(&v, 1, u64::MAX as i128, format!("1 and {}", u64::MAX))? as u64,
            "mu" => given[0] = bound(&v)?,
            "fmin" => given[1] = bound(&v)?,
            "fmax" => given[2] = bound(&v)?,
            "budget" => out.settings.budget = budget(Some(&v))?,
            "local_search" => out.settings.local = local_search(Some(&v))?,
            _ => unreachable!("listed in OPTION_NAMES"),
        }
    }
    crate::grasp::check_given_bounds(given[0], given[1], given[2])?;
    let defaults = Bounds::default();
    out.bounds = Bounds { mu: given[0].unwrap_or(defaults.mu), fmin: given[1].unwrap_or(defaults.fmin), fmax: given[2].unwrap_or(defaults.fmax) };
    out.settings.validate()?;
    out.threads = crate::control::thread_count(out.threads)?;
    Ok(out)
}
