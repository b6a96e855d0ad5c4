//! The rank test, P's rows and the orthonormal range against their references.
use super::*;
use crate::grasp::tests::tri_grasp;
use crate::grasp::{Array2, Grasp};
use crate::quasistatic::StateTwoFrame;

/// A deterministic generator of values in (-1, 1) from `seed`.
fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// P's rows in lanes (both lane arithmetics) against the scalar rows, bit for bit, for
/// nz = 1–4 and mixes of state-1 and state-2 contacts.
fn check<const NZ: usize>() {
    let mut parts = tri_grasp();
    let nq = parts.jacobian.cols;
    parts.synergy = Array2::new((0..nq * NZ).map(|t| ((t * 37 % 17) as f64 - 8.0) / 7.0).collect(), nq, NZ);
    parts.kc = Some(vec![1.0, 0.37, 2.5]);
    let grasp = Grasp::new(parts).unwrap().0;
    let terms = GraspTerms::new(&grasp, StateTwoFrame::Normal);
    let v: Vec<f64> = (0..NZ * nq).map(|t| ((t * 29 % 23) as f64 - 11.0) / 3.0).collect();
    let t6: Vec<f64> = (0..6 * NZ).map(|t| ((t * 13 % 19) as f64 - 9.0) / 5.0).collect();
    for states in [[1u8, 1, 1], [2, 1, 2], [1, 3, 2], [2, 2, 2]] {
        let mut kept = Vec::new();
        let mut row = 0;
        for (contact, &state) in states.iter().enumerate().filter(|(_, &s)| s != 3) {
            kept.push(Kept { contact, state, row });
            row += if state == 1 { 3 } else { 1 };
        }
        // the rows as the scalar code leaves them (column-major), or from the lanes
        let run = |f: &dyn Fn(PRows<'_>) -> f64, lanes: bool| {
            let (mut p, mut prow, mut vt) = (vec![7.0; 9 * NZ], vec![[7.0; WIDTH]; 9], vec![[0.0; WIDTH]; nq]);
            let n = f(PRows { v: &v, t6: &t6, p: &mut p, prow: &mut prow, mmax: 9, vt: &mut vt });
            let cols = (0..9 * NZ).map(|t| if lanes { prow[t % 9][t / 9] } else { p[t] });
            (n.to_bits(), cols.map(f64::to_bits).collect::<Vec<_>>())
        };
        let want = run(&|o| p_rows_scalar(&terms, &kept, o), false);
        // SAFETY: Portable needs no CPU feature
        assert_eq!(run(&|o| unsafe { p_rows_lanes::<Portable, NZ>(&terms, &kept, o) }, true), want, "nz {NZ} {states:?}");
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX
            assert_eq!(run(&|o| unsafe { p_rows_avx::<NZ>(&terms, &kept, o) }, true), want, "nz {NZ} {states:?} (AVX)");
        }
        assert_eq!(run(&|o| p_rows::<NZ>(&terms, &kept, o), true), want);
    }
}

/// The scaled S of A and its factor (None when Chol6 refuses it).
fn scaled(a: &Matrix6<f64>) -> Option<Chol6> {
    let d: [f64; 6] = std::array::from_fn(|i| a[(i, i)].sqrt());
    Chol6::new(&std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)] / (d[i] * d[j]))))
}

/// The iteration's verdict: of rank 6 and determined.
fn passes(c: &Chol6) -> bool {
    inverse_iteration_lambda(c) > DETERMINED_TOL
}

/// S of eigenvalues `lmin` and 0.05–1 (random eigenvectors), its rows scaled by 10^±3.
fn conditioned(next: &mut impl FnMut() -> f64, lmin: f64) -> Matrix6<f64> {
    let q = Matrix6::from_fn(|_, _| next()).qr().q();
    let scale = nalgebra::Vector6::from_fn(|_, _| 10f64.powf(3.0 * next()));
    let ev = Matrix6::from_diagonal(&nalgebra::Vector6::from_fn(|i, _| if i == 0 { lmin } else { 0.05 + next().abs() }));
    let a = Matrix6::from_diagonal(&scale) * q * ev * q.transpose() * Matrix6::from_diagonal(&scale);
    (a + a.transpose()) * 0.5
}

/// The structural check's three verdicts by the scaled λ_min: rank-deficient at or below
/// RANK_TOL, not determined up to DETERMINED_TOL, admitted above (away from the two bounds,
/// where the row scaling and the iteration's estimate could tip the verdict).
#[test]
fn the_structural_check_refuses_singular_and_undetermined_combinations() {
    let mut next = uniform(777u64);
    for case in 0..600 {
        let lmin = [1e-16, 1e-14, 3e-12 * 10.0, 1e-10, 1e-9, 1e-7, 1e-5, 1e-2][case % 8];
        // S's λ_min is that of the scaled matrix: rescaling back gives λ within a factor ~6
        let a = conditioned(&mut next, lmin);
        let d: [f64; 6] = std::array::from_fn(|i| a[(i, i)].sqrt());
        let s = Matrix6::from_fn(|i, j| a[(i, j)] / (d[i] * d[j]));
        let l = s.symmetric_eigenvalues().min();
        let got = cholesky6(&a);
        if l < RANK_TOL / 10.0 {
            assert_eq!(got.err(), Some(Refusal::RankDeficient), "case {case}: λ {l:e}");
        } else if l > RANK_TOL * 10.0 && l < DETERMINED_TOL / 10.0 {
            assert_eq!(got.err(), Some(Refusal::Undetermined), "case {case}: λ {l:e}");
        } else if l > DETERMINED_TOL * 10.0 {
            assert!(got.is_ok(), "case {case}: λ {l:e}");
        }
    }
}

/// Where the bound certifies λ_min, the inverse iteration passes: the rank test decides the
/// same with or without it. On S of every conditioning (λ_min from 1e-17 to 1, random
/// eigenvectors), and on every combination of a small grasp.
#[test]
fn the_certified_bound_never_passes_what_the_iteration_refuses() {
    let mut next = uniform(12345u64);
    let (mut certified, mut iterated, mut refused) = (0, 0, 0);
    for case in 0..3000 {
        let q = Matrix6::from_fn(|_, _| next()).qr().q();
        let lmin = 10f64.powf(-17.0 * (case % 100) as f64 / 99.0);
        let ev = Matrix6::from_diagonal(&nalgebra::Vector6::from_fn(|i, _| if i == 0 { lmin } else { 0.05 + next().abs() }));
        let a = q * ev * q.transpose();
        let a = (a + a.transpose()) * 0.5;
        let Some(c) = scaled(&a) else { continue };
        let passes = passes(&c);
        if lambda_min_bound(&c) > CERTAIN_LAMBDA {
            assert!(passes, "case {case}: certified but the iteration refuses");
            certified += 1;
        } else if passes {
            iterated += 1;
        } else {
            refused += 1;
        }
    }
    assert!(certified > 1000 && iterated > 10 && refused > 100, "{certified} {iterated} {refused}");
    // and cholesky6 itself against the test as it was (the whole S, always the iteration):
    // the same decisions, the same factors, bit for bit
    let old = |a: &Matrix6<f64>| {
        let d: [f64; 6] = std::array::from_fn(|i| a[(i, i)].sqrt());
        let mut c = scaled(a)?;
        if !passes(&c) {
            return None;
        }
        (0..6).for_each(|i| (0..=i).for_each(|j| c.l[i][j] *= d[i]));
        Some(c)
    };
    let (mut same_some, mut same_none) = (0, 0);
    for case in 0..1000 {
        let q = Matrix6::from_fn(|_, _| next()).qr().q();
        let lmin = 10f64.powf(-17.0 * (case % 100) as f64 / 99.0);
        let scale = nalgebra::Vector6::from_fn(|_, _| 10f64.powf(3.0 * next()));
        let ev = Matrix6::from_diagonal(&nalgebra::Vector6::from_fn(|i, _| if i == 0 { lmin } else { 0.05 + next().abs() }));
        let a = Matrix6::from_diagonal(&scale) * q * ev * q.transpose() * Matrix6::from_diagonal(&scale);
        let a = (a + a.transpose()) * 0.5;
        match (cholesky6(&a).ok(), old(&a)) {
            (Some(x), Some(y)) => {
                assert_eq!(x.l.map(|r| r.map(f64::to_bits)), y.l.map(|r| r.map(f64::to_bits)), "case {case}");
                same_some += 1;
            }
            (None, None) => same_none += 1,
            (x, y) => panic!("case {case}: {} against {}", x.is_some(), y.is_some()),
        }
    }
    assert!(same_some > 300 && same_none > 100, "{same_some} {same_none}");
    let grasp = Grasp::new(tri_grasp()).unwrap().0;
    let terms = GraspTerms::new(&grasp, StateTwoFrame::Normal);
    for code in 0..27usize {
        let states = [code / 9 % 3, code / 3 % 3, code % 3];
        let mut a = Matrix6::zeros();
        for (i, &s) in states.iter().enumerate().filter(|(_, &s)| s < 2) {
            a += terms.a_share[2 * i + s];
        }
        if let Some(c) = scaled(&a) {
            assert!(!(lambda_min_bound(&c) > CERTAIN_LAMBDA) || passes(&c), "{states:?}");
        }
    }
}

#[test]
fn p_rows_in_lanes_are_the_scalar_rows() {
    check::<1>();
    check::<2>();
    check::<3>();
    check::<4>();
}

/// The orthonormal range from P's rows in lanes against the scalar one, bit for bit (r, E's
/// first r columns, and `ec`'s), on both lane arithmetics: random P of full rank, of rank
/// below nz (a column a combination of others, a zero column, a column of −0.0 and zeros),
/// a P below the tolerance, and rows of exact zeros.
#[test]
fn the_range_in_lanes_is_the_scalar_range() {
    let mut next = uniform(99u64);
    let mut ranks = [0usize; WIDTH + 1];
    for case in 0..400 {
        let nz = 1 + case % WIDTH;
        let (m, cs) = (6 + case % 11, 20);
        let mut p = vec![0.0; nz * cs];
        for c in 0..nz {
            for i in 0..m {
                p[c * cs + i] = if (case / 4) % 5 == 1 && i % 3 == 0 { 0.0 } else { 10.0 * next() };
            }
        }
        match (case / 4) % 5 {
            // the last column a combination of the others, or zero, or −0.0 and zeros
            2 if nz > 1 => (0..m).for_each(|i| p[(nz - 1) * cs + i] = 0.5 * p[i] - 2.0 * p[(nz - 2) * cs + i]),
            3 => (0..m).for_each(|i| p[(nz - 1) * cs + i] = if i % 2 == 0 { -0.0 } else { 0.0 }),
            _ => {}
        }
        let tol = if case % 20 == 19 { 1e3 } else { 1e-9 };
        let mut want_e = vec![7.0; cs * nz];
        let mut want_ec = vec![7.0; nz * cs];
        let r = orthonormal_range(&mut p.clone(), &mut want_e, &mut want_ec, m, nz, tol, &mut vec![false; nz]);
        ranks[r] += 1;
        let prow: Vec<L> = (0..cs).map(|i| std::array::from_fn(|c| if c < nz { p[c * cs + i] } else { 0.0 })).collect();
        type Run<'a> = Box<dyn Fn(&mut [L], &mut [f64], &mut [f64]) -> usize + 'a>;
        let mut runs: Vec<(&str, Run<'_>)> = vec![
            // SAFETY: Portable needs no CPU feature
            ("portable", Box::new(|pr, e, ec| unsafe { range_lanes::<Portable>(pr, e, ec, m, nz, tol) })),
            ("dispatch", Box::new(|pr, e, ec| orthonormal_range_lanes(pr, e, ec, m, nz, tol))),
        ];
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX
            runs.push(("avx", Box::new(|pr, e, ec| unsafe { range_avx(pr, e, ec, m, nz, tol) })));
        }
        for (name, run) in runs {
            let (mut e, mut ec) = (vec![7.0; cs * nz], vec![7.0; nz * cs]);
            assert_eq!(run(&mut prow.clone(), &mut e, &mut ec), r, "case {case} {name}");
            let first_r = |x: &[f64], rowmajor: bool| -> Vec<u64> {
                (0..m).flat_map(|i| (0..r).map(move |c| (i, c))).map(|(i, c)| x[if rowmajor { i * nz + c } else { c * cs + i }].to_bits()).collect()
            };
            assert_eq!(first_r(&e, true), first_r(&want_e, true), "case {case} {name}: E");
            assert_eq!(first_r(&ec, false), first_r(&want_ec, false), "case {case} {name}: ec");
        }
    }
    // full rank, rank-deficient and empty ranges all met
    assert!(ranks[0] > 0 && ranks[WIDTH] > 0 && ranks[1..WIDTH].iter().all(|&n| n > 0), "{ranks:?}");
}
