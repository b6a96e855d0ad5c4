//! Pose noise (`pgr::noise`): the statistics of known samples against values computed by hand
//! (and by numpy), the Wilson interval's ends, and the distribution of the draws per axis.

use pgr::noise::{quantile, wilson, Noise, NoiseStats};

/// 0, 1, 4, …, 400 (21 squares: skewed, so mean, median and the quantiles all differ) and a NaN.
fn squares_and_nan() -> Vec<f64> {
    let mut v: Vec<f64> = (0..=20).map(|i| (i * i) as f64).collect();
    v.push(f64::NAN);
    v
}

#[test]
fn the_statistics_of_known_samples() {
    // numpy: a = arange(21.)**2; a.mean() = 136.666…, quantile(a, [.05, .5, .95]) = 1, 100, 361
    let s = NoiseStats::of(&squares_and_nan(), 100.0, 3.0);
    assert_eq!(s.mean, 2870.0 / 21.0, "the mean of the finite samples (NaN left out)");
    assert_eq!((s.q05, s.q50, s.q95), (1.0, 100.0, 361.0));
    // success: PGR >= 97, i.e. 100, 121, …, 400: 11 of the 22 samples (the NaN fails)
    assert_eq!(s.p_success, 11.0 / 22.0);
    // hold: PGR > 0: 20 of 22 (0 and NaN fail)
    assert_eq!(s.p_hold, 20.0 / 22.0);
    // the Wilson interval written out in Python from its textbook formula, z = 1.959963984540054
    let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-15;
    assert!(close(s.p_success_ci, (0.3072210627372502, 0.6927789372627497)), "{:?}", s.p_success_ci);
    assert!(close(s.p_hold_ci, (0.7218505315839417, 0.9747045710090046)), "{:?}", s.p_hold_ci);
}

#[test]
fn quantiles_interpolate_linearly_between_order_statistics() {
    // numpy's default ("linear", Hyndman–Fan type 7): position q (n − 1). 11 squares: 0.05 → 0.5
    // (half-way between 0 and 1), 0.1 → 1, 0.5 → 25, 0.95 → 90.5 (half-way between 81 and 100)
    let v: Vec<f64> = (0..=10).map(|i| (i * i) as f64).collect();
    assert_eq!([0.05, 0.1, 0.5, 0.95].map(|q| quantile(&v, q)), [0.5, 1.0, 25.0, 90.5]);
    let s = NoiseStats::of(&v, 0.0, 0.0);
    assert_eq!((s.mean, s.q05, s.q50, s.q95), (35.0, 0.5, 25.0, 90.5));
    // the order of the samples does not matter
    let mut r = v.clone();
    r.reverse();
    assert_eq!(NoiseStats::of(&r, 0.0, 0.0).q05, 0.5);
}

#[test]
fn success_is_nan_where_the_nominal_is_within_psi_and_all_nan_samples_have_no_quantiles() {
    let s = NoiseStats::of(&squares_and_nan(), 3.0, 3.0);
    assert!(s.p_success.is_nan() && s.p_success_ci.0.is_nan() && s.p_success_ci.1.is_nan());
    let s = NoiseStats::of(&[f64::NAN; 4], 10.0, 3.0);
    assert!(s.mean.is_nan() && s.q05.is_nan() && s.q50.is_nan() && s.q95.is_nan());
    assert_eq!((s.p_success, s.p_hold), (0.0, 0.0));
    assert_eq!((s.p_success_ci.0, s.p_hold_ci.0), (0.0, 0.0));
}

#[test]
fn the_wilson_interval_contains_its_estimate_with_exact_ends() {
    for n in [1, 2, 3, 7, 10, 22, 100, 1000, 12_345, 100_000] {
        let (lo, hi) = wilson(n, n);
        assert_eq!(hi, 1.0, "all {} succeed", n);
        assert!(lo > 0.0 && lo < 1.0);
        let (lo, hi) = wilson(0, n);
        assert_eq!(lo, 0.0, "none of {} succeeds", n);
        assert!(hi > 0.0 && hi < 1.0);
        for k in 0..=n.min(200) {
            let p = k as f64 / n as f64;
            let (lo, hi) = wilson(k, n);
            assert!(0.0 <= lo && lo <= p && p <= hi && hi <= 1.0, "k {} n {}: {} {} {}", k, n, lo, p, hi);
        }
    }
    // the textbook values (Python, as above) at both ends
    assert!((wilson(7, 7).0 - 0.6456695649333126).abs() < 1e-15);
    assert!((wilson(0, 100).1 - 0.03699349820698568).abs() < 1e-15);
    let s = NoiseStats::of(&[5.0; 9], 5.0, 1.0);
    assert_eq!((s.p_success, s.p_success_ci.1, s.p_hold, s.p_hold_ci.1), (1.0, 1.0, 1.0, 1.0));
}

const N: usize = 20_000;

fn noise(seed: u64) -> Noise {
    Noise { pos_sigma_mm: [0.5, 2.0, 3.0], rot_sigma: [0.01, 0.02, 0.05], samples: N, seed, psi: 3.0 }
}

/// Per axis: the sample mean and standard deviation of the draws against the model's σ, and the
/// correlation of every pair of axes against 0. With n = 20,000 the standard errors are
/// σ/√n (mean), σ/√(2n) (s/σ: 0.5 %) and 1/√n (a correlation); a bound of 5 standard errors
/// has a false-alarm rate of 6e-7 per statistic (21 statistics per seed, 3 seeds: about 4e-5 in
/// all, and the seeds are fixed, so the test is deterministic). A σ off by 3 % (s/σ) fails.
#[test]
fn the_draws_are_independent_normals_with_each_axis_sigma() {
    for seed in [0, 7, 1 << 40] {
        let nz = noise(seed);
        let d = nz.draws(3);
        assert_eq!(d.len(), N);
        let sigma = [nz.pos_sigma_mm[0], nz.pos_sigma_mm[1], nz.pos_sigma_mm[2], nz.rot_sigma[0], nz.rot_sigma[1], nz.rot_sigma[2]];
        let n = N as f64;
        let mut z = vec![[0.0; 6]; N];
        for (row, zr) in d.iter().zip(z.iter_mut()) {
            for a in 0..6 {
                zr[a] = row[a] / sigma[a];
            }
        }
        for a in 0..6 {
            let mean = z.iter().map(|r| r[a]).sum::<f64>() / n;
            let sd = (z.iter().map(|r| (r[a] - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
            assert!(mean.abs() < 5.0 / n.sqrt(), "seed {} axis {}: mean {} σ", seed, a, mean);
            assert!((sd - 1.0).abs() < 5.0 / (2.0 * n).sqrt(), "seed {} axis {}: s/σ = {}", seed, a, sd);
            // the fourth moment of a normal is 3 (a heavier or lighter tail fails; SE √(96/n))
            let kurt = z.iter().map(|r| ((r[a] - mean) / sd).powi(4)).sum::<f64>() / n;
            assert!((kurt - 3.0).abs() < 5.0 * (96.0 / n).sqrt(), "seed {} axis {}: kurtosis {}", seed, a, kurt);
            for b in a + 1..6 {
                let c = z.iter().map(|r| r[a] * r[b]).sum::<f64>() / n;
                assert!(c.abs() < 5.0 / n.sqrt(), "seed {} axes {} {}: correlation {}", seed, a, b, c);
            }
        }
    }
}

#[test]
fn the_draws_are_keyed_by_seed_and_pose_and_a_zero_sigma_is_zero() {
    let nz = Noise { samples: 50, ..noise(1) };
    assert_eq!(nz.draws(4), nz.draws(4));
    assert_ne!(nz.draws(4), nz.draws(5));
    assert_ne!(nz.draws(4), Noise { seed: 2, ..nz }.draws(4));
    let flat = Noise { pos_sigma_mm: [0.0, 1.0, 0.0], rot_sigma: [0.0, 0.0, 1.0], ..nz };
    assert!(flat.draws(0).iter().all(|d| d[0] == 0.0 && d[2] == 0.0 && d[3] == 0.0 && d[4] == 0.0 && d[1] != 0.0 && d[5] != 0.0));
}
