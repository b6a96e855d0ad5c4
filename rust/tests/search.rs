//! The parallel search (SPEC §4c): BF is the plain maximum whatever the threads, heuristics never
//! beat it, cancellation; a workspace bound to its terms; the solver-status rule.

mod common;

use common::{six_contacts, vizzy_grasp, vizzy_parts};
use pgr::control::Control;
use pgr::objective::conic::{is_solution, ConicSettings};
use pgr::objective::syngrasp::{MinimiserSettings, NewtonSettings};
use pgr::objective::{Objective, Solver};
use pgr::quasistatic::{GraspTerms, StateTwoFrame};
use pgr::score::{pcr, Scorer};
use pgr::search::{self, evaluate_combination, search, search_span, Cancelled, Eval, Outcome, Scratch, Span};
use pgr::settings::Settings;
use pgr::states::{CombinationSet, Heuristic};

fn run(terms: &GraspTerms<'_>, set: &CombinationSet, st: &Settings, threads: usize) -> Outcome {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| search(terms, set, st, &Control::default())).unwrap()
}

/// Every combination of `set` with its evaluation, each from a fresh scratch.
fn each(terms: &GraspTerms<'_>, set: &CombinationSet, st: &Settings) -> Vec<(Vec<u8>, Eval)> {
    let mut out = vec![];
    let mut cur = set.cursor(0);
    loop {
        let mut s = Scratch::new(terms);
        out.push((cur.states().to_vec(), evaluate_combination(terms, cur.states(), st, &mut s)));
        if !cur.advance() {
            break;
        }
    }
    out
}

fn same(a: Eval, b: Eval) -> bool {
    match (a, b) {
        (Eval::Value(x), Eval::Value(y)) => x.to_bits() == y.to_bits(),
        (x, y) => x == y,
    }
}

#[test]
fn bf_is_the_plain_maximum_whatever_the_threads() {
    let g = six_contacts();
    for frame in StateTwoFrame::ALL {
        let st = Settings { frame, ..Settings::default() };
        let terms = GraspTerms::new(&g, frame);
        let set = CombinationSet::bf(g.nc);
        let one = run(&terms, &set, &st, 1);
        let two = run(&terms, &set, &st, 2);
        assert_eq!(one, two);
        assert!(one.pgr > 1.0, "the fixture should hold: pgr {}", one.pgr);
        // every combination from a fresh workspace: same bits, same maximum, same arg-max
        let mut best: Option<(f64, Vec<u8>)> = None;
        let (mut admissible, mut undetermined) = (0, 0);
        for (states, e) in each(&terms, &set, &st) {
            match e {
                Eval::Value(q) => {
                    admissible += 1;
                    if best.as_ref().is_none_or(|b| q > b.0) {
                        best = Some((q, states));
                    }
                }
                Eval::Failed => admissible += 1,
                Eval::Undetermined => undetermined += 1,
                Eval::Inadmissible => {}
            }
        }
        let best = best.unwrap();
        assert_eq!(one.pgr.to_bits(), best.0.to_bits());
        assert_eq!(one.best.as_deref(), Some(&best.1[..]));
        assert_eq!((one.n_admissible, one.n_undetermined), (admissible, undetermined));
    }
}

#[test]
fn a_batch_through_the_lanes_gives_each_combination_its_own_bits() {
    let g = six_contacts();
    for frame in StateTwoFrame::ALL {
        for objective in Objective::ALL {
            let st = Settings { frame, objective, ..Settings::default() };
            let terms = GraspTerms::new(&g, frame);
            let fresh = each(&terms, &CombinationSet::bf(g.nc), &st);
            let flat: Vec<u8> = fresh.iter().flat_map(|(states, _)| states.iter().copied()).collect();
            assert!(fresh.iter().any(|(_, e)| matches!(e, Eval::Value(_))) && fresh.iter().any(|(_, e)| *e == Eval::Inadmissible));
            // batches of every size around the lanes', in one reused scratch
            let mut s = Scratch::new(&terms);
            for batch in [1, 3, 4, 5, 8, 17, fresh.len()] {
                let mut out = vec![Eval::Failed; fresh.len()];
                for (part, into) in flat.chunks(batch * g.nc).zip(out.chunks_mut(batch)) {
                    search::evaluate_combinations(&terms, part, &st, &mut s, into);
                }
                for ((states, a), b) in fresh.iter().zip(&out) {
                    assert!(same(*a, *b), "{frame:?} {objective:?} batch {batch}, {states:?}: {a:?} alone, {b:?} in a batch");
                }
            }
        }
    }
}

#[test]
fn heuristics_never_beat_bf() {
    let g = six_contacts();
    for objective in Objective::ALL {
        let st = Settings { objective, ..Settings::default() };
        let scorer = Scorer::new(&g, &st);
        let bf = run(&scorer.terms, &CombinationSet::bf(g.nc), &st, 2);
        for h in [Heuristic::H1, Heuristic::H2, Heuristic::H3, Heuristic::H4] {
            let o = run(&scorer.terms, &scorer.set(h, 3), &st, 2);
            assert!(o.pgr.is_nan() || o.pgr <= bf.pgr, "{:?} {} > bf {}", h, o.pgr, bf.pgr);
        }
    }
}

#[test]
fn cancel_stops_the_search() {
    let g = six_contacts();
    let st = Settings::default();
    let terms = GraspTerms::new(&g, st.frame);
    let control = Control::default();
    control.stop();
    assert_eq!(search(&terms, &CombinationSet::bf(g.nc), &st, &control), Err(Cancelled));
    assert_eq!(control.progress().0, 0, "a search stopped before it starts evaluates nothing");
}

#[test]
fn a_workspace_used_with_other_terms_is_rebound_not_wrong() {
    // two grasps of the same size (the posevar reuse case) and one of another size
    let a = six_contacts();
    let b = vizzy_grasp(&[(1, 3, 0.7), (2, 3, 0.3), (3, 3, 0.8), (1, 2, 0.6), (2, 2, 0.2), (4, 3, 0.9)]);
    let c = vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (4, 3, 0.5)]);
    let st = Settings::default();
    let (ta, tb, tc) = (GraspTerms::new(&a, st.frame), GraspTerms::new(&b, st.frame), GraspTerms::new(&c, st.frame));
    assert_ne!(ta.id(), tb.id());
    let mut shared = Scratch::new(&ta);
    let mut checked = 0;
    for (terms, nc) in [(&ta, a.nc), (&tb, b.nc), (&ta, a.nc), (&tc, c.nc)] {
        for (states, fresh) in each(terms, &CombinationSet::bf(nc), &st) {
            let reused = evaluate_combination(terms, &states, &st, &mut shared);
            assert!(same(reused, fresh), "{:?}: {:?} vs {:?}", states, reused, fresh);
            assert_eq!(shared.forces.bound_to(), terms.id());
            checked += 1;
        }
    }
    assert_eq!(checked, 3 * 729 + 81);
    // the two same-size grasps really differ, so a stale cache would have been seen
    let (oa, ob) = (run(&ta, &CombinationSet::bf(6), &st, 1), run(&tb, &CombinationSet::bf(6), &st, 1));
    assert_ne!(oa.pgr, ob.pgr);
}

#[test]
fn only_solved_is_a_solution() {
    use clarabel::solver::SolverStatus::*;
    assert!(is_solution(Solved));
    for s in [
        AlmostSolved,
        PrimalInfeasible,
        DualInfeasible,
        AlmostPrimalInfeasible,
        AlmostDualInfeasible,
        MaxIterations,
        MaxTime,
        NumericalError,
        InsufficientProgress,
        Unsolved,
        CallbackTerminated,
    ] {
        assert!(!is_solution(s), "{:?}", s);
    }
}

#[test]
fn conic_settings_are_clarabels_defaults() {
    let ours = ConicSettings::default().clarabel();
    let theirs = clarabel::solver::DefaultSettings::<f64>::default();
    assert_eq!(
        (ours.max_iter, ours.tol_gap_abs, ours.tol_gap_rel, ours.tol_feas, ours.tol_infeas_abs, ours.tol_infeas_rel, ours.tol_ktratio),
        (theirs.max_iter, theirs.tol_gap_abs, theirs.tol_gap_rel, theirs.tol_feas, theirs.tol_infeas_abs, theirs.tol_infeas_rel, theirs.tol_ktratio)
    );
    assert!(!ours.verbose);
    assert!(MinimiserSettings::default().validate().is_ok());
    let bad = ConicSettings { tol_feas: 0.0, ..ConicSettings::default() };
    assert!(bad.validate().is_err());
}

/// Every rule of the minimisers' settings at its boundary: Newton's tolerances in the open
/// (0, 1), its counts at least 1 (expansions at least 0), its ridge growth finite and above 1,
/// its expansion ratio finite and at least 1; Clarabel's iteration
/// limit at least 1 and its tolerances finite and positive; `MinimiserSettings` refuses either.
#[test]
fn minimiser_settings_are_checked_rule_by_rule() {
    let d = NewtonSettings::default();
    assert!(d.validate().is_ok());
    type SetF = fn(&mut NewtonSettings, f64);
    let tols: [SetF; 5] = [|s, v| s.decrement_tol = v, |s, v| s.final_step_tol = v, |s, v| s.stall_tol = v, |s, v| s.armijo = v, |s, v| s.ridge_start = v];
    for (k, set) in tols.iter().enumerate() {
        for (v, ok) in [(0.0, false), (1.0, false), (-0.5, false), (f64::NAN, false), (1e-300, true), (0.999, true)] {
            let mut s = d;
            set(&mut s, v);
            assert_eq!(s.validate().is_ok(), ok, "tolerance {} = {}", k, v);
        }
    }
    for (s, ok) in [
        (NewtonSettings { max_iter: 0, ..d }, false),
        (NewtonSettings { max_iter: 1, ..d }, true),
        (NewtonSettings { stall_iterations: 0, ..d }, false),
        (NewtonSettings { stall_iterations: 1, ..d }, true),
        (NewtonSettings { max_halvings: 0, ..d }, false),
        (NewtonSettings { max_halvings: 1, ..d }, true),
        (NewtonSettings { ridge_growth: 1.0, ..d }, false),
        (NewtonSettings { ridge_growth: 0.5, ..d }, false),
        (NewtonSettings { ridge_growth: 1.0 + 1e-12, ..d }, true),
        (NewtonSettings { ridge_growth: f64::INFINITY, ..d }, false),
        (NewtonSettings { ridge_growth: f64::NAN, ..d }, false),
        (NewtonSettings { expand_ratio: 1.0, ..d }, true),
        (NewtonSettings { expand_ratio: 1.0 - 1e-12, ..d }, false),
        (NewtonSettings { expand_ratio: f64::INFINITY, ..d }, false),
        (NewtonSettings { expand_ratio: f64::NAN, ..d }, false),
        (NewtonSettings { max_expansions: 0, ..d }, true),
    ] {
        assert_eq!(s.validate().is_ok(), ok, "{:?}", s);
    }
    let c = ConicSettings::default();
    assert!(c.validate().is_ok());
    type SetC = fn(&mut ConicSettings, f64);
    let ctols: [SetC; 6] = [
        |s, v| s.tol_gap_abs = v,
        |s, v| s.tol_gap_rel = v,
        |s, v| s.tol_feas = v,
        |s, v| s.tol_infeas_abs = v,
        |s, v| s.tol_infeas_rel = v,
        |s, v| s.tol_ktratio = v,
    ];
    for (k, set) in ctols.iter().enumerate() {
        for (v, ok) in [(0.0, false), (-1e-8, false), (f64::INFINITY, false), (f64::NAN, false), (1e-300, true), (10.0, true)] {
            let mut s = c;
            set(&mut s, v);
            assert_eq!(s.validate().is_ok(), ok, "conic tolerance {} = {}", k, v);
        }
    }
    assert!(ConicSettings { max_iter: 0, ..c }.validate().is_err() && ConicSettings { max_iter: 1, ..c }.validate().is_ok());
    assert!(MinimiserSettings { newton: NewtonSettings { max_halvings: 0, ..d }, ..MinimiserSettings::default() }.validate().is_err());
    assert!(MinimiserSettings { conic: ConicSettings { max_iter: 0, ..c }, ..MinimiserSettings::default() }.validate().is_err());
}

/// A solve stopped by the iteration limit (status MaxIterations) is a failure of the margin
/// objective (counted in n_failed, never a maximum) and goes to Newton for the conic SynGrasp
/// minimiser (same value as Newton's).
#[test]
fn an_unsolved_status_is_counted_not_used() {
    let g = six_contacts();
    let starved = MinimiserSettings { conic: ConicSettings { max_iter: 1, ..ConicSettings::default() }, ..MinimiserSettings::default() };
    let set = CombinationSet::bf(g.nc);
    let margin = Settings { objective: Objective::Margin, ..Settings::default() };
    let terms = GraspTerms::new(&g, margin.frame);
    let full = run(&terms, &set, &margin, 2);
    let cut = run(&terms, &set, &Settings { minimiser: starved, ..margin }, 2);
    assert!(full.n_failed == 0 && full.n_admissible > 0);
    assert_eq!(cut.n_failed, cut.n_admissible, "every starved solve is a failure");
    assert!(cut.pgr.is_nan() && cut.best.is_none());
    let newton = run(&terms, &set, &Settings::default(), 2);
    let conic = run(&terms, &set, &Settings { solver: Solver::Clarabel, minimiser: starved, ..Settings::default() }, 2);
    assert_eq!(conic.pgr.to_bits(), newton.pgr.to_bits());
    assert_eq!(conic.best, newton.best);
}

#[test]
fn pcr_is_the_all_state_one_quality() {
    let g = six_contacts();
    let st = Settings::default();
    let terms = GraspTerms::new(&g, st.frame);
    let p = pcr(&terms, &st);
    let mut s = Scratch::new(&terms);
    match evaluate_combination(&terms, &[1; 6], &st, &mut s) {
        Eval::Value(v) => assert_eq!(p.value.to_bits(), v.to_bits()),
        e => panic!("{:?}", e),
    }
}

/// Partials merge to the better best, ties to the lower index (the first best combination in
/// enumeration order), whatever the order of the merge; counts add.
#[test]
fn partials_merge_to_the_first_best() {
    use pgr::search::Partial;
    let p = |best: Option<(f64, u64)>, admissible, failed| Partial { best, admissible, failed, undetermined: failed * 10 };
    let (a, b, c) = (p(Some((2.0, 7)), 3, 1), p(Some((2.0, 3)), 5, 2), p(Some((1.0, 0)), 1, 0));
    for (x, y) in [(a, b), (b, a)] {
        assert_eq!(x.merge(y), p(Some((2.0, 3)), 8, 3));
        assert_eq!(x.merge(y).undetermined, 30);
    }
    for (x, y) in [(a, c), (c, a)] {
        assert_eq!(x.merge(y), p(Some((2.0, 7)), 4, 1));
    }
    let none = p(None, 4, 4);
    assert_eq!(none.merge(c), p(Some((1.0, 0)), 5, 4));
    assert_eq!(c.merge(none), p(Some((1.0, 0)), 5, 4));
    assert_eq!(none.merge(none), p(None, 8, 8));
    assert_eq!(Partial::default(), p(None, 0, 0));
}

/// An empty set (H3 with kg above the contacts): no combination, the objective's empty value.
#[test]
fn an_empty_set_gives_the_empty_value() {
    let g = six_contacts();
    for objective in Objective::ALL {
        let st = Settings { objective, ..Settings::default() };
        let terms = GraspTerms::new(&g, st.frame);
        let o = run(&terms, &CombinationSet::h3(g.nc, 7), &st, 1);
        assert_eq!((o.n_combinations, o.n_admissible, o.n_failed, o.best.as_deref()), (0, 0, 0, None));
        assert_eq!(o.pgr.to_bits(), objective.empty_value().to_bits());
        assert_eq!(o.best_string(), "");
    }
}

/// Progress counts every combination once, across chunks and threads.
#[test]
fn progress_counts_every_combination() {
    let g = six_contacts();
    let st = Settings::default();
    let terms = GraspTerms::new(&g, st.frame);
    for set in [CombinationSet::bf(6), CombinationSet::h4(6), CombinationSet::h2(6, 3)] {
        for threads in [1, 2] {
            let control = Control::default();
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let o = pool.install(|| search(&terms, &set, &st, &control)).unwrap();
            assert_eq!(control.progress().0, set.count());
            assert_eq!(o.n_combinations, set.count());
        }
    }
}

/// The combination limit is inclusive, and a refused set is reported with its numbers.
#[test]
fn the_limit_is_inclusive() {
    use pgr::score::{check_limit, score_grasp, ScoreError};
    assert_eq!(check_limit(Heuristic::Bf, 729, 729), Ok(()));
    assert_eq!(check_limit(Heuristic::H4, 730, 729), Err(ScoreError::Limit { heuristic: Heuristic::H4, count: 730, limit: 729 }));
    let g = six_contacts();
    let st = Settings::default();
    assert_eq!(score_grasp(&g, Heuristic::Bf, &[], &st, 728, &Control::default()), Err(ScoreError::Limit { heuristic: Heuristic::Bf, count: 729, limit: 728 }));
    let o = score_grasp(&g, Heuristic::Bf, &[], &st, 729, &Control::default()).unwrap();
    assert_eq!(o, run(&GraspTerms::new(&g, st.frame), &CombinationSet::bf(6), &st, 2));
    let control = Control::default();
    control.stop();
    assert_eq!(score_grasp(&g, Heuristic::Bf, &[], &st, 729, &control), Err(ScoreError::Cancelled));
}

const SIX: [(i64, i64, f64); 6] = [(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (1, 2, 0.4), (2, 2, 0.5), (4, 3, 0.5)];

/// A scratch made for a grasp with 3 synergies serves one with 4 (its objective workspace
/// grows): every combination as from a fresh scratch.
#[test]
fn a_scratch_grows_for_a_grasp_with_more_synergies() {
    use pgr::grasp::{Array2, Grasp};
    let a = six_contacts();
    let mut p = vizzy_parts(&SIX);
    // the ring finger's joints (rows 10..13) get their own, fourth synergy
    let mut syn = vec![0.0; 13 * 4];
    for r in 0..13 {
        for c in 0..3 {
            let c4 = if r >= 10 && c == 2 { 3 } else { c };
            syn[r * 4 + c4] = p.synergy.at(r, c);
        }
    }
    p.synergy = Array2::new(syn, 13, 4);
    let b = Grasp::new(p).unwrap().0;
    assert_eq!((a.nz, b.nz), (3, 4));
    let st = Settings::default();
    let (ta, tb) = (GraspTerms::new(&a, st.frame), GraspTerms::new(&b, st.frame));
    let mut shared = Scratch::new(&ta);
    let mut values = 0;
    for (states, fresh) in each(&tb, &CombinationSet::bf(6), &st) {
        let reused = evaluate_combination(&tb, &states, &st, &mut shared);
        assert!(same(reused, fresh), "{:?}: {:?} vs {:?}", states, reused, fresh);
        values += matches!(fresh, Eval::Value(v) if v > 0.0) as usize;
    }
    assert!(values > 0);
}

/// H1's fixed contacts (SPEC §5) from the forces λ = λ0 + E y* at the PCR optimum, computed
/// here with matrices, without and with an external wrench (then λ0 ≠ 0); the forces
/// balance the wrench, G λ = −w (SPEC §3: λ0 = −GK+ w, E in ker Gc).
#[test]
fn h1_fixes_the_contacts_whose_pcr_forces_meet_the_rule() {
    use nalgebra::{DMatrix, DVector, Vector3};
    use pgr::grasp::{Grasp, GraspParts};
    use pgr::objective::syngrasp::{newton, NewtonWorkspace};
    use pgr::objective::Quality;
    use pgr::quasistatic::{Forces, Workspace};
    use pgr::states::h1_fixes;
    let (mut fixed, mut free) = (0, 0);
    for (wrench, frame) in [
        [0.0; 6],
        [0.0, 0.0, -1.0, 0.0, 0.0, 0.0],
        [0.5, -1.0, -5.0, 20.0, -10.0, 5.0],
        [3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 4.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 2.0, 50.0, 0.0, 0.0],
        [-2.0, 1.0, 0.0, 0.0, -40.0, 10.0],
    ]
    .into_iter()
    .flat_map(|w| StateTwoFrame::ALL.map(|f| (w, f)))
    {
        let g = Grasp::new(GraspParts { wrench: Some(wrench.to_vec()), ..vizzy_parts(&SIX) }).unwrap().0;
        let st = Settings { frame, ..Settings::default() };
        let scorer = Scorer::new(&g, &st);
        let terms = &scorer.terms;
        let mut ws = Workspace::new(terms);
        assert_eq!(ws.forces(terms, &[1; 6]), Forces::Ready);
        let map = ws.force_map();
        assert_eq!((map.m, map.kept.len()), (18, 6));
        let mut nw = NewtonWorkspace::new(g.nz, g.nc);
        assert!(matches!(newton(&g, &map, &mut nw, &st.minimiser.newton), Quality::Value(_)));
        let e = DMatrix::from_fn(map.m, map.r, |i, c| map.e(i, c));
        let lam = DVector::from_column_slice(&map.lam0[..map.m]) + e * DVector::from_column_slice(&nw.y[..map.r]);
        let force = |k: usize| Vector3::new(lam[3 * k], lam[3 * k + 1], lam[3 * k + 2]);
        let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
        for k in 0..6 {
            assert_eq!((map.kept[k].contact, map.kept[k].row), (k, 3 * k));
            f += force(k);
            m += (g.points[k] - g.center).cross(&force(k));
        }
        let w = g.wrench;
        assert!((f + Vector3::new(w[0], w[1], w[2])).norm() < 1e-9 * (1.0 + lam.norm()), "forces {:?}", f);
        assert!((m + Vector3::new(w[3], w[4], w[5])).norm() < 1e-9 * (1.0 + 100.0 * lam.norm()), "moments {:?}", m);
        let want: Vec<bool> = (0..6).map(|k| h1_fixes(&force(k), &g.normals[k], g.mu)).collect();
        assert_eq!(scorer.pcr.h1_fixed, want, "{:?} {:?}", wrench, frame);
        fixed += want.iter().filter(|&&x| x).count();
        free += want.iter().filter(|&&x| !x).count();
        assert_eq!(scorer.set(Heuristic::H1, 3).count(), 3u64.pow(want.iter().filter(|&&x| !x).count() as u32));
    }
    assert!(fixed > 0 && free > 0, "both outcomes of the rule occur: {} fixed, {} free", fixed, free);
}

/// Progress over chunks longer than the reporting period (256): a set of 3^11 = 177147
/// combinations (chunks of 691) is counted exactly once.
#[test]
fn progress_counts_long_chunks_exactly() {
    let g = vizzy_grasp(&[
        (1, 3, 0.5),
        (2, 3, 0.6),
        (3, 3, 0.5),
        (4, 3, 0.5),
        (1, 2, 0.4),
        (2, 2, 0.5),
        (3, 2, 0.5),
        (4, 2, 0.5),
        (2, 1, 0.5),
        (3, 1, 0.5),
        (4, 1, 0.5),
    ]);
    let st = Settings::default();
    let terms = GraspTerms::new(&g, st.frame);
    let set = CombinationSet::bf(11);
    let control = Control::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let o = pool.install(|| search(&terms, &set, &st, &control)).unwrap();
    assert_eq!((o.n_combinations, control.progress().0), (177_147, 177_147));
    // the arg-max is a combination of the set with that quality
    let best = o.best.expect("an admissible combination");
    let (mut cur, mut at) = (set.cursor(0), 0u64);
    while cur.states() != &best[..] {
        assert!(cur.advance(), "the arg-max {:?} is not in the set", best);
        at += 1;
    }
    assert_ne!(at % 691, 0, "the arg-max is inside its chunk, not at its start");
    match evaluate_combination(&terms, &best, &st, &mut Scratch::new(&terms)) {
        Eval::Value(v) => assert_eq!(v.to_bits(), o.pgr.to_bits()),
        e => panic!("{:?}", e),
    }
}

/// The margin index (SPEC §4b) against its definition: t* is at least the smallest constraint
/// margin at λ0 (y = 0 is feasible), computed here from the SPEC's formulas, and equal to it
/// when there is no internal force (r = 0). On a grasp with an external wrench, every BF
/// combination, both frames (this fixture has no admissible r = 0 combination: a lower bound
/// only, which sees sign errors in the constant terms, not the optimum itself).
#[test]
fn the_margin_is_the_smallest_constraint_margin() {
    use nalgebra::Vector3;
    use pgr::grasp::{Grasp, GraspParts};
    use pgr::objective::margin;
    use pgr::objective::Quality;
    use pgr::quasistatic::{Forces, Workspace};
    let g = Grasp::new(GraspParts { wrench: Some(vec![0.5, -1.0, -5.0, 20.0, -10.0, 5.0]), ..vizzy_parts(&SIX) }).unwrap().0;
    let (mut exact, mut bounded) = (0, 0);
    for frame in StateTwoFrame::ALL {
        let terms = GraspTerms::new(&g, frame);
        let mut ws = Workspace::new(&terms);
        let set = CombinationSet::bf(6);
        let mut cur = set.cursor(0);
        loop {
            if ws.forces(&terms, cur.states()) == Forces::Ready {
                let map = ws.force_map();
                let mut smallest = f64::INFINITY;
                for k in map.kept {
                    let n = g.normals[k.contact];
                    let mut margins = vec![];
                    if k.state == 1 {
                        let l = Vector3::new(map.lam0[k.row], map.lam0[k.row + 1], map.lam0[k.row + 2]);
                        let ln = l.dot(&n);
                        margins.extend([ln - g.fmin, g.fmax - l.norm(), (g.mu * ln - (l - ln * n).norm()) / (1.0 + g.mu * g.mu).sqrt()]);
                    } else {
                        let s = map.lam0[k.row];
                        margins.extend([s - g.fmin, g.fmax - s]);
                    }
                    smallest = margins.into_iter().fold(smallest, f64::min);
                }
                match margin::solve(&g, &map, &Default::default(), None) {
                    Quality::Value(t) if map.r == 0 => {
                        assert!((t - smallest).abs() <= 1e-6 * (1.0 + smallest.abs()), "{:?}: {} vs {}", cur.states(), t, smallest);
                        exact += 1;
                    }
                    Quality::Value(t) => {
                        assert!(t >= smallest - 1e-6 * (1.0 + smallest.abs()), "{:?}: {} < {}", cur.states(), t, smallest);
                        bounded += (t > smallest + 1e-3) as usize;
                    }
                    Quality::Failed => {} // counted as a failure by the search (n_failed)
                }
            }
            if !cur.advance() {
                break;
            }
        }
    }
    assert!(bounded > 100, "{} exact, {} bounded", exact, bounded);
}

/// A Clarabel solver reused for a problem of the same shape (the margin objective's cache)
/// answers as a new one does, bit for bit, whatever it solved before: every combination of a
/// six-contact grasp, in both frames, solved through one cache (in BF order and in reverse)
/// and each with a solver of its own.
#[test]
fn a_reused_clarabel_solver_answers_as_a_new_one() {
    use pgr::grasp::{Grasp, GraspParts};
    use pgr::objective::conic::SolverCache;
    use pgr::objective::{margin, Quality};
    use pgr::quasistatic::{Forces, Workspace};
    let g = Grasp::new(GraspParts { wrench: Some(vec![0.5, -1.0, -5.0, 20.0, -10.0, 5.0]), ..vizzy_parts(&SIX) }).unwrap().0;
    let bits = |q: Quality| match q {
        Quality::Value(t) => Some(t.to_bits()),
        Quality::Failed => None,
    };
    let mut compared = 0;
    for frame in StateTwoFrame::ALL {
        let terms = GraspTerms::new(&g, frame);
        let mut ws = Workspace::new(&terms);
        let set = CombinationSet::bf(6);
        let order: Vec<u64> = (0..set.count()).chain((0..set.count()).rev()).collect();
        let mut cache = SolverCache::new();
        assert!(cache.is_empty());
        assert_eq!(cache.len(), 0);
        // the shapes met: (state-1 contacts, state-2 contacts, r), one solver each
        let mut shapes = std::collections::HashSet::new();
        for &i in &order {
            let cur = set.cursor(i);
            if ws.forces(&terms, cur.states()) != Forces::Ready {
                continue;
            }
            let map = ws.force_map();
            let count = |d: u8| cur.states().iter().filter(|&&s| s == d).count();
            shapes.insert((count(1), count(2), map.r));
            let fresh = margin::solve(&g, &map, &Default::default(), None);
            let reused = margin::solve(&g, &map, &Default::default(), Some(&mut cache));
            assert_eq!(bits(reused), bits(fresh), "{:?}", cur.states());
            compared += 1;
        }
        assert!(!cache.is_empty() && cache.len() < 30, "{} shapes", cache.len());
        assert_eq!(cache.len(), shapes.len(), "one solver per shape");
    }
    assert!(compared > 1000, "{}", compared);
}

/// The search of `set` split at `cuts` (range ends), each range searched apart (in its own
/// pool of `threads`), the spans merged in the order given by `order`.
fn split(scorer: &Scorer<'_>, h: Heuristic, st: &Settings, cuts: &[u64], order: &[usize], threads: usize) -> Outcome {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut starts = vec![0];
    starts.extend_from_slice(&cuts[..cuts.len() - 1]);
    let spans: Vec<(Span, u64)> =
        starts.iter().zip(cuts).map(|(&a, &b)| pool.install(|| scorer.score_span(h, &[], st, u64::MAX, a..b, &Control::default())).unwrap()).collect();
    let n = spans[0].1;
    assert!(spans.iter().all(|s| s.1 == n), "every range reports the set's size");
    order.iter().map(|&k| spans[k].0.clone()).fold(Span::default(), Span::merge).outcome(n, n, st)
}

#[test]
fn a_split_search_merges_into_the_whole_bit_for_bit() {
    let g = six_contacts();
    for objective in [Objective::Syngrasp, Objective::Margin] {
        let st = Settings { objective, ..Settings::default() };
        let scorer = Scorer::new(&g, &st);
        for h in [Heuristic::Bf, Heuristic::H1, Heuristic::H3, Heuristic::H4] {
            let whole = scorer.score(h, &st, u64::MAX, &Control::default()).unwrap();
            let n = whole.n_combinations;
            // uneven ranges, an empty one, one past the end; merged forwards and backwards
            let mut cuts = [1, 7, 7, n / 2, n - 1, n + 5];
            cuts.sort();
            let fwd: Vec<usize> = (0..cuts.len()).collect();
            let back: Vec<usize> = fwd.iter().rev().copied().collect();
            for (order, threads) in [(&fwd, 1), (&back, 2)] {
                let got = split(&scorer, h, &st, &cuts, order, threads);
                assert_eq!(got.pgr.to_bits(), whole.pgr.to_bits(), "{:?} {:?}", objective, h);
                // the rest field by field (pgr may be NaN: margin with nothing admissible)
                assert_eq!(Outcome { pgr: 0.0, ..got }, Outcome { pgr: 0.0, ..whole.clone() });
            }
        }
    }
}

#[test]
fn ties_go_to_the_first_index_across_ranges() {
    // the same value in two ranges: the lower index wins, in whatever order they merge
    let a = Span { partial: pgr::search::Partial { best: Some((2.0, 9)), admissible: 1, failed: 0, undetermined: 0 }, best: Some(vec![1]) };
    let b = Span { partial: pgr::search::Partial { best: Some((2.0, 3)), admissible: 2, failed: 1, undetermined: 4 }, best: Some(vec![2]) };
    for m in [a.clone().merge(b.clone()), b.clone().merge(a.clone())] {
        assert_eq!(m.partial.best, Some((2.0, 3)));
        assert_eq!(m.best, Some(vec![2]));
        assert_eq!((m.partial.admissible, m.partial.failed), (3, 1));
    }
    let empty = Span::default().merge(Span::default()).outcome(0, 0, &Settings { objective: Objective::Margin, ..Settings::default() });
    assert!(empty.pgr.is_nan() && empty.best.is_none());
    let _ = search_span; // the span search itself is exercised through Scorer::score_span above
}

/// The objective and solver names of the front end (README, `--objective`, `--solver`): each
/// parses to itself, another word to nothing.
#[test]
fn objective_and_solver_names_are_the_readmes() {
    assert_eq!(Objective::ALL.map(|o| o.name()), ["syngrasp", "margin"]);
    assert_eq!(Solver::ALL.map(|s| s.name()), ["newton", "clarabel"]);
    for (name, o) in [("syngrasp", Objective::Syngrasp), ("margin", Objective::Margin)] {
        assert_eq!(Objective::parse(name), Some(o));
        assert_eq!(o.name(), name);
    }
    for (name, s) in [("newton", Solver::Newton), ("clarabel", Solver::Clarabel)] {
        assert_eq!(Solver::parse(name), Some(s));
        assert_eq!(s.name(), name);
    }
    for bad in ["", "xyzzy", "newton", "clarabel", "syngrasp "] {
        assert_eq!(Objective::parse(bad), None, "{:?}", bad);
    }
    for bad in ["", "xyzzy", "syngrasp", "margin", "newton "] {
        assert_eq!(Solver::parse(bad), None, "{:?}", bad);
    }
    // SPEC §3: an empty set scores 0 under the SynGrasp index, NaN (undefined) under the margin
    assert_eq!(Objective::Syngrasp.empty_value().to_bits(), 0.0f64.to_bits());
    assert!(Objective::Margin.empty_value().is_nan());
}

/// The conic settings reach Clarabel: every value set, not Clarabel's own (the defaults are
/// Clarabel's, so only other values tell them apart); quiet, and the three options
/// off (equilibration, iterative refinement, presolve), zeros kept in the sparse input.
#[test]
fn conic_settings_reach_clarabel() {
    let s = ConicSettings { max_iter: 17, tol_gap_abs: 2e-7, tol_gap_rel: 3e-7, tol_feas: 4e-7, tol_infeas_abs: 5e-7, tol_infeas_rel: 6e-7, tol_ktratio: 7e-5 };
    let c = s.clarabel();
    assert_eq!(
        (c.max_iter, c.tol_gap_abs, c.tol_gap_rel, c.tol_feas, c.tol_infeas_abs, c.tol_infeas_rel, c.tol_ktratio),
        (17, 2e-7, 3e-7, 4e-7, 5e-7, 6e-7, 7e-5)
    );
    assert!(!c.verbose && !c.equilibrate_enable && !c.iterative_refinement_enable && !c.presolve_enable && !c.input_sparse_dropzeros);
}

/// The tangent basis of a contact (the friction cone's axes): orthonormal, normal to n, right
/// handed (t1 × t2 = n), for normals along and near every axis and in between.
#[test]
fn the_tangents_are_an_orthonormal_basis_of_the_contact_plane() {
    use nalgebra::Vector3;
    use pgr::objective::conic::tangents;
    let mut normals = vec![];
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        normals.extend([axis, -axis, (axis + Vector3::new(1e-3, 2e-3, -1e-3)).normalize()]);
    }
    normals.extend([Vector3::new(0.9, 0.1, (1.0f64 - 0.82).sqrt()), Vector3::new(-0.9, 0.435889894354, 0.0), Vector3::new(1.0, 1.0, 1.0).normalize()]);
    for n in normals {
        let (t1, t2) = tangents(&n);
        for (a, b, want) in [(t1, t1, 1.0), (t2, t2, 1.0), (t1, t2, 0.0), (t1, n, 0.0), (t2, n, 0.0)] {
            assert!((a.dot(&b) - want).abs() < 1e-12, "n = {:?}: {:?} · {:?}", n, a, b);
        }
        assert!((t1.cross(&t2) - n).norm() < 1e-12, "n = {:?}", n);
    }
}
