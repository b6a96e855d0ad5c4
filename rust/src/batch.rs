//! The batch service behind `pgr evaluate`: every (grasp, heuristic) pair of a call, grasp-major,
//! with the combination limit checked before any work, progress, timing, and a panic inside
//! one grasp caught there (that pair gets an error row and the batch goes on).
//!
//! Grasps are scored one after the other, each pair parallel over its combinations (so
//! `seconds` is the wall time of that pair alone); a grasp's quasistatic terms exist only while
//! it is scored, so the memory of a call is that of its grasps plus one grasp's terms.

use crate::capacity::{max_mass, MassSearch, MaxMass};
use crate::control::Control;
use crate::error::{panic_message, FieldError};
use crate::grasp::Grasp;
use crate::score::{check_limit, ScoreError, Scorer};
use crate::search::Budget;
use crate::settings::Settings;
use crate::states::{CombinationSet, Heuristic, Pattern};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

/// One row of a batch evaluation.
#[derive(Clone, Debug)]
pub struct Row {
    pub grasp_index: usize,
    /// the heuristic's position in the call's list (learned heuristics are told apart by it)
    pub position: usize,
    pub heuristic: Heuristic,
    pub pgr: f64,
    pub pcr: f64,
    pub best_states: String,
    pub n_contacts: usize,
    pub n_combinations: u64,
    pub n_admissible: u64,
    pub n_failed: u64,
    /// combinations of rank 6 refused as not numerically determined
    pub n_undetermined: u64,
    pub seconds: f64,
    /// whether the whole set was enumerated (false: the budget stopped it)
    pub exhaustive: bool,
    /// BF rows of a profiled batch: the grasp's pattern profile ([`Scorer::profile`])
    pub profile: Option<Vec<f64>>,
    /// with [`Extras::max_mass`]: the largest mass the pair holds ([`crate::capacity`])
    pub max_mass: Option<MaxMass>,
    /// Why this (grasp, heuristic) pair has no result (an internal error caught in it); the
    /// numbers are then NaN / 0 and the batch goes on.
    pub error: Option<String>,
}

/// Why a batch did not finish.
#[derive(Clone, Debug, PartialEq)]
pub enum BatchError {
    /// A set larger than the allowed number of combinations (nothing was evaluated, or, for an
    /// H1 set, which is known only once its grasp's PCR is, nothing after it).
    Limit {
        index: usize,
        /// the heuristic's position in the call's list
        position: usize,
        heuristic: Heuristic,
        count: u64,
        limit: u64,
    },
    /// H2 / H3 put `kg` contacts in state 1, more than grasp `index` has.
    TooFewContacts {
        index: usize,
        heuristic: Heuristic,
        nc: usize,
        kg: usize,
    },
    Cancelled,
}

/// Run `f`, turning a panic into the error text of a results row.
fn caught<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| format!("internal error: {}", panic_message(p.as_ref())))
}

/// The patterns of each heuristic of a batch: the k-th [`Heuristic::Learned`] takes
/// `patterns[k]` (none left: no patterns, the set is BF), the others none.
pub fn learned_patterns<'p>(heuristics: &[Heuristic], patterns: &'p [Vec<Pattern>]) -> Vec<&'p [Pattern]> {
    let mut next = patterns.iter();
    heuristics.iter().map(|&h| if h == Heuristic::Learned { next.next().map_or(&[][..], |p| p.as_slice()) } else { &[][..] }).collect()
}

/// The combinations the grasp-independent sets of a batch enumerate (within `budget`), refused
/// above `limit`, and the local searches of `local` after them: grasps given by their contact
/// counts, the k-th learned heuristic's set from `patterns[k]`. H1 sets (≤ BF) are known only
/// when evaluated.
pub fn plan(
    contacts: &[usize],
    heuristics: &[Heuristic],
    patterns: &[Vec<Pattern>],
    kg: usize,
    (budget, local): (Budget, Option<Budget>),
    limit: u64,
) -> Result<u64, BatchError> {
    let sets = learned_patterns(heuristics, patterns);
    let mut total: u64 = 0;
    for (index, &nc) in contacts.iter().enumerate() {
        for (position, (&h, patterns)) in heuristics.iter().zip(&sets).enumerate() {
            if matches!(h, Heuristic::H2 | Heuristic::H3) && kg > nc {
                return Err(BatchError::TooFewContacts { index, heuristic: h, nc, kg });
            }
            if let Some(set) = CombinationSet::for_heuristic_with(h, nc, kg, patterns) {
                let n = budget.enumerated(set.count(), nc);
                check_limit(h, n, limit).map_err(|_| BatchError::Limit { index, position, heuristic: h, count: n, limit })?;
                total = total.saturating_add(n).saturating_add(crate::local::planned(local, h, nc, n));
            }
        }
    }
    Ok(total)
}

fn error_row(i: usize, (position, h): (usize, Heuristic), nc: usize, pcr: f64, n_combinations: u64, seconds: f64, e: String) -> Row {
    Row {
        grasp_index: i,
        position,
        heuristic: h,
        pgr: f64::NAN,
        pcr,
        best_states: String::new(),
        n_contacts: nc,
        n_combinations,
        n_admissible: 0,
        n_failed: 0,
        n_undetermined: 0,
        seconds,
        exhaustive: false,
        profile: None,
        max_mass: None,
        error: Some(e),
    }
}

/// Evaluate every (grasp, heuristic) pair, grasp-major.
pub fn evaluate_batch(
    grasps: &[Grasp],
    heuristics: &[Heuristic],
    settings: &Settings,
    max_combinations: u64,
    control: &Control,
) -> Result<Vec<Row>, BatchError> {
    evaluate_batch_with(grasps, heuristics, &[], settings, max_combinations, control)
}

/// [`evaluate_batch`] with the patterns of the learned heuristics ([`learned_patterns`]).
pub fn evaluate_batch_with(
    grasps: &[Grasp],
    heuristics: &[Heuristic],
    patterns: &[Vec<Pattern>],
    settings: &Settings,
    max_combinations: u64,
    control: &Control,
) -> Result<Vec<Row>, BatchError> {
    evaluate_batch_full(grasps, heuristics, patterns, settings, max_combinations, &Extras::default(), control)
}

/// What a batch computes beyond the PGR of each pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Extras {
    /// every BF row also carries its grasp's pattern profile (one more BF per grasp, outside
    /// the row's `seconds`; not with a budget)
    pub profile: bool,
    /// every row also carries the largest mass its pair holds (outside the row's `seconds`)
    pub max_mass: Option<MassSearch>,
}

impl Extras {
    /// The pattern profile comes with the bf rows, and needs every combination (no budget).
    pub fn validate(&self, heuristics: &[Heuristic], budget: Budget) -> Result<(), FieldError> {
        if self.profile && !heuristics.contains(&Heuristic::Bf) {
            return Err(FieldError::new("profile", "the pattern profile comes with the bf rows: add the heuristic bf"));
        }
        if self.profile && budget != Budget::Exhaustive {
            return Err(FieldError::new("budget", "the pattern profile needs every combination: drop the budget or the profile"));
        }
        match &self.max_mass {
            Some(m) => m.validate(),
            None => Ok(()),
        }
    }
}

/// [`evaluate_batch_with`] with the [`Extras`].
pub fn evaluate_batch_full(
    grasps: &[Grasp],
    heuristics: &[Heuristic],
    patterns: &[Vec<Pattern>],
    settings: &Settings,
    max_combinations: u64,
    extras: &Extras,
    control: &Control,
) -> Result<Vec<Row>, BatchError> {
    let profile = extras.profile;
    let contacts: Vec<usize> = grasps.iter().map(|g| g.nc).collect();
    let planned = plan(&contacts, heuristics, patterns, settings.kg, (settings.budget, settings.local), max_combinations)?;
    let profiled = if profile && heuristics.contains(&Heuristic::Bf) {
        contacts.iter().map(|&nc| CombinationSet::bf(nc).count()).fold(0u64, u64::saturating_add)
    } else {
        0
    };
    control.add_total(planned.saturating_add(profiled));
    let sets = learned_patterns(heuristics, patterns);
    let mut rows = Vec::with_capacity(grasps.len() * heuristics.len());
    for (i, g) in grasps.iter().enumerate() {
        if control.cancelled() {
            return Err(BatchError::Cancelled);
        }
        let scorer = caught(|| Scorer::new(g, settings));
        for (position, (&h, &patterns)) in heuristics.iter().zip(&sets).enumerate() {
            let t = Instant::now();
            let done_before = control.progress().0;
            let (pcr, set) = match &scorer {
                Ok(s) => (s.pcr.value, caught(|| s.set_with(h, settings.kg, patterns))),
                Err(e) => (
                    f64::NAN,
                    if h == Heuristic::H1 {
                        Err(e.clone())
                    } else {
                        Ok(CombinationSet::for_heuristic_with(h, g.nc, settings.kg, patterns).expect("grasp-independent set"))
                    },
                ),
            };
            let count = set.as_ref().map_or(0, |s| settings.budget.enumerated(s.count(), g.nc));
            let walk = crate::local::planned(settings.local, h, g.nc, count);
            if h == Heuristic::H1 {
                if let Ok(set) = &set {
                    check_limit(h, set.count(), max_combinations).map_err(|_| BatchError::Limit {
                        index: i,
                        position,
                        heuristic: h,
                        count,
                        limit: max_combinations,
                    })?;
                    control.add_total(count.saturating_add(walk));
                }
            }
            let out = match (&scorer, &set) {
                (Ok(s), Ok(set)) => caught(|| {
                    if control.fault_at(i) {
                        panic!("injected fault in grasp {} ({})", i, h);
                    }
                    s.search_counted(h, set, count, settings, control)
                }),
                (Err(e), _) | (_, Err(e)) => Err(e.clone()),
            };
            let mut seconds = t.elapsed().as_secs_f64();
            if let (Ok(s), Heuristic::H1) = (&scorer, h) {
                seconds += s.pcr_seconds;
            }
            let mut row = match out {
                Ok(Ok(out)) => Row {
                    grasp_index: i,
                    position,
                    heuristic: h,
                    pgr: out.pgr,
                    pcr,
                    best_states: out.best_string(),
                    n_contacts: g.nc,
                    n_combinations: out.n_combinations,
                    n_admissible: out.n_admissible,
                    n_failed: out.n_failed,
                    n_undetermined: out.n_undetermined,
                    seconds,
                    exhaustive: out.exhaustive,
                    profile: None,
                    max_mass: None,
                    error: None,
                },
                Ok(Err(_)) => return Err(BatchError::Cancelled),
                Err(e) => {
                    // count the pair's combinations as done, so that progress still reaches the total
                    let seen = control.progress().0 - done_before;
                    control.add_done(count.saturating_add(walk).saturating_sub(seen));
                    error_row(i, (position, h), g.nc, pcr, count, seconds, e)
                }
            };
            if profile && h == Heuristic::Bf {
                match (&scorer, row.error.is_none()) {
                    (Ok(s), true) => match caught(|| s.profile(settings, control)) {
                        Ok(Ok(p)) => row.profile = Some(p),
                        Ok(Err(_)) => return Err(BatchError::Cancelled),
                        Err(e) => row = error_row(i, (position, h), g.nc, pcr, count, seconds, e),
                    },
                    // an error row has no profile; its combinations count as done
                    _ => control.add_done(CombinationSet::bf(g.nc).count()),
                }
            }
            if let (Some(search), Ok(_), None) = (&extras.max_mass, &scorer, &row.error) {
                match caught(|| max_mass(g, h, patterns, settings, search, max_combinations, control)) {
                    Ok(Ok(m)) => row.max_mass = Some(m),
                    Ok(Err(ScoreError::Cancelled)) => return Err(BatchError::Cancelled),
                    Ok(Err(ScoreError::Limit { heuristic, count, limit })) => return Err(BatchError::Limit { index: i, position, heuristic, count, limit }),
                    Err(e) => row = error_row(i, (position, h), g.nc, pcr, count, seconds, e),
                }
            }
            rows.push(row);
        }
    }
    Ok(rows)
}
