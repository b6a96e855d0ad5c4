//! The batch service (`pgr evaluate`): the plan refuses before any work, rows are grasp-major
//! and carry the search's own numbers, progress reaches the total, a too-large H1 set stops
//! the batch at its grasp.

mod common;

use common::{six_contacts, vizzy_grasp};
use pgr::batch::{evaluate_batch, evaluate_batch_full, plan, BatchError, Extras};
use pgr::control::Control;
use pgr::score::{score_grasp, Scorer};
use pgr::search::Budget;
use pgr::settings::Settings;
use pgr::states::{binomial, profile_patterns, CombinationSet, Heuristic, Pattern};

const ALL: [Heuristic; 5] = Heuristic::ALL;

/// Counts of SPEC §5's table, written from the formulas (kg = 3).
fn spec_count(h: Heuristic, nc: u64) -> u64 {
    let c = |n: u64, k: u64| binomial(n as usize, k as usize).unwrap();
    match h {
        Heuristic::Bf => 3u64.pow(nc as u32),
        Heuristic::H2 => c(nc, 3),
        Heuristic::H3 => c(nc, 3) * 2u64.pow((nc - 3) as u32),
        Heuristic::H4 if nc < 4 => 3u64.pow(nc as u32),
        Heuristic::H4 => c(nc, 2) * (c(nc - 2, 2) + c(nc - 2, 3)),
        Heuristic::H1 | Heuristic::Learned => {
            unreachable!("sets known only with the grasp or the patterns")
        }
    }
}

#[test]
fn the_plan_is_the_sum_of_the_spec_counts() {
    let hs = [Heuristic::Bf, Heuristic::H1, Heuristic::H2, Heuristic::H3, Heuristic::H4];
    let contacts = [3usize, 4, 6, 7];
    let want: u64 = contacts.iter().flat_map(|&nc| hs.iter().filter(|h| **h != Heuristic::H1).map(move |&h| spec_count(h, nc as u64))).sum();
    assert_eq!(plan(&contacts, &hs, &[], 3, (Budget::Exhaustive, None), u64::MAX), Ok(want));
    // the limit is inclusive: the largest set (3^7) passes at its own size, not one below
    assert_eq!(plan(&contacts, &hs, &[], 3, (Budget::Exhaustive, None), 2187), Ok(want));
    assert_eq!(
        plan(&contacts, &hs, &[], 3, (Budget::Exhaustive, None), 2186),
        Err(BatchError::Limit { index: 3, position: 0, heuristic: Heuristic::Bf, count: 2187, limit: 2186 })
    );
    // the first offending pair, grasp-major
    assert_eq!(
        plan(&contacts, &hs, &[], 3, (Budget::Exhaustive, None), 80),
        Err(BatchError::Limit { index: 1, position: 0, heuristic: Heuristic::Bf, count: 81, limit: 80 })
    );
    assert_eq!(plan(&[], &hs, &[], 3, (Budget::Exhaustive, None), 0), Ok(0));
    assert_eq!(plan(&contacts, &[Heuristic::H1], &[], 3, (Budget::Exhaustive, None), 0), Ok(0), "H1 sets are counted when evaluated");
    // sums that do not fit saturate (and are refused by any limit below u64::MAX)
    assert_eq!(plan(&[40, 40], &[Heuristic::Bf], &[], 3, (Budget::Exhaustive, None), u64::MAX), Ok(u64::MAX));
}

#[test]
fn kg_above_the_contacts_is_refused_for_h2_and_h3_only() {
    for h in [Heuristic::H2, Heuristic::H3] {
        assert_eq!(
            plan(&[5, 2, 1], &[Heuristic::Bf, h], &[], 3, (Budget::Exhaustive, None), u64::MAX),
            Err(BatchError::TooFewContacts { index: 1, heuristic: h, nc: 2, kg: 3 })
        );
        // kg == nc is allowed: one combination for H2, 2^0 = 1 for H3
        assert_eq!(plan(&[3], &[h], &[], 3, (Budget::Exhaustive, None), u64::MAX), Ok(1));
    }
    assert_eq!(plan(&[2, 1], &[Heuristic::Bf, Heuristic::H1, Heuristic::H4], &[], 3, (Budget::Exhaustive, None), u64::MAX), Ok(9 + 3 + 9 + 3));
}

#[test]
fn rows_are_grasp_major_with_the_searchs_numbers() {
    let gs = [six_contacts(), vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (4, 3, 0.5)])];
    let st = Settings::default();
    let control = Control::default();
    let rows = evaluate_batch(&gs, &ALL, &st, 1000, &control).unwrap();
    assert_eq!(rows.len(), gs.len() * ALL.len());
    let mut h1_total = 0;
    for (k, r) in rows.iter().enumerate() {
        let (i, h) = (k / ALL.len(), ALL[k % ALL.len()]);
        assert_eq!((r.grasp_index, r.heuristic), (i, h));
        let g = &gs[i];
        let scorer = Scorer::new(g, &st);
        let want = score_grasp(g, h, &[], &st, 1000, &Control::default()).unwrap();
        assert!(r.error.is_none());
        assert_eq!(r.n_contacts, g.nc);
        assert_eq!(r.pgr.to_bits(), want.pgr.to_bits());
        assert_eq!(r.best_states, want.best_string());
        assert_eq!((r.n_combinations, r.n_admissible, r.n_failed), (want.n_combinations, want.n_admissible, want.n_failed));
        assert_eq!(r.pcr.to_bits(), scorer.pcr.value.to_bits());
        assert!(r.seconds > 0.0 && r.seconds < 60.0, "{}", r.seconds);
        if h == Heuristic::H1 {
            h1_total += r.n_combinations;
        } else {
            assert_eq!(r.n_combinations, spec_count(h, g.nc as u64));
        }
    }
    assert!(rows[0].pgr > 1.0, "the six-contact fixture holds");
    // progress: every pair's combinations, H1's included once known
    let planned = plan(&[6, 4], &ALL, &[], 3, (Budget::Exhaustive, None), 1000).unwrap();
    assert_eq!(control.progress(), (planned + h1_total, planned + h1_total));
}

#[test]
fn an_h1_set_above_the_limit_stops_the_batch_at_its_grasp() {
    let st = Settings::default();
    let mut gs = vec![six_contacts(), vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5)])];
    let h1 = |g: &pgr::grasp::Grasp| Scorer::new(g, &st).set(Heuristic::H1, 3).count();
    gs.sort_by_key(|g| h1(g));
    let (small, large) = (h1(&gs[0]), h1(&gs[1]));
    assert!(small < large, "two H1 sizes: {} {}", small, large);
    let r = evaluate_batch(&gs, &[Heuristic::H1], &st, large - 1, &Control::default());
    assert_eq!(r.unwrap_err(), BatchError::Limit { index: 1, position: 0, heuristic: Heuristic::H1, count: large, limit: large - 1 });
    // at the limit it runs
    let rows = evaluate_batch(&gs, &[Heuristic::H1], &st, large, &Control::default()).unwrap();
    assert_eq!((rows[0].n_combinations, rows[1].n_combinations), (small, large));
}

#[test]
fn a_cancelled_batch_is_an_error() {
    let control = Control::default();
    control.stop();
    assert_eq!(evaluate_batch(&[six_contacts()], &ALL, &Settings::default(), 1000, &control).unwrap_err(), BatchError::Cancelled);
}

#[test]
fn a_panic_message_is_the_payloads() {
    use pgr::error::panic_message;
    assert_eq!(panic_message(&"static text"), "static text");
    assert_eq!(panic_message(&String::from("owned text")), "owned text");
    assert_eq!(panic_message(&42u8), "unknown panic");
}

#[test]
fn a_budget_enumerates_a_prefix_of_the_set() {
    let g = six_contacts();
    let bf = 729u64;
    for (budget, n) in [
        (Budget::Combinations(100), 100),
        (Budget::Combinations(5000), bf),
        (Budget::FractionOfBf(0.5), 364),
        (Budget::FractionOfBf(1.0), bf),
        (Budget::FractionOfBf(1e-9), 1),
    ] {
        assert_eq!(budget.enumerated(bf, 6), n, "{:?}", budget);
        let st = Settings { budget, ..Settings::default() };
        let rows = evaluate_batch(std::slice::from_ref(&g), &[Heuristic::Bf, Heuristic::H4], &st, 1000, &Control::default()).unwrap();
        assert_eq!((rows[0].n_combinations, rows[0].exhaustive), (n, n == bf));
        let h4 = CombinationSet::h4(6).count();
        assert_eq!((rows[1].n_combinations, rows[1].exhaustive), (budget.enumerated(h4, 6), budget.enumerated(h4, 6) == h4));
        // the prefix's maximum, checked combination by combination
        let scorer = Scorer::new(&g, &st);
        let set = CombinationSet::bf(6);
        let mut s = pgr::search::Scratch::new(&scorer.terms);
        let mut best: Option<(f64, String)> = None;
        let mut cur = set.cursor(0);
        for k in 0..n {
            if k > 0 {
                cur.advance();
            }
            if let pgr::search::Eval::Value(q) = pgr::search::evaluate_combination(&scorer.terms, cur.states(), &st, &mut s) {
                if best.as_ref().is_none_or(|b| q > b.0) {
                    best = Some((q, pgr::states::states_string(cur.states())));
                }
            }
        }
        let (q, states) = best.unwrap_or((0.0, String::new()));
        assert_eq!((rows[0].pgr.to_bits(), rows[0].best_states.as_str()), (q.to_bits(), states.as_str()), "{:?}", budget);
    }
    assert!(Budget::Combinations(0).validate().is_err() && Budget::FractionOfBf(0.0).validate().is_err() && Budget::FractionOfBf(1.5).validate().is_err());
    // the plan counts what is enumerated, and the limit applies to it
    let st = Budget::Combinations(100);
    assert_eq!(plan(&[6, 4], &[Heuristic::Bf], &[], 3, (st, None), 100), Ok(100 + 81));
    assert_eq!(
        plan(&[6], &[Heuristic::Bf], &[], 3, (st, None), 99),
        Err(BatchError::Limit { index: 0, position: 0, heuristic: Heuristic::Bf, count: 100, limit: 99 })
    );
}

#[test]
fn the_pattern_profile_partitions_bf() {
    let gs = [six_contacts(), vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (4, 3, 0.5)])];
    let st = Settings::default();
    let control = Control::default();
    let rows = evaluate_batch_full(&gs, &[Heuristic::H4, Heuristic::Bf], &[], &st, 1000, &Extras { profile: true, ..Extras::default() }, &control).unwrap();
    let planned = plan(&[6, 4], &[Heuristic::H4, Heuristic::Bf], &[], 3, (Budget::Exhaustive, None), 1000).unwrap();
    assert_eq!(control.progress(), (planned + 729 + 81, planned + 729 + 81), "the profile is one more bf per grasp");
    for (i, g) in gs.iter().enumerate() {
        assert!(rows[2 * i].profile.is_none(), "only bf rows carry it");
        let bf = &rows[2 * i + 1];
        let profile = bf.profile.as_ref().unwrap();
        let patterns: Vec<Pattern> = profile_patterns(g.nc).collect();
        assert_eq!(profile.len(), (g.nc + 1) * (g.nc + 2) / 2);
        assert_eq!(patterns.iter().map(|p| p.count(g.nc)).sum::<u64>(), 3u64.pow(g.nc as u32));
        // each entry is the search over that pattern's set; their maximum is BF's PGR, bit for bit
        for (p, &v) in patterns.iter().zip(profile) {
            let want = score_grasp(g, Heuristic::Learned, &[*p], &st, 1000, &Control::default()).unwrap();
            assert!(if want.best.is_some() { v.to_bits() == want.pgr.to_bits() } else { v.is_nan() }, "{:?}: {} vs {:?}", p, v, want);
        }
        let best = profile.iter().copied().filter(|v| !v.is_nan()).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(best.to_bits(), bf.pgr.to_bits());
        // the arg-max's pattern has the maximum
        let n1 = bf.best_states.matches('1').count();
        let n2 = bf.best_states.matches('2').count();
        let k = patterns.iter().position(|p| (p.n1, p.n2) == (Some(n1), Some(n2))).unwrap();
        assert_eq!(profile[k].to_bits(), bf.pgr.to_bits());
    }
    assert!(rows[1].pgr > 1.0, "the six-contact fixture holds");
}

#[test]
fn each_learned_heuristic_of_a_batch_takes_its_own_patterns() {
    let gs = [six_contacts(), vizzy_grasp(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (4, 3, 0.5)])];
    let st = Settings::default();
    let a = vec![Pattern::rest(3, 0)];
    let b = vec![Pattern::rest(2, 2), Pattern::rest(2, 1)];
    let hs = [Heuristic::Learned, Heuristic::H4, Heuristic::Learned];
    let rows = evaluate_batch_full(&gs, &hs, &[a.clone(), b.clone()], &st, 1000, &Extras::default(), &Control::default()).unwrap();
    for (i, g) in gs.iter().enumerate() {
        for (k, pats) in [(0, &a), (2, &b)] {
            let want = score_grasp(g, Heuristic::Learned, pats, &st, 1000, &Control::default()).unwrap();
            let r = &rows[3 * i + k];
            assert_eq!((r.pgr.to_bits(), r.n_combinations), (want.pgr.to_bits(), want.n_combinations));
            assert_eq!(r.n_combinations, pats.iter().map(|p| p.count(g.nc)).sum::<u64>());
        }
    }
    let planned = plan(&[6], &hs, &[a, b], 3, (Budget::Exhaustive, None), 1000).unwrap();
    assert_eq!(planned, 20 + CombinationSet::h4(6).count() + (15 * 6 + 15 * 4));
}

#[test]
fn the_max_mass_is_bracketed_to_the_resolution() {
    use pgr::capacity::{margin_under, max_mass, MassSearch};
    let g = six_contacts();
    let st = Settings::default();
    let c = Control::default();
    let search = MassSearch::default();
    for h in [Heuristic::H2, Heuristic::H4] {
        let m = max_mass(&g, h, &[], &st, &search, 1000, &c).unwrap();
        assert!(!m.capped && m.kg > 0.01, "{:?}", m);
        assert!(m.fails_kg > m.kg && m.fails_kg - m.kg <= search.resolution_kg);
        assert!(margin_under(&g, m.kg, &search, h, &[], &st, 1000, &c).unwrap() >= 0.0);
        let above = margin_under(&g, m.fails_kg, &search, h, &[], &st, 1000, &c).unwrap();
        assert!(above < 0.0 || above.is_nan(), "{}", above);
        // a cap below it: held at the cap
        let capped = max_mass(&g, h, &[], &st, &MassSearch { cap_kg: m.kg / 2.0, ..search }, 1000, &c).unwrap();
        assert!(capped.capped && capped.kg == m.kg / 2.0);
    }
    // the batch carries it on every row, outside the rows' own numbers
    let extras = Extras { max_mass: Some(search), ..Extras::default() };
    let rows = evaluate_batch_full(std::slice::from_ref(&g), &[Heuristic::H2, Heuristic::H4], &[], &st, 1000, &extras, &c).unwrap();
    let plain = evaluate_batch(std::slice::from_ref(&g), &[Heuristic::H2, Heuristic::H4], &st, 1000, &Control::default()).unwrap();
    for (r, p) in rows.iter().zip(&plain) {
        assert_eq!(r.max_mass.unwrap(), max_mass(&g, r.heuristic, &[], &st, &search, 1000, &Control::default()).unwrap());
        assert_eq!(r.pgr.to_bits(), p.pgr.to_bits());
    }
    assert!(MassSearch { gravity: [0.0; 3], ..search }.validate().is_err());
    assert!(MassSearch { cap_kg: -1.0, ..search }.validate().is_err());
}

#[test]
fn the_load_is_the_grasps_own_wrench_plus_the_weight() {
    use pgr::capacity::{margin_under, MassSearch};
    let contacts = [(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (1, 2, 0.4), (2, 2, 0.5), (4, 3, 0.5)];
    let own = [0.5, -1.0, 2.0, 10.0, -20.0, 5.0];
    let search = MassSearch { gravity: [0.0, 1.0, -9.0], com_offset_mm: [3.0, 0.0, -2.0], ..MassSearch::default() };
    let st = Settings::default();
    let margin = Settings { objective: pgr::objective::Objective::Margin, ..st };
    let kg = 0.2;
    // written out: force m g, moment r × m g, added to the row's own wrench
    let f = [0.0, kg, -9.0 * kg];
    let r = [3.0, 0.0, -2.0];
    let m = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
    let total: Vec<f64> = (0..6).map(|k| own[k] + if k < 3 { f[k] } else { m[k - 3] }).collect();
    let loaded = pgr::grasp::Grasp::new(pgr::grasp::GraspParts { wrench: Some(total), ..common::vizzy_parts(&contacts) }).unwrap().0;
    let g = pgr::grasp::Grasp::new(pgr::grasp::GraspParts { wrench: Some(own.to_vec()), ..common::vizzy_parts(&contacts) }).unwrap().0;
    for h in [Heuristic::H2, Heuristic::H4] {
        let want = score_grasp(&loaded, h, &[], &margin, 1000, &Control::default()).unwrap().pgr;
        let got = margin_under(&g, kg, &search, h, &[], &st, 1000, &Control::default()).unwrap();
        assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{:?}: {} vs {}", h, got, want);
        // and the objective of the settings does not matter: the margin decides
        assert_eq!(got.to_bits(), margin_under(&g, kg, &search, h, &[], &margin, 1000, &Control::default()).unwrap().to_bits());
    }
}

#[test]
fn the_mass_search_marches_geometrically_then_stops_at_the_cap() {
    use pgr::capacity::{max_mass, MassSearch};
    let g = six_contacts();
    let st = Settings::default();
    let d = MassSearch::default();
    // a cap three growth steps above the start: 0, 1 g, 1.25 g, 1.5625 g, 1.953125 g = cap
    let cap = d.start_kg * d.growth.powi(3);
    let m = max_mass(&g, Heuristic::H4, &[], &st, &MassSearch { cap_kg: cap, ..d }, 1000, &Control::default()).unwrap();
    assert_eq!((m.capped, m.kg, m.probes), (true, cap, 5));
    let m = max_mass(&g, Heuristic::H4, &[], &st, &d, 1000, &Control::default()).unwrap();
    // the march to the first failure, then a bisection of the last step to 1 g
    let marched = (m.fails_kg / d.start_kg).ln() / d.growth.ln();
    let steps = ((m.kg.max(d.start_kg) * d.growth - m.kg) / d.resolution_kg).log2().ceil().max(0.0) as u32;
    assert!(m.probes >= 2 + marched.floor() as u32 && m.probes <= 3 + marched.ceil() as u32 + steps + 1, "{:?} {} {}", m, marched, steps);
    // the rules of a search
    assert!(d.validate().is_ok() && MassSearch { cap_kg: d.start_kg, ..d }.validate().is_ok());
    for bad in [
        MassSearch { cap_kg: d.start_kg / 2.0, ..d },
        MassSearch { cap_kg: 2e9, ..d },
        MassSearch { growth: 1.0, ..d },
        MassSearch { growth: f64::INFINITY, ..d },
        MassSearch { start_kg: 0.0, ..d },
        MassSearch { resolution_kg: 0.0, ..d },
        MassSearch { gravity: [0.0, 0.0, f64::NAN], ..d },
    ] {
        assert!(bad.validate().is_err(), "{:?}", bad);
    }
}

/// The budget's rules at their boundaries: at least 1 combination; a fraction in (0, 1].
#[test]
fn a_budget_is_checked_at_its_boundaries() {
    for ok in [
        Budget::Exhaustive,
        Budget::Combinations(1),
        Budget::Combinations(u64::MAX),
        Budget::FractionOfBf(1.0),
        Budget::FractionOfBf(0.5),
        Budget::FractionOfBf(f64::MIN_POSITIVE),
    ] {
        assert_eq!(ok.validate(), Ok(()), "{:?}", ok);
    }
    for bad in [
        Budget::Combinations(0),
        Budget::FractionOfBf(0.0),
        Budget::FractionOfBf(-0.0),
        Budget::FractionOfBf(-0.5),
        Budget::FractionOfBf(1.0 + f64::EPSILON),
        Budget::FractionOfBf(f64::INFINITY),
        Budget::FractionOfBf(f64::NAN),
    ] {
        assert!(bad.validate().is_err(), "{:?}", bad);
    }
}
