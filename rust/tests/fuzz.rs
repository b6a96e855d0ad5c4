//! Property-based fuzzing (proptest) of what arrives from the outside: the raw arrays of
//! [`pgr::grasp::Grasp::new`] and the inputs of [`pgr::kinematics::hand_jacobian`] must give a value or a clean
//! error, never a panic; the search on random small valid grasps must not panic either and
//! gives NaN-free results (NaN only where documented: margin PGR without admissible
//! combination).

mod common;

use nalgebra::{Matrix4, Vector3};
use pgr::batch::evaluate_batch;
use pgr::control::Control;
use pgr::grasp::{Array2, Grasp, GraspParts};
use pgr::kinematics::{self, Finger};
use pgr::objective::{Objective, Solver};
use pgr::quasistatic::StateTwoFrame;
use pgr::settings::Settings;
use pgr::states::Heuristic;
use proptest::collection::vec;
use proptest::prelude::*;

/// `default` cases, or PROPTEST_CASES when set (for long fuzzing runs).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Any float, with the hostile values well represented.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0..10.0f64,
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(1e300), Just(-1e300), Just(1e-300), Just(f64::MIN_POSITIVE), Just(f64::MAX)],
        1 => any::<f64>(),
    ]
}

/// A matrix whose declared shape may or may not match its data (a shape near usize::MAX
/// included: products of such shapes must not overflow).
fn raw_matrix() -> impl Strategy<Value = Array2> {
    let dim = prop_oneof![6 => 0usize..8, 1 => Just(usize::MAX), 1 => Just(usize::MAX / 3 + 1)];
    (dim.clone(), dim, vec(wild(), 0..40), any::<bool>()).prop_map(|(rows, cols, mut data, fit)| {
        if fit && rows < 8 && cols < 8 {
            data.resize(rows * cols, 1.0);
        }
        Array2 { data, rows, cols }
    })
}

fn raw_parts() -> impl Strategy<Value = GraspParts> {
    (
        (raw_matrix(), raw_matrix(), vec(wild(), 0..5), raw_matrix(), raw_matrix()),
        (proptest::option::of(raw_matrix()), proptest::option::of(raw_matrix())),
        (proptest::option::of(vec(wild(), 0..6)), proptest::option::of(vec(wild(), 0..8))),
        (wild(), wild(), wild()),
    )
        .prop_map(grasp_parts)
}

/// The parts of a grasp from the tuples the strategies draw.
#[allow(clippy::type_complexity)]
fn grasp_parts(
    ((points, normals, center, jacobian, synergy), (kq, kz), (kc, wrench), (mu, fmin, fmax)): (
        (Array2, Array2, Vec<f64>, Array2, Array2),
        (Option<Array2>, Option<Array2>),
        (Option<Vec<f64>>, Option<Vec<f64>>),
        (f64, f64, f64),
    ),
) -> GraspParts {
    GraspParts { points, normals, center, jacobian, synergy, kq, kz, kc, wrench, mu, fmin, fmax }
}

/// Raw parts that agree in shape (so that validation goes deep), values still hostile.
fn shaped_parts() -> impl Strategy<Value = GraspParts> {
    (1usize..5, 1usize..6, 1usize..4).prop_flat_map(|(nc, nq, nz)| {
        let m = |r: usize, c: usize| vec(wild(), r * c).prop_map(move |d| Array2::new(d, r, c));
        (
            (m(nc, 3), m(nc, 3), vec(wild(), 3), m(3 * nc, nq), m(nq, nz)),
            (proptest::option::of(m(nq, nq)), proptest::option::of(m(nz, nz))),
            (proptest::option::of(vec(wild(), nc)), proptest::option::of(vec(wild(), 6))),
            (wild(), wild(), wild()),
        )
            .prop_map(grasp_parts)
    })
}

/// A built grasp satisfies what [`Grasp`] documents.
fn check_built(g: &Grasp) {
    assert!(g.nc >= 1 && g.nq >= 1 && g.nz >= 1);
    assert_eq!((g.points.len(), g.normals.len(), g.kc.len()), (g.nc, g.nc, g.nc));
    assert_eq!((g.jacobian.rows, g.jacobian.cols, g.jacobian.data.len()), (3 * g.nc, g.nq, 3 * g.nc * g.nq));
    assert_eq!((g.synergy.rows, g.synergy.cols), (g.nq, g.nz));
    for n in &g.normals {
        assert!((n.norm() - 1.0).abs() < 1e-12);
    }
    assert!(g.mu > 0.0 && g.fmin >= 0.0 && g.fmax > g.fmin && g.fmax.is_finite());
    assert!(g.points.iter().all(|p| p.iter().all(|v| v.is_finite())));
}

fn finger() -> impl Strategy<Value = Finger> {
    (vec(wild(), 16), vec(vec(wild(), 4), 0..4))
        .prop_map(|(b, dh)| Finger { base: Matrix4::from_row_slice(&b), dh: dh.into_iter().map(|r| [r[0], r[1], r[2], r[3]]).collect() })
}

fn label() -> impl Strategy<Value = i64> {
    prop_oneof![8 => -1i64..6, 1 => Just(i64::MIN), 1 => Just(i64::MAX)]
}

fn moderate() -> impl Strategy<Value = f64> {
    -1.0..1.0f64
}

/// A random valid small grasp: nc <= 4 contacts, nq <= 6 joints, nz <= 3 synergies, values of
/// sane size but otherwise arbitrary (rank-deficient Jacobians, normals anywhere, tiny
/// stiffness...).
fn small_grasp() -> impl Strategy<Value = Grasp> {
    (1usize..5, 1usize..7, 1usize..4).prop_flat_map(|(nc, nq, nz)| {
        let m = |r: usize, c: usize, s: f64| vec(moderate(), r * c).prop_map(move |d| Array2::new(d.iter().map(|v| v * s).collect(), r, c));
        (
            m(nc, 3, 50.0),
            vec(vec(moderate(), 3), nc),
            m(3 * nc, nq, 60.0),
            m(nq, nz, 1.0),
            vec(0.1..5.0f64, nc),
            (0.05..2.0f64, 0.0..3.0f64, 0.5..50.0f64),
            vec(-2.0..2.0f64, 6),
        )
            .prop_map(move |(points, normals, jacobian, synergy, kc, (mu, fmin, span), wrench)| {
                let normals: Vec<f64> = normals
                    .into_iter()
                    .flat_map(|n| {
                        let v = Vector3::new(n[0], n[1], n[2]);
                        let v = if v.norm() < 1e-3 { Vector3::z() } else { v.normalize() };
                        [v.x, v.y, v.z]
                    })
                    .collect();
                let parts = GraspParts {
                    points,
                    normals: Array2::new(normals, nc, 3),
                    center: vec![1.0, -2.0, 3.0],
                    jacobian,
                    synergy,
                    kc: Some(kc),
                    wrench: Some(wrench),
                    mu,
                    fmin,
                    fmax: fmin + span,
                    ..Default::default()
                };
                Grasp::new(parts).expect("valid by construction").0
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(2000), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn grasp_new_never_panics_on_raw_arrays(p in raw_parts()) {
        if let Ok((g, _)) = Grasp::new(p) {
            check_built(&g);
        }
    }

    #[test]
    fn grasp_new_never_panics_on_shaped_arrays(p in shaped_parts()) {
        match Grasp::new(p) {
            Ok((g, _)) => check_built(&g),
            Err(e) => prop_assert!(!e.field.is_empty() && !e.message.is_empty()),
        }
    }

    #[test]
    fn hand_jacobian_never_panics(
        fingers in vec(finger(), 0..4),
        joints in vec((label(), label()), 0..8),
        contacts in vec((vec(wild(), 3), label(), label(), wild()), 0..5),
        drop_label in any::<bool>(),
    ) {
        let jf: Vec<i64> = joints.iter().map(|j| j.0).collect();
        let ji: Vec<i64> = joints.iter().map(|j| j.1).collect();
        let pts: Vec<Vector3<f64>> = contacts.iter().map(|c| Vector3::new(c.0[0], c.0[1], c.0[2])).collect();
        let finger: Vec<i64> = contacts.iter().map(|c| c.1).collect();
        let mut link: Vec<i64> = contacts.iter().map(|c| c.2).collect();
        if drop_label {
            link.pop();
        }
        if let Ok(j) = kinematics::hand_jacobian(&fingers, &jf, &ji, &pts, &finger, &link) {
            prop_assert_eq!((j.rows, j.cols, j.data.len()), (3 * pts.len(), jf.len(), 3 * pts.len() * jf.len()));
        }
        for (i, c) in contacts.iter().enumerate() {
            let _ = kinematics::link_point(&fingers, c.1, c.2, c.3, i);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(200), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn search_on_random_small_grasps_is_clean(g in small_grasp(), margin in any::<bool>(), clarabel in any::<bool>(), compat in any::<bool>()) {
        let hs = [Heuristic::Bf, Heuristic::H1, Heuristic::H2, Heuristic::H3, Heuristic::H4];
        let settings = Settings {
            objective: if margin { Objective::Margin } else { Objective::Syngrasp },
            solver: if clarabel { Solver::Clarabel } else { Solver::Newton },
            frame: StateTwoFrame::from_compat(compat),
            kg: 3.min(g.nc),
            ..Settings::default()
        };
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let rows = pool.install(|| evaluate_batch(std::slice::from_ref(&g), &hs, &settings, 1 << 20, &Control::default())).unwrap();
        prop_assert_eq!(rows.len(), hs.len());
        let bf = rows[0].pgr;
        for r in &rows {
            prop_assert!(r.error.is_none(), "{:?}", r.error);
            prop_assert!(r.n_failed <= r.n_admissible && r.n_admissible <= r.n_combinations);
            prop_assert!(r.seconds.is_finite() && r.seconds >= 0.0);
            if r.n_admissible > r.n_failed {
                prop_assert!(r.pgr.is_finite() && r.pgr >= 0.0 || margin && r.pgr.is_finite(), "pgr {}", r.pgr);
                prop_assert_eq!(r.best_states.len(), g.nc);
                prop_assert!(r.pgr <= bf, "{} {} > bf {}", r.heuristic, r.pgr, bf);
            } else {
                prop_assert!(r.best_states.is_empty());
                prop_assert!(if margin { r.pgr.is_nan() } else { r.pgr == 0.0 }, "pgr {}", r.pgr);
            }
            prop_assert!(r.pcr.is_finite() || margin && r.pcr.is_nan());
        }
    }

    #[test]
    fn a_search_split_anywhere_merges_into_the_whole(g in small_grasp(), margin in any::<bool>(), cuts in vec(any::<u64>(), 0..6), reverse in any::<bool>()) {
        // random range ends (sorted, some past the set): the merged spans are the whole search, bit for bit
        let settings = Settings { objective: if margin { Objective::Margin } else { Objective::Syngrasp }, ..Settings::default() };
        let scorer = pgr::score::Scorer::new(&g, &settings);
        let control = Control::default();
        let whole = scorer.score(Heuristic::Bf, &settings, u64::MAX, &control).unwrap();
        let n = whole.n_combinations;
        let mut ends: Vec<u64> = cuts.iter().map(|c| c % (n + 2)).chain([n]).collect();
        ends.sort();
        let mut spans = Vec::new();
        let mut start = 0;
        for end in ends {
            spans.push(scorer.score_span(Heuristic::Bf, &[], &settings, u64::MAX, start..end, &control).unwrap().0);
            start = end;
        }
        if reverse {
            spans.reverse();
        }
        let merged = spans.into_iter().fold(pgr::search::Span::default(), pgr::search::Span::merge).outcome(n, n, &settings);
        prop_assert_eq!(merged.pgr.to_bits(), whole.pgr.to_bits());
        prop_assert_eq!(&merged.best, &whole.best);
        prop_assert_eq!((merged.n_admissible, merged.n_failed), (whole.n_admissible, whole.n_failed));
    }
}

#[cfg(feature = "fault-injection")]
#[test]
fn a_panic_in_one_grasp_gives_an_error_row_and_the_batch_goes_on() {
    use common::vizzy_grasp;
    let gs = [vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (4, 3, 0.5)]), vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5)])];
    let hs = [Heuristic::Bf, Heuristic::H4];
    let st = Settings::default();
    let clean = evaluate_batch(&gs, &hs, &st, 1000, &Control::default()).unwrap();
    let control = Control { inject_panic: Some(0), ..Control::default() };
    let rows = evaluate_batch(&gs, &hs, &st, 1000, &control).unwrap();
    assert_eq!(rows.len(), 4);
    for r in &rows[..2] {
        assert!(r.error.as_deref().unwrap().contains("injected fault"), "{:?}", r.error);
        assert!(r.pgr.is_nan() && r.best_states.is_empty());
        assert_eq!(r.pcr.to_bits(), clean[0].pcr.to_bits());
    }
    for (r, c) in rows[2..].iter().zip(&clean[2..]) {
        assert!(r.error.is_none());
        assert_eq!((r.pgr.to_bits(), &r.best_states), (c.pgr.to_bits(), &c.best_states));
    }
    // progress still reaches the total
    let (done, total) = control.progress();
    assert_eq!(done, total);
}

#[test]
fn a_jacobian_too_large_for_memory_is_refused() {
    // 100,000 joints x 100,000 contacts would be 3e10 entries: an allocation abort, not an error
    let n = 100_000;
    let pts = vec![Vector3::zeros(); n];
    let r = kinematics::hand_jacobian(&[], &vec![0; n], &vec![0; n], &pts, &vec![0; n], &vec![0; n]);
    assert_eq!(r.unwrap_err().field, "joint_finger");
}
