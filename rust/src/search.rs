//! PGR, PCR and the arg-max of a grasp over a combination set (SPEC §4c, §5), parallel over
//! chunks of the enumeration with rayon.
//!
//! Each rayon job gets its own [`Workspace`] and objective workspace; the model is shared
//! read-only. Chunks are reduced by (quality, then lowest index), so the arg-max is the first
//! best combination in enumeration order whatever the thread count, and every combination's
//! quality is computed the same way on every path (see [`crate::quasistatic`]).

use crate::grasp::Grasp;
use crate::objective::{self, Objective, ObjectiveWorkspace, Quality, Solver};
use crate::quasistatic::{Forces, Model, StateTwoFrame, Workspace};
use crate::states::{states_string, CombinationSet, Heuristic};
use rayon::prelude::*;
use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// How combinations are scored.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    pub objective: Objective,
    pub solver: Solver,
    pub frame: StateTwoFrame,
    /// contacts in state 1 for H2 / H3
    pub kg: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { objective: Objective::Syngrasp, solver: Solver::Newton, frame: StateTwoFrame::Normal, kg: 3 }
    }
}

/// Shared progress and cancellation of a running evaluation.
#[derive(Default)]
pub struct Control {
    pub cancel: AtomicBool,
    pub done: AtomicU64,
    pub total: AtomicU64,
    /// Fault injection for tests of the failure path: every search of the grasp with this
    /// index (in the batch) panics, as an internal error would.
    pub inject_panic: Option<usize>,
}

impl Control {
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// The evaluation of one combination.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Eval {
    Inadmissible,
    Failed,
    Value(f64),
}

/// Per-thread scratch space for one grasp.
pub struct Scratch {
    pub forces: Workspace,
    pub objective: ObjectiveWorkspace,
}

impl Scratch {
    pub fn new(model: &Model<'_>) -> Self {
        Scratch { forces: Workspace::new(model), objective: ObjectiveWorkspace::new(model.grasp) }
    }
}

/// Structural check, quasistatic maps and quality of one combination.
pub fn evaluate_combination(model: &Model<'_>, states: &[u8], settings: &Settings, s: &mut Scratch) -> Eval {
    match s.forces.forces(model, states) {
        Forces::Inadmissible => Eval::Inadmissible,
        Forces::Failed => Eval::Failed,
        Forces::Ready => {
            let map = s.forces.force_map();
            match objective::quality(model.grasp, &map, settings.objective, settings.solver, &mut s.objective) {
                Quality::Value(v) => Eval::Value(v),
                Quality::Failed => Eval::Failed,
            }
        }
    }
}

/// The PCR (quality of the all-state-1 combination, SPEC §4c) and, for H1, which contacts the
/// PCR optimum puts within 1° of the normal or of the cone surface.
pub struct Pcr {
    pub value: f64,
    pub h1_fixed: Vec<bool>,
}

/// H1's angular margin (1°).
const H1_MARGIN: f64 = std::f64::consts::PI / 180.0;

pub fn pcr(model: &Model<'_>, settings: &Settings) -> Pcr {
    let g = model.grasp;
    let ones = vec![1u8; g.nc];
    let mut s = Scratch::new(model);
    let value = match evaluate_combination(model, &ones, settings, &mut s) {
        Eval::Value(v) => v,
        _ if settings.objective == Objective::Margin => f64::NAN,
        _ => 0.0,
    };
    // H1 uses the SynGrasp-index optimum of the PCR combination (SPEC §5).
    let mut h1_fixed = vec![false; g.nc];
    if s.forces.forces(model, &ones) == Forces::Ready {
        let map = s.forces.force_map();
        if let Quality::Value(_) = objective::syngrasp::newton(g, &map, &mut s.objective.newton) {
            let y = &s.objective.newton.y;
            let cone = g.mu.atan();
            for kc in map.kept {
                let mut l = nalgebra::Vector3::new(map.lam0[kc.row], map.lam0[kc.row + 1], map.lam0[kc.row + 2]);
                for c in 0..map.r {
                    for a in 0..3 {
                        l[a] += map.e(kc.row + a, c) * y[c];
                    }
                }
                let nr = l.norm();
                if nr > 0.0 {
                    let ang = (l.dot(&g.normals[kc.contact]) / nr).clamp(-1.0, 1.0).acos();
                    h1_fixed[kc.contact] = ang < H1_MARGIN || ang > cone - H1_MARGIN;
                }
            }
        }
    }
    Pcr { value, h1_fixed }
}

/// The combination set of a heuristic for this grasp.
pub fn combination_set(h: Heuristic, nc: usize, kg: usize, pcr: &Pcr) -> CombinationSet {
    match h {
        Heuristic::H1 => CombinationSet::h1(&pcr.h1_fixed),
        _ => CombinationSet::for_heuristic(h, nc, kg).expect("set of a grasp-independent heuristic"),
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
    /// admissible combinations whose maps or solve failed (scored as inadmissible)
    pub n_failed: u64,
}

impl Outcome {
    pub fn best_string(&self) -> String {
        self.best.as_deref().map(states_string).unwrap_or_default()
    }
}

/// The search was stopped through [`Control::cancel`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cancelled;

#[derive(Clone, Copy)]
struct Partial {
    best: Option<(f64, u64)>,
    admissible: u64,
    failed: u64,
}

fn better(a: Option<(f64, u64)>, b: Option<(f64, u64)>) -> Option<(f64, u64)> {
    match (a, b) {
        (None, x) | (x, None) => x,
        (Some(x), Some(y)) => {
            if y.0 > x.0 || (y.0 == x.0 && y.1 < x.1) {
                Some(y)
            } else {
                Some(x)
            }
        }
    }
}

const CHECK_EVERY: u64 = 256;

/// Maximise the quality over `set` (in the current rayon pool).
pub fn search(model: &Model<'_>, set: &CombinationSet, settings: &Settings, control: &Control) -> Result<Outcome, Cancelled> {
    let n = set.count();
    // chunks do not depend on the thread count
    let chunk = (n / 256).clamp(64, 1 << 14);
    let nchunks = n.div_ceil(chunk);
    let partial = (0..nchunks)
        .into_par_iter()
        .map_init(
            || Scratch::new(model),
            |scratch, ci| {
                let start = ci * chunk;
                let len = chunk.min(n - start);
                let mut p = Partial { best: None, admissible: 0, failed: 0 };
                if control.cancelled() {
                    return p;
                }
                let mut cur = set.cursor(start);
                let mut reported = 0;
                for k in 0..len {
                    if k > 0 {
                        cur.advance();
                        if k % CHECK_EVERY == 0 {
                            control.done.fetch_add(k - reported, Ordering::Relaxed);
                            reported = k;
                            if control.cancelled() {
                                return p;
                            }
                        }
                    }
                    match evaluate_combination(model, cur.states(), settings, scratch) {
                        Eval::Inadmissible => {}
                        Eval::Failed => {
                            p.admissible += 1;
                            p.failed += 1;
                        }
                        Eval::Value(q) => {
                            p.admissible += 1;
                            if p.best.is_none_or(|(b, _)| q > b) {
                                p.best = Some((q, start + k));
                            }
                        }
                    }
                }
                control.done.fetch_add(len - reported, Ordering::Relaxed);
                p
            },
        )
        .reduce(
            || Partial { best: None, admissible: 0, failed: 0 },
            |a, b| Partial { best: better(a.best, b.best), admissible: a.admissible + b.admissible, failed: a.failed + b.failed },
        );
    if control.cancelled() {
        return Err(Cancelled);
    }
    let (pgr, best) = match partial.best {
        Some((q, idx)) => (q, Some(set.cursor(idx).states().to_vec())),
        // no admissible combination: the SynGrasp index of every evaluated combination is 0
        // (SPEC §3); the margin of an inadmissible combination is undefined, so PGR is NaN
        None => (if settings.objective == Objective::Margin { f64::NAN } else { 0.0 }, None),
    };
    Ok(Outcome { pgr, best, n_combinations: n, n_admissible: partial.admissible, n_failed: partial.failed })
}

/// The message of a caught panic payload.
pub fn panic_message(p: &(dyn Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Run `f`, turning a panic into the error text of a results row.
fn caught<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| format!("internal error: {}", panic_message(p.as_ref())))
}

/// One row of a batch evaluation.
#[derive(Clone, Debug)]
pub struct Row {
    pub grasp_index: usize,
    pub heuristic: Heuristic,
    pub pgr: f64,
    pub pcr: f64,
    pub best_states: String,
    pub n_contacts: usize,
    pub n_combinations: u64,
    pub n_admissible: u64,
    pub n_failed: u64,
    pub seconds: f64,
    /// Why this (grasp, heuristic) pair has no result (an internal error caught in it); the
    /// numbers are then NaN / 0 and the batch goes on.
    pub error: Option<String>,
}

/// Why a batch did not finish.
#[derive(Clone, Debug, PartialEq)]
pub enum BatchError {
    /// A set larger than the allowed number of combinations (nothing was evaluated).
    Limit { index: usize, heuristic: Heuristic, count: u64, limit: u64 },
    Cancelled,
}

/// Evaluate every (grasp, heuristic) pair, grasp-major. All sets are sized first, so a batch
/// over the limit is refused before any work; then pairs run one after the other, each
/// parallel over its combinations (so `seconds` is the wall time of that pair alone). A panic
/// inside one grasp's PCR or one pair's search is caught there: that pair gets a row with
/// [`Row::error`] set and the batch goes on.
pub fn evaluate_batch(
    grasps: &[Grasp],
    heuristics: &[Heuristic],
    settings: &Settings,
    max_combinations: u64,
    control: &Control,
) -> Result<Vec<Row>, BatchError> {
    let models: Vec<Model<'_>> = grasps.iter().map(|g| Model::new(g, settings.frame)).collect();
    let pcrs: Vec<Result<(Pcr, f64), String>> = models
        .par_iter()
        .map(|m| {
            caught(|| {
                let t = Instant::now();
                let p = pcr(m, settings);
                (p, t.elapsed().as_secs_f64())
            })
        })
        .collect();
    let mut plans = Vec::with_capacity(grasps.len() * heuristics.len());
    let mut total: u64 = 0;
    for (i, (g, p)) in grasps.iter().zip(&pcrs).enumerate() {
        for &h in heuristics {
            let set = match p {
                Ok((p, _)) => caught(|| combination_set(h, g.nc, settings.kg, p)),
                Err(e) if h == Heuristic::H1 => Err(e.clone()),
                Err(_) => Ok(CombinationSet::for_heuristic(h, g.nc, settings.kg).expect("grasp-independent set")),
            };
            if let Ok(set) = &set {
                if set.count() > max_combinations {
                    return Err(BatchError::Limit { index: i, heuristic: h, count: set.count(), limit: max_combinations });
                }
                total = total.saturating_add(set.count());
            }
            plans.push((i, h, set));
        }
    }
    control.total.fetch_add(total, Ordering::Relaxed);
    let mut rows = Vec::with_capacity(plans.len());
    for (i, h, set) in plans {
        let t = Instant::now();
        let done_before = control.done.load(Ordering::Relaxed);
        let out = match &set {
            Err(e) => Err(e.clone()),
            Ok(set) => caught(|| {
                if control.inject_panic == Some(i) {
                    panic!("injected fault in grasp {} ({})", i, h);
                }
                search(&models[i], set, settings, control)
            }),
        };
        let out = match out {
            Ok(r) => Ok(r.map_err(|_| BatchError::Cancelled)?),
            Err(e) => {
                // count the pair's combinations as done, so that progress still reaches the total
                let count = set.as_ref().map_or(0, |s| s.count());
                let seen = control.done.load(Ordering::Relaxed) - done_before;
                control.done.fetch_add(count.saturating_sub(seen), Ordering::Relaxed);
                Err(e)
            }
        };
        let mut seconds = t.elapsed().as_secs_f64();
        let pcr = match &pcrs[i] {
            Ok((p, s)) => {
                if h == Heuristic::H1 {
                    seconds += s;
                }
                p.value
            }
            Err(_) => f64::NAN,
        };
        let n_combinations = set.as_ref().map_or(0, |s| s.count());
        rows.push(match out {
            Ok(out) => Row {
                grasp_index: i,
                heuristic: h,
                pgr: out.pgr,
                pcr,
                best_states: out.best_string(),
                n_contacts: grasps[i].nc,
                n_combinations: out.n_combinations,
                n_admissible: out.n_admissible,
                n_failed: out.n_failed,
                seconds,
                error: None,
            },
            Err(e) => Row {
                grasp_index: i,
                heuristic: h,
                pgr: f64::NAN,
                pcr,
                best_states: String::new(),
                n_contacts: grasps[i].nc,
                n_combinations,
                n_admissible: 0,
                n_failed: 0,
                seconds,
                error: Some(e),
            },
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::six_contacts;

    fn run(model: &Model<'_>, set: &CombinationSet, st: &Settings, threads: usize) -> Outcome {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| search(model, set, st, &Control::default())).unwrap()
    }

    #[test]
    fn bf_is_the_plain_maximum_whatever_the_threads() {
        let g = six_contacts();
        for frame in [StateTwoFrame::Normal, StateTwoFrame::SyngraspZ] {
            let st = Settings { frame, ..Settings::default() };
            let model = Model::new(&g, frame);
            let set = CombinationSet::bf(g.nc);
            let one = run(&model, &set, &st, 1);
            let two = run(&model, &set, &st, 2);
            assert_eq!(one, two);
            assert!(one.pgr > 1.0, "the fixture should hold: pgr {}", one.pgr);
            // every combination from a fresh workspace: same bits, same maximum, same arg-max
            let mut best: Option<(f64, Vec<u8>)> = None;
            let mut admissible = 0;
            let mut cur = set.cursor(0);
            loop {
                let mut s = Scratch::new(&model);
                match evaluate_combination(&model, cur.states(), &st, &mut s) {
                    Eval::Value(q) => {
                        admissible += 1;
                        if best.as_ref().is_none_or(|b| q > b.0) {
                            best = Some((q, cur.states().to_vec()));
                        }
                    }
                    Eval::Failed => admissible += 1,
                    Eval::Inadmissible => {}
                }
                if !cur.advance() {
                    break;
                }
            }
            let best = best.unwrap();
            assert_eq!(one.pgr.to_bits(), best.0.to_bits());
            assert_eq!(one.best.as_deref(), Some(&best.1[..]));
            assert_eq!(one.n_admissible, admissible);
        }
    }

    #[test]
    fn heuristics_never_beat_bf() {
        let g = six_contacts();
        for objective in [Objective::Syngrasp, Objective::Margin] {
            let st = Settings { objective, ..Settings::default() };
            let model = Model::new(&g, st.frame);
            let p = pcr(&model, &st);
            let bf = run(&model, &CombinationSet::bf(g.nc), &st, 2);
            for h in [Heuristic::H1, Heuristic::H2, Heuristic::H3, Heuristic::H4] {
                let o = run(&model, &combination_set(h, g.nc, 3, &p), &st, 2);
                assert!(o.pgr.is_nan() || o.pgr <= bf.pgr, "{:?} {} > bf {}", h, o.pgr, bf.pgr);
            }
        }
    }

    #[test]
    fn cancel_stops_the_search() {
        let g = six_contacts();
        let st = Settings::default();
        let model = Model::new(&g, st.frame);
        let control = Control::default();
        control.cancel.store(true, Ordering::Relaxed);
        assert_eq!(search(&model, &CombinationSet::bf(g.nc), &st, &control), Err(Cancelled));
    }
}

#[cfg(test)]
mod no_alloc {
    use super::*;
    use crate::alloc_counter::allocations;
    use crate::fixtures::six_contacts;

    #[test]
    fn the_hot_loop_allocates_nothing() {
        let g = six_contacts();
        for frame in [StateTwoFrame::Normal, StateTwoFrame::SyngraspZ] {
            let st = Settings { frame, ..Settings::default() };
            let model = Model::new(&g, frame);
            for set in [CombinationSet::bf(g.nc), CombinationSet::h3(g.nc, 3), CombinationSet::h4(g.nc)] {
                let mut scratch = Scratch::new(&model);
                let mut cur = set.cursor(0);
                let before = allocations();
                let mut admissible = 0;
                loop {
                    if let Eval::Value(_) = evaluate_combination(&model, cur.states(), &st, &mut scratch) {
                        admissible += 1;
                    }
                    if !cur.advance() {
                        break;
                    }
                }
                assert_eq!(allocations(), before, "allocations in the combination loop");
                assert!(admissible > 0);
            }
        }
    }
}
