//! Probabilistic pose noise: the object is not exactly where perception said. For a
//! pose, `samples` perturbed poses are drawn from a Gaussian (independent per axis: position
//! σ in mm, roll/pitch/yaw σ in rad), each is grasped anew (SPEC §8) and scored like the pose
//! itself. The statistics: mean and 5/50/95 % quantiles of PGR, the success probability
//! `P(PGR ≥ PGR₀ − ψ)` (PGR₀: the nominal pose's; NaN where PGR₀ ≤ ψ) and `P(PGR > 0)`, each
//! with its 95 % Wilson score interval.
//!
//! Reproducible: the draws of the k-th pose of a grid come from a ChaCha generator
//! (`rand::rngs::StdRng`, the version pinned in Cargo.lock) keyed by (seed, k), all drawn before
//! any is scored, so they do not depend on the thread count. Perturbed poses are not lifted off
//! the palm (a cube resting on it wants σ_z = 0 and small roll/pitch σ).

use crate::error::FieldError;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// Most samples per pose.
pub const MAX_NOISE_SAMPLES: usize = 100_000;
/// The two-sided 95 % normal quantile of the Wilson interval.
const Z95: f64 = 1.959_963_984_540_054;

/// The noise model of a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    pub pos_sigma_mm: [f64; 3],
    /// roll, pitch, yaw σ, rad
    pub rot_sigma: [f64; 3],
    pub samples: usize,
    pub seed: u64,
    /// the success tolerance ψ of `P(PGR ≥ PGR₀ − ψ)`
    pub psi: f64,
}

impl Noise {
    pub fn validate(&self) -> Result<(), FieldError> {
        if let Some(s) = self.pos_sigma_mm.iter().find(|s| !(**s >= 0.0 && s.is_finite())) {
            return Err(FieldError::new("pos_sigma_mm", format!("{} (a σ is finite and >= 0)", s)));
        }
        if let Some(s) = self.rot_sigma.iter().find(|s| !(**s >= 0.0 && s.is_finite())) {
            return Err(FieldError::new("rot_sigma_deg", format!("{} (a σ is finite and >= 0)", s)));
        }
        if self.samples == 0 || self.samples > MAX_NOISE_SAMPLES {
            return Err(FieldError::new("samples", format!("{} (from 1 to {})", self.samples, MAX_NOISE_SAMPLES)));
        }
        if !(self.psi >= 0.0 && self.psi.is_finite()) {
            return Err(FieldError::new("psi", format!("{} (finite and >= 0)", self.psi)));
        }
        Ok(())
    }

    /// The perturbations (dx, dy, dz in mm, droll, dpitch, dyaw in rad) of pose `k`.
    pub fn draws(&self, k: u64) -> Vec<[f64; 6]> {
        // the 32-byte ChaCha seed: the user's seed, then the pose index (distinct for every pair)
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&self.seed.to_le_bytes());
        key[8..16].copy_from_slice(&k.to_le_bytes());
        let mut rng = StdRng::from_seed(key);
        let sigma = [self.pos_sigma_mm[0], self.pos_sigma_mm[1], self.pos_sigma_mm[2], self.rot_sigma[0], self.rot_sigma[1], self.rot_sigma[2]];
        let unit = Normal::new(0.0, 1.0).expect("a unit normal");
        (0..self.samples).map(|_| std::array::from_fn(|a| sigma[a] * unit.sample(&mut rng))).collect()
    }
}

/// The 95 % Wilson score interval of `k` successes in `n` trials. It contains its estimate
/// `k / n`, and its ends are exactly 0 when `k = 0` and exactly 1 when `k = n` (where rounding
/// of the formula would leave 2.8e-17 and 0.9999999999999999).
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    let (kf, nf) = (k as f64, n as f64);
    let p = kf / nf;
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * nf)) / (1.0 + z2 / nf);
    let half = Z95 / (1.0 + z2 / nf) * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    let lo = if k == 0 { 0.0 } else { (centre - half).clamp(0.0, p) };
    let hi = if k >= n { 1.0 } else { (centre + half).clamp(p, 1.0) };
    (lo, hi)
}

/// The q-quantile of sorted values by linear interpolation between order statistics (numpy's
/// default, "linear").
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The statistics of one pose's samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseStats {
    pub mean: f64,
    pub q05: f64,
    pub q50: f64,
    pub q95: f64,
    pub p_success: f64,
    pub p_success_ci: (f64, f64),
    pub p_hold: f64,
    pub p_hold_ci: (f64, f64),
}

impl NoiseStats {
    /// The statistics of sample PGRs `pgrs` (NaN counts as a failure and is left out of the
    /// mean and quantiles) against the nominal `pgr0`.
    pub fn of(pgrs: &[f64], pgr0: f64, psi: f64) -> NoiseStats {
        let n = pgrs.len();
        let mut finite: Vec<f64> = pgrs.iter().copied().filter(|v| v.is_finite()).collect();
        finite.sort_by(f64::total_cmp);
        let success = pgrs.iter().filter(|&&v| v >= pgr0 - psi).count();
        let hold = pgrs.iter().filter(|&&v| v > 0.0).count();
        let (mean, q05, q50, q95) = if finite.is_empty() {
            (f64::NAN, f64::NAN, f64::NAN, f64::NAN)
        } else {
            let mean = finite.iter().sum::<f64>() / finite.len() as f64;
            (mean, quantile(&finite, 0.05), quantile(&finite, 0.5), quantile(&finite, 0.95))
        };
        // success is undefined where the nominal grasp is itself within ψ of nothing (PGR₀ ≤ ψ:
        // every sample would "succeed"), as the variation study gives such a pose no variation
        let (p_success, p_success_ci) = if pgr0 > psi { (success as f64 / n as f64, wilson(success, n)) } else { (f64::NAN, (f64::NAN, f64::NAN)) };
        NoiseStats { mean, q05, q50, q95, p_success, p_success_ci, p_hold: hold as f64 / n as f64, p_hold_ci: wilson(hold, n) }
    }
}
