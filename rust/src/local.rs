//! The anytime local search (`--local-search`): from the best combination of a heuristic's
//! set, a tabu search over the lattice of combinations, within a budget of combinations.
//!
//! Large grasps (12–20 contacts) have optima that a pattern family learned on small grasps may
//! miss, and the family's best is often a local optimum of single-contact changes. The search
//! walks from it, one move at a time, to the best neighbour that is not tabu:
//!
//! * the neighbours of a combination are every change of one contact's state (2·nc) and every
//!   swap of the states of two contacts in different states (which keeps the pattern);
//! * a contact a move touched is tabu for a tenure drawn uniformly from ⌊0.4·nc⌋..=⌊0.6·nc⌋
//!   moves (at least 1), so the walk leaves local optima instead of cycling back; a move to a
//!   combination better than the best so far is always allowed, and when every neighbour is
//!   tabu the tabus are lifted;
//! * ties go to the first neighbour in the order above (contacts in order, states 1, 2, 3;
//!   then pairs in order), and the tenures come from a ChaCha generator with a fixed seed, so a
//!   search is reproducible and does not depend on the thread count.
//!
//! The new neighbours of a move are evaluated in parallel (the first ones in the order above,
//! as many as the budget allows), then the move is chosen from them in order, so the walk is
//! the same on any number of threads. Each distinct combination is evaluated once, through the
//! lanes like a search's ([`crate::search::evaluate_combinations`]: the bits of the combination
//! on its own), and counts against the budget, which never takes a row beyond BF's 3^nc
//! combinations. The search stops when the budget is spent, when no neighbour is left within
//! it, or after as many moves as the budget. The outcome keeps the set's best unless the walk
//! found a strictly better combination, and adds the walk's combinations to the set's counts
//! (some may be in the set too).

use crate::control::Control;
use crate::quasistatic::GraspTerms;
use crate::quasistatic::LANES;
use crate::search::{evaluate_combinations, Budget, Cancelled, Eval, Outcome, Partial, Scratch};
use crate::settings::Settings;
use crate::states::{CombinationSet, Heuristic};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Uniform};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::{Mutex, PoisonError};

/// The seed of the tenures' generator.
const SEED: u64 = 0x7ab0_5eed;

/// The combinations a local search of `budget` may evaluate after the set of `h` on a grasp of
/// `nc` contacts that enumerated `enumerated` combinations: the budget, but no more than BF's
/// 3^nc less the set's (the row never costs more than BF); none for BF (the ground truth) or
/// without a budget.
pub fn planned(local: Option<Budget>, h: Heuristic, nc: usize, enumerated: u64) -> u64 {
    match local {
        Some(b) if h != Heuristic::Bf && b != Budget::Exhaustive => b.enumerated(u64::MAX, nc).min(CombinationSet::bf(nc).count().saturating_sub(enumerated)),
        _ => 0,
    }
}

/// The distinct combinations a walk evaluated, with their qualities (−∞: no value).
struct Walk<'t, 'g> {
    terms: &'t GraspTerms<'g>,
    settings: &'t Settings,
    /// one scratch per thread at a time, kept across moves
    scratches: Mutex<Vec<Scratch>>,
    seen: HashMap<Vec<u8>, f64>,
    cap: u64,
    evaluated: u64,
    /// the counts of the evaluated combinations (its `best` unused)
    counts: Partial,
    /// the combinations to evaluate next, flat (nc states each), and their evaluations
    new: Vec<u8>,
    evals: Vec<Eval>,
}

/// The combinations a job of the walk evaluates (two rounds of the lanes).
const JOB: usize = 2 * LANES;

impl Walk<'_, '_> {
    /// Evaluate the combinations of `todo` not seen yet, in order, as many as the budget
    /// allows (in parallel, in the current rayon pool: each combination's bits do not depend
    /// on the thread or the scratch).
    fn evaluate<'s>(&mut self, todo: impl Iterator<Item = &'s [u8]>) {
        let nc = self.terms.grasp.nc;
        self.new.clear();
        for states in todo.filter(|s| !self.seen.contains_key(*s)).take((self.cap - self.evaluated) as usize) {
            self.new.extend_from_slice(states);
        }
        self.evals.clear();
        self.evals.resize(self.new.len() / nc, Eval::Inadmissible);
        self.new.par_chunks(JOB * nc).zip(self.evals.par_chunks_mut(JOB)).for_each(|(flat, out)| {
            let taken = self.scratches.lock().unwrap_or_else(PoisonError::into_inner).pop();
            let mut scratch = taken.unwrap_or_else(|| Scratch::new(self.terms));
            evaluate_combinations(self.terms, flat, self.settings, &mut scratch, out);
            self.scratches.lock().unwrap_or_else(PoisonError::into_inner).push(scratch);
        });
        for (states, &e) in self.new.chunks_exact(nc).zip(&self.evals) {
            self.evaluated += 1;
            let q = self.counts.tally(e).unwrap_or(f64::NEG_INFINITY);
            self.seen.insert(states.to_vec(), q);
        }
    }
}

/// A move: contact `i` to `state`, or (`j` given) the swap of contacts `i` and `j`.
#[derive(Clone, Copy)]
struct Move {
    i: usize,
    j: Option<usize>,
    state: u8,
}

impl Move {
    fn apply(&self, cur: &mut [u8]) {
        match self.j {
            None => cur[self.i] = self.state,
            Some(j) => cur.swap(self.i, j),
        }
    }
}

/// The neighbours of `cur` in their order: single changes (contacts in order, states 1, 2, 3),
/// then swaps of contacts in different states (pairs in order).
fn neighbours(cur: &[u8], moves: &mut Vec<Move>) {
    let nc = cur.len();
    moves.clear();
    for i in 0..nc {
        moves.extend((1..=3u8).filter(|&state| state != cur[i]).map(|state| Move { i, j: None, state }));
    }
    for i in 0..nc {
        moves.extend((i + 1..nc).filter(|&j| cur[i] != cur[j]).map(|j| Move { i, j: Some(j), state: 0 }));
    }
}

/// The move to take among `moves` (`states`: the neighbour each gives, `nc` digits each; every
/// neighbour within the budget evaluated): the best allowed one, with its quality; None when
/// every neighbour is tabu or unaffordable.
fn best_move(walk: &Walk<'_, '_>, moves: &[Move], states: &[u8], tabu_until: &[u64], it: u64, best: f64) -> Option<(f64, Move)> {
    let mut chosen: Option<(f64, Move)> = None;
    for (m, trial) in moves.iter().zip(states.chunks_exact(tabu_until.len())) {
        let Some(&q) = walk.seen.get(trial) else { continue };
        let free = tabu_until[m.i] < it && m.j.is_none_or(|j| tabu_until[j] < it);
        if (free || q > best) && chosen.is_none_or(|(c, _)| q > c) {
            chosen = Some((q, *m));
        }
    }
    chosen
}

/// The local search of at most `cap` combinations ([`planned`]) from the best of `start` (the
/// outcome of a set's search on `terms`; from all contacts in state 1 when the set had no
/// admissible combination).
pub fn refine(terms: &GraspTerms<'_>, start: Outcome, cap: u64, settings: &Settings, control: &Control) -> Result<Outcome, Cancelled> {
    let nc = terms.grasp.nc;
    let mut walk = Walk {
        terms,
        settings,
        scratches: Mutex::new(Vec::new()),
        seen: HashMap::new(),
        cap,
        evaluated: 0,
        counts: Partial::default(),
        new: Vec::new(),
        evals: Vec::new(),
    };
    let mut cur = start.best.clone().unwrap_or_else(|| vec![1; nc]);
    let mut best = match &start.best {
        Some(b) => {
            walk.seen.insert(b.clone(), start.pgr);
            (start.pgr, None)
        }
        None => {
            walk.evaluate(std::iter::once(cur.as_slice()));
            (walk.seen.get(&cur).copied().unwrap_or(f64::NEG_INFINITY), Some(cur.clone()))
        }
    };
    let tenure = Uniform::new_inclusive((2 * nc / 5).max(1) as u64, (3 * nc / 5).max(1) as u64).expect("a tenure range lo ≤ hi");
    let mut rng = StdRng::seed_from_u64(SEED);
    let mut tabu_until = vec![0u64; nc];
    // the moves from `cur` and, flat, the neighbour each gives
    let (mut moves, mut todo) = (Vec::new(), Vec::new());
    let mut reported = 0;
    let mut it = 0;
    while walk.evaluated < cap && it < cap && nc > 0 {
        it += 1;
        if control.cancelled() {
            return Err(Cancelled);
        }
        neighbours(&cur, &mut moves);
        todo.clear();
        for m in &moves {
            let at = todo.len();
            todo.extend_from_slice(&cur);
            m.apply(&mut todo[at..]);
        }
        walk.evaluate(todo.chunks_exact(nc));
        let chosen = match best_move(&walk, &moves, &todo, &tabu_until, it, best.0) {
            Some(m) => Some(m),
            // every neighbour tabu: the walk goes on as if none were
            None => {
                tabu_until.fill(0);
                best_move(&walk, &moves, &todo, &tabu_until, it, best.0)
            }
        };
        let Some((q, m)) = chosen else { break };
        m.apply(&mut cur);
        for k in std::iter::once(m.i).chain(m.j) {
            tabu_until[k] = it + tenure.sample(&mut rng);
        }
        if q > best.0 {
            best = (q, Some(cur.clone()));
        }
        control.add_combinations(walk.evaluated - reported);
        reported = walk.evaluated;
    }
    // the planned combinations not evaluated count as done, so that progress reaches its total
    control.add_combinations(cap - reported);
    let (pgr, best_states) = match best {
        (q, Some(states)) if q.is_finite() => (q, Some(states)),
        _ => (start.pgr, start.best),
    };
    Ok(Outcome {
        pgr,
        best: best_states,
        n_combinations: start.n_combinations + walk.evaluated,
        n_admissible: start.n_admissible + walk.counts.admissible,
        n_undetermined: start.n_undetermined + walk.counts.undetermined,
        n_failed: start.n_failed + walk.counts.failed,
        exhaustive: start.exhaustive,
    })
}
