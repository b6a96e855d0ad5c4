//! The local search after a set (`--local-search`): never worse than the set's best nor better
//! than BF, within its budget, reproducible whatever the threads, counted in the rows and the
//! progress, not after BF, cancellable; and it finds what single-contact hill climbing misses.

mod common;

use common::vizzy_grasp;
use pgr::batch::{evaluate_batch, plan};
use pgr::control::Control;
use pgr::local::{planned, refine};
use pgr::score::Scorer;
use pgr::search::{evaluate_combination, Budget, Cancelled, Eval, Scratch};
use pgr::settings::Settings;
use pgr::states::{CombinationSet, Heuristic};

/// Nine contacts on the four fingers of the Vizzy hand.
fn nine() -> pgr::grasp::Grasp {
    vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.5), (3, 3, 0.5), (4, 3, 0.5), (1, 2, 0.5), (2, 2, 0.5), (3, 2, 0.5), (4, 2, 0.5), (2, 1, 0.5)])
}

fn rows(g: &pgr::grasp::Grasp, hs: &[Heuristic], st: &Settings, threads: usize) -> Vec<pgr::batch::Row> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| evaluate_batch(std::slice::from_ref(g), hs, st, u64::MAX, &Control::default())).unwrap()
}

#[test]
fn the_walk_keeps_the_sets_best_or_betters_it_within_its_budget() {
    let g = nine();
    let hs = [Heuristic::Bf, Heuristic::H2, Heuristic::H4];
    let plain = rows(&g, &hs, &Settings::default(), 2);
    let bf = plain[0].pgr;
    for cap in [1u64, 10, 200, 2000] {
        let st = Settings { local: Some(Budget::Combinations(cap)), ..Settings::default() };
        let one = rows(&g, &hs, &st, 1);
        let two = rows(&g, &hs, &st, 2);
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(
                (a.pgr.to_bits(), &a.best_states, a.n_combinations, a.n_admissible),
                (b.pgr.to_bits(), &b.best_states, b.n_combinations, b.n_admissible)
            );
        }
        // BF rows are the ground truth: no walk after them
        assert_eq!((one[0].pgr.to_bits(), one[0].n_combinations), (bf.to_bits(), plain[0].n_combinations));
        for (r, p) in one.iter().zip(&plain).skip(1) {
            assert!(r.pgr >= p.pgr && r.pgr <= bf, "{}: {} after a set's {} (bf {})", r.heuristic, r.pgr, p.pgr, bf);
            let walked = r.n_combinations - p.n_combinations;
            assert!((1..=cap).contains(&walked), "{}: {} combinations walked, budget {}", r.heuristic, walked, cap);
            assert!(r.n_admissible >= p.n_admissible && r.n_admissible - p.n_admissible <= walked);
            assert_eq!(r.exhaustive, p.exhaustive);
            // the row's best is the combination with the row's quality
            let states: Vec<u8> = r.best_states.bytes().map(|b| b - b'0').collect();
            let scorer = Scorer::new(&g, &st);
            let mut s = Scratch::new(&scorer.terms);
            assert_eq!(evaluate_combination(&scorer.terms, &states, &st, &mut s), Eval::Value(r.pgr));
            if r.pgr == p.pgr {
                assert_eq!(r.best_states, p.best_states, "a walk that finds nothing better keeps the set's best");
            }
        }
    }
}

/// The best of repeated best single-contact changes from `start`: a local optimum of single
/// changes.
fn climb(scorer: &Scorer<'_>, st: &Settings, start: &[u8], from: f64) -> f64 {
    let mut s = Scratch::new(&scorer.terms);
    let (mut cur, mut best) = (start.to_vec(), from);
    loop {
        let mut next: Option<(f64, Vec<u8>)> = None;
        for i in 0..cur.len() {
            for state in 1..=3u8 {
                let mut t = cur.clone();
                t[i] = state;
                if let Eval::Value(q) = evaluate_combination(&scorer.terms, &t, st, &mut s) {
                    if q > next.as_ref().map_or(best, |n| n.0) {
                        next = Some((q, t));
                    }
                }
            }
        }
        match next {
            Some((q, t)) => (best, cur) = (q, t),
            None => return best,
        }
    }
}

#[test]
fn the_walk_leaves_local_optima_of_single_changes() {
    let g = nine();
    let plain = rows(&g, &[Heuristic::Bf, Heuristic::H2, Heuristic::H3, Heuristic::H4], &Settings::default(), 2);
    let st = Settings { local: Some(Budget::FractionOfBf(0.1)), ..Settings::default() };
    let scorer = Scorer::new(&g, &st);
    let (mut stuck, mut reached) = (0, 0);
    for (h, p) in [Heuristic::H2, Heuristic::H3, Heuristic::H4].into_iter().zip(&plain[1..]) {
        let start: Vec<u8> = p.best_states.bytes().map(|b| b - b'0').collect();
        let climbed = climb(&scorer, &st, &start, p.pgr);
        let walked = rows(&g, &[h], &st, 2);
        assert!(walked[0].n_combinations - p.n_combinations <= 1968);
        if climbed < plain[0].pgr {
            stuck += 1;
            // where hill climbing stops short of BF's optimum, the walk goes beyond it
            assert!(walked[0].pgr > climbed, "{}: the walk's {} is not above the climb's {}", h, walked[0].pgr, climbed);
            if walked[0].pgr == plain[0].pgr {
                reached += 1;
                assert_eq!(walked[0].best_states, plain[0].best_states);
            }
        }
    }
    println!("{} of {} sets stuck for hill climbing reach bf", reached, stuck);
    assert!(stuck >= 2 && reached >= 1, "the fixture should have sets whose best climbs to a local optimum below bf's ({} stuck, {} reached)", stuck, reached);
}

#[test]
fn the_plan_and_the_progress_count_the_walks() {
    let g = nine();
    let hs = [Heuristic::Bf, Heuristic::H4];
    let local = Some(Budget::Combinations(500));
    let h4 = CombinationSet::h4(9).count();
    assert_eq!(planned(local, Heuristic::Bf, 9, 19683), 0);
    assert_eq!(planned(local, Heuristic::H4, 9, h4), 500);
    assert_eq!(planned(Some(Budget::FractionOfBf(0.01)), Heuristic::H4, 9, h4), 196);
    assert_eq!(planned(None, Heuristic::H4, 9, h4), 0);
    // never beyond BF's combinations
    assert_eq!(planned(Some(Budget::Combinations(1 << 40)), Heuristic::H4, 9, h4), 19683 - h4);
    assert_eq!(planned(local, Heuristic::H1, 9, 19683), 0);
    let sets = 19683 + CombinationSet::h4(9).count();
    assert_eq!(plan(&[9], &hs, &[], 3, (Budget::Exhaustive, local), u64::MAX), Ok(sets + 500));
    let st = Settings { local, ..Settings::default() };
    let control = Control::default();
    evaluate_batch(std::slice::from_ref(&g), &hs, &st, u64::MAX, &control).unwrap();
    assert_eq!(control.progress(), (sets + 500, sets + 500));
}

#[test]
fn a_row_never_costs_more_than_bf() {
    let g = vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.5), (3, 3, 0.5), (4, 3, 0.5)]);
    let st = Settings { local: Some(Budget::Combinations(1000)), ..Settings::default() };
    let rows = rows(&g, &[Heuristic::Bf, Heuristic::H2, Heuristic::H4], &st, 1);
    for r in &rows {
        assert!(r.n_combinations <= 81, "{}: {} combinations", r.heuristic, r.n_combinations);
    }
    assert!(rows[1].n_combinations > CombinationSet::h2(4, 3).count(), "h2 walks");
}

#[test]
fn a_budget_is_needed_and_checked() {
    for (local, field) in [(Budget::Exhaustive, "local_search"), (Budget::Combinations(0), "local_search"), (Budget::FractionOfBf(1.5), "local_search")] {
        let st = Settings { local: Some(local), ..Settings::default() };
        assert_eq!(st.validate().unwrap_err().field, field, "{:?}", local);
    }
    assert!(Settings { local: Some(Budget::FractionOfBf(0.03)), ..Settings::default() }.validate().is_ok());
}

#[test]
fn a_stopped_walk_is_cancelled() {
    let g = nine();
    let st = Settings::default();
    let scorer = Scorer::new(&g, &st);
    let set = CombinationSet::h4(9);
    let out = scorer.search_set(Heuristic::H4, &set, &st, u64::MAX, &Control::default()).unwrap();
    let control = Control::default();
    control.stop();
    assert_eq!(refine(&scorer.terms, out, 100, &st, &control), Err(Cancelled));
}
