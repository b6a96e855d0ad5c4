//! The maximum of the quality over a combination set (SPEC §4c, §5), parallel over chunks of
//! the enumeration with rayon.
//!
//! Each rayon job gets its own [`Scratch`]; the grasp's terms are shared read-only. Chunks are
//! reduced by (quality, then lowest index), so the arg-max is the first best combination in
//! enumeration order whatever the thread count, and every combination's quality is computed
//! the same way on every path (see [`crate::quasistatic`]).

use crate::control::Control;
use crate::objective::{self, ObjectiveWorkspace, Quality};
use crate::quasistatic::{Forces, GraspTerms, Refusal, Workspace, LANES};
pub use crate::settings::Budget;
use crate::settings::Settings;
use crate::states::{states_string, CombinationSet};
use rayon::prelude::*;
use std::sync::{Mutex, PoisonError};

/// The evaluation of one combination.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Eval {
    Inadmissible,
    /// of rank 6 but not numerically determined ([`crate::quasistatic::DETERMINED_TOL`]):
    /// inadmissible, counted apart
    Undetermined,
    Failed,
    Value(f64),
}

/// Per-thread scratch space: the quasistatic workspace and the objectives' (both bound to, or
/// sized for, the grasp of the terms they last served; see [`Workspace::bind`]).
pub struct Scratch {
    pub forces: Workspace,
    pub objective: ObjectiveWorkspace,
}

impl Scratch {
    pub fn new(terms: &GraspTerms<'_>) -> Self {
        Scratch { forces: Workspace::new(terms), objective: ObjectiveWorkspace::new(terms.grasp) }
    }

    /// Serve `terms` (a no-op when it already does).
    #[inline]
    pub fn bind(&mut self, terms: &GraspTerms<'_>) {
        if self.forces.bound_to() != terms.id() {
            self.forces.bind(terms);
            self.objective.fit(terms.grasp);
        }
    }
}

/// Structural check, quasistatic maps and quality of one combination.
pub fn evaluate_combination(terms: &GraspTerms<'_>, states: &[u8], settings: &Settings, s: &mut Scratch) -> Eval {
    s.bind(terms);
    let forces = s.forces.forces(terms, states);
    quality_of(terms, forces, settings, s)
}

/// The evaluation of a combination whose maps gave `forces` (its force map in `s.forces`).
#[inline]
fn quality_of(terms: &GraspTerms<'_>, forces: Forces, settings: &Settings, s: &mut Scratch) -> Eval {
    match forces {
        Forces::Inadmissible => Eval::Inadmissible,
        Forces::Undetermined => Eval::Undetermined,
        Forces::Failed => Eval::Failed,
        Forces::Ready => {
            let map = s.forces.force_map();
            match objective::quality(terms.grasp, &map, settings.objective, settings.solver, &settings.minimiser, &mut s.objective) {
                Quality::Value(v) => Eval::Value(v),
                Quality::Failed => Eval::Failed,
            }
        }
    }
}

/// The outcome of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// max quality; with no admissible combination 0 (syngrasp) or NaN (margin)
    pub pgr: f64,
    /// arg-max states, None when no combination was admissible
    pub best: Option<Vec<u8>>,
    pub n_combinations: u64,
    /// combinations that passed the structural check (SPEC §3 step 4)
    pub n_admissible: u64,
    /// combinations of rank 6 refused as not numerically determined (not in `n_admissible`)
    pub n_undetermined: u64,
    /// admissible combinations whose maps or solve failed (scored as inadmissible)
    pub n_failed: u64,
    /// whether the whole set was enumerated (false: a budget stopped it)
    pub exhaustive: bool,
}

impl Outcome {
    pub fn best_string(&self) -> String {
        self.best.as_deref().map(states_string).unwrap_or_default()
    }
}

/// The search was stopped through [`Control::stop`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cancelled;

/// The partial result of a range of the enumeration; partials merge associatively.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Partial {
    /// best quality and its (lowest) index in the enumeration
    pub best: Option<(f64, u64)>,
    pub admissible: u64,
    pub failed: u64,
    pub undetermined: u64,
}

impl Partial {
    /// Count one evaluation (admissible, failed, undetermined); its quality when it has one.
    #[inline]
    pub fn tally(&mut self, e: Eval) -> Option<f64> {
        match e {
            Eval::Inadmissible => None,
            Eval::Undetermined => {
                self.undetermined += 1;
                None
            }
            Eval::Failed => {
                self.admissible += 1;
                self.failed += 1;
                None
            }
            Eval::Value(q) => {
                self.admissible += 1;
                Some(q)
            }
        }
    }

    /// The merge of two partials: the better best (ties: the lower index), counts added.
    pub fn merge(self, other: Partial) -> Partial {
        let best = match (self.best, other.best) {
            (None, x) | (x, None) => x,
            (Some(x), Some(y)) => Some(if y.0 > x.0 || (y.0 == x.0 && y.1 < x.1) { y } else { x }),
        };
        Partial {
            best,
            admissible: self.admissible + other.admissible,
            failed: self.failed + other.failed,
            undetermined: self.undetermined + other.undetermined,
        }
    }
}

// chunk indices (u64) are cast to usize for rayon's indexed ranges
const _: () = assert!(usize::BITS >= u64::BITS);

/// Progress is reported and cancellation checked every this many combinations.
const CHECK_EVERY: u64 = 256;

/// Combinations `start..start + len` of `set`, sequentially, in one scratch.
///
/// Admitted combinations wait in the workspace's lanes ([`Workspace::admit`]) and are mapped
/// and scored [`LANES`] at a time, in enumeration order; each gets the bits it gets on its own
/// ([`evaluate_combination`]), so the partial is the one of a combination-by-combination loop.
fn search_range(terms: &GraspTerms<'_>, set: &CombinationSet, start: u64, len: u64, settings: &Settings, control: &Control, scratch: &mut Scratch) -> Partial {
    let mut p = Partial::default();
    if control.cancelled() || len == 0 {
        return p;
    }
    scratch.bind(terms);
    scratch.forces.clear_lanes();
    let mut waiting = [0u64; LANES];
    let mut cur = set.cursor(start);
    let mut reported = 0;
    for k in 0..len {
        if k > 0 {
            cur.advance();
            if k % CHECK_EVERY == 0 {
                control.add_combinations(k - reported);
                reported = k;
                if control.cancelled() {
                    scratch.forces.clear_lanes();
                    return p;
                }
            }
        }
        match scratch.forces.admit(terms, cur.states()) {
            Ok(()) => {
                waiting[scratch.forces.pending() - 1] = start + k;
                if scratch.forces.lanes_full() {
                    score_waiting(terms, settings, scratch, &waiting, &mut p);
                }
            }
            Err(Refusal::Undetermined) => p.undetermined += 1,
            Err(Refusal::RankDeficient) => {}
        }
    }
    score_waiting(terms, settings, scratch, &waiting, &mut p);
    control.add_combinations(len - reported);
    p
}

/// Map and score the combinations waiting in the lanes, in order: `each(lane, evaluation)`.
fn score_lanes(terms: &GraspTerms<'_>, settings: &Settings, s: &mut Scratch, mut each: impl FnMut(usize, Eval)) {
    let n = s.forces.pending();
    if n == 0 {
        return;
    }
    s.forces.run_lanes(terms);
    for lane in 0..n {
        let forces = s.forces.lane_forces(terms, lane);
        each(lane, quality_of(terms, forces, settings, s));
    }
    s.forces.clear_lanes();
}

/// Map and score the combinations waiting in the lanes (their indices in `waiting`), in order,
/// into `p`.
fn score_waiting(terms: &GraspTerms<'_>, settings: &Settings, s: &mut Scratch, waiting: &[u64; LANES], p: &mut Partial) {
    score_lanes(terms, settings, s, |lane, e| {
        if let Some(q) = p.tally(e) {
            if p.best.is_none_or(|(b, _)| q > b) {
                p.best = Some((q, waiting[lane]));
            }
        }
    });
}

/// The evaluations of the combinations of `flat` (nc states each), in order, into `out` (one
/// per combination): [`evaluate_combination`]'s, through the lanes like a search's.
pub fn evaluate_combinations(terms: &GraspTerms<'_>, flat: &[u8], settings: &Settings, s: &mut Scratch, out: &mut [Eval]) {
    debug_assert_eq!(flat.len(), out.len() * terms.grasp.nc);
    s.bind(terms);
    s.forces.clear_lanes();
    let mut waiting = [0usize; LANES];
    for (k, states) in flat.chunks_exact(terms.grasp.nc).enumerate() {
        out[k] = match s.forces.admit(terms, states) {
            Ok(()) => {
                waiting[s.forces.pending() - 1] = k;
                Eval::Inadmissible // scored with its lane's
            }
            Err(Refusal::Undetermined) => Eval::Undetermined,
            Err(Refusal::RankDeficient) => Eval::Inadmissible,
        };
        if s.forces.lanes_full() {
            score_lanes(terms, settings, s, |lane, e| out[waiting[lane]] = e);
        }
    }
    score_lanes(terms, settings, s, |lane, e| out[waiting[lane]] = e);
}

/// The partial of combinations `start..stop` of `set` (clamped to the set), in the current rayon
/// pool: a unit of work whose partials merge ([`Partial::merge`]) into the search of the whole
/// set, bit for bit, however the set is split.
pub fn search_span(terms: &GraspTerms<'_>, set: &CombinationSet, start: u64, stop: u64, settings: &Settings, control: &Control) -> Result<Partial, Cancelled> {
    let n = set.count();
    let stop = stop.min(n);
    let start = start.min(stop);
    // chunks do not depend on the thread count (nor on the span: they follow the set's grid)
    let chunk = (n / 256).clamp(64, 1 << 14);
    // chunk indices as usize (an indexed range), so that rayon splits it down to one chunk per
    // job (`with_max_len(1)`): a thread that runs out of work steals single chunks. Left to its
    // default, rayon stops splitting after a few levels and a thread whose part of the set is
    // cheaper idles at the end (1 → 2 threads 1.83x on the synthetic 12-contact BF; 1.94–1.99x
    // so). A job takes a scratch from the span's pool and gives it back: one per thread at a
    // time, kept across chunks (its prefix sums and Clarabel solvers stay warm; a scratch's
    // state never changes a result).
    let (first, last) = ((start / chunk) as usize, stop.div_ceil(chunk) as usize);
    let pool: Mutex<Vec<Scratch>> = Mutex::new(Vec::new());
    let partial = (first..last)
        .into_par_iter()
        .with_max_len(1)
        .map(|ci| {
            let taken = pool.lock().unwrap_or_else(PoisonError::into_inner).pop();
            let mut scratch = taken.unwrap_or_else(|| Scratch::new(terms));
            let ci = ci as u64;
            let a = (ci * chunk).max(start);
            let b = ci.saturating_add(1).saturating_mul(chunk).min(stop);
            let p = search_range(terms, set, a, b - a, settings, control, &mut scratch);
            pool.lock().unwrap_or_else(PoisonError::into_inner).push(scratch);
            p
        })
        .reduce(Partial::default, Partial::merge);
    if control.cancelled() {
        return Err(Cancelled);
    }
    Ok(partial)
}

/// The states of a partial's best combination in `set`.
pub fn best_states(set: &CombinationSet, partial: &Partial) -> Option<Vec<u8>> {
    partial.best.map(|(_, idx)| set.cursor(idx).states().to_vec())
}

/// A partial with the states of its best combination: what the search of a range hands back,
/// merged without the set (for ranges searched apart, e.g. on the workers of a cluster).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Span {
    pub partial: Partial,
    pub best: Option<Vec<u8>>,
}

impl Span {
    /// [`Partial::merge`], the winner's states carried along.
    pub fn merge(self, other: Span) -> Span {
        let partial = self.partial.merge(other.partial);
        let best = if partial.best == self.partial.best { self.best } else { other.best };
        Span { partial, best }
    }

    /// The outcome of the search of the first `n_combinations` of a set of `set_count` whose
    /// ranges merged into this span.
    pub fn outcome(self, n_combinations: u64, set_count: u64, settings: &Settings) -> Outcome {
        let pgr = self.partial.best.map_or(settings.objective.empty_value(), |(q, _)| q);
        Outcome {
            pgr,
            best: self.best,
            n_combinations,
            n_admissible: self.partial.admissible,
            n_undetermined: self.partial.undetermined,
            n_failed: self.partial.failed,
            exhaustive: n_combinations == set_count,
        }
    }
}

/// Maximise the quality over `set` (in the current rayon pool).
pub fn search(terms: &GraspTerms<'_>, set: &CombinationSet, settings: &Settings, control: &Control) -> Result<Outcome, Cancelled> {
    search_prefix(terms, set, set.count(), settings, control)
}

/// Maximise the quality over the first `n` (≤ `set.count()`) combinations of `set`.
pub fn search_prefix(terms: &GraspTerms<'_>, set: &CombinationSet, n: u64, settings: &Settings, control: &Control) -> Result<Outcome, Cancelled> {
    debug_assert!(n <= set.count());
    let partial = search_span(terms, set, 0, n, settings, control)?;
    Ok(Span { best: best_states(set, &partial), partial }.outcome(n, set.count(), settings))
}
