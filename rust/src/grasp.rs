//! The immutable grasp model (SPEC §2) and its validation.
//!
//! A [`Grasp`] is built once from raw arrays ([`GraspParts`]) and never changes; every
//! evaluation of it reads it concurrently. Validation names the offending field so that the
//! front end can report file, row and field.

use crate::error::FieldError;
use nalgebra::Vector3;

/// A dense row-major matrix as it arrives from the outside.
#[derive(Clone, Debug, Default)]
pub struct Array2 {
    pub data: Vec<f64>,
    pub rows: usize,
    pub cols: usize,
}

impl Array2 {
    pub fn new(data: Vec<f64>, rows: usize, cols: usize) -> Self {
        debug_assert_eq!(data.len(), rows * cols);
        Array2 { data, rows, cols }
    }
    pub fn identity(n: usize) -> Self {
        let mut data = vec![0.0; n * n];
        for i in 0..n {
            data[i * n + i] = 1.0;
        }
        Array2 { data, rows: n, cols: n }
    }
    pub fn at(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.cols + c]
    }
}

/// Raw inputs of a grasp; optional parts default as documented on [`Grasp`].
#[derive(Clone, Debug, Default)]
pub struct GraspParts {
    pub points: Array2,
    pub normals: Array2,
    pub center: Vec<f64>,
    pub jacobian: Array2,
    pub synergy: Array2,
    pub kq: Option<Array2>,
    pub kz: Option<Array2>,
    pub kc: Option<Vec<f64>>,
    pub wrench: Option<Vec<f64>>,
    pub mu: f64,
    pub fmin: f64,
    pub fmax: f64,
}

/// One grasp: `nc` hard-finger contacts, a hand with `nq` joints driven by `nz` synergies.
///
/// * `points`, `normals` (unit, into the object), `center`: world frame, mm.
/// * `jacobian`: 3nc x nq, translational rows of contact i at rows 3i..3i+3.
/// * `synergy` S: nq x nz; `kq` (nq x nq, default I), `kz` (nz x nz, default I): symmetric
///   positive definite stiffness; `kc` (nc, default 1): isotropic contact stiffness.
/// * `wrench` w (6, default 0): external force and moment on the object.
/// * `mu` > 0, 0 <= `fmin` < `fmax`.
#[derive(Clone, Debug)]
pub struct Grasp {
    pub nc: usize,
    pub nq: usize,
    pub nz: usize,
    pub points: Vec<Vector3<f64>>,
    pub normals: Vec<Vector3<f64>>,
    pub center: Vector3<f64>,
    pub jacobian: Array2,
    pub synergy: Array2,
    pub kq: Array2,
    pub kz: Array2,
    pub kc: Vec<f64>,
    pub wrench: [f64; 6],
    pub mu: f64,
    pub fmin: f64,
    pub fmax: f64,
}

/// Friction coefficient, minimum normal force (N) and maximum force (N) when a grasp does
/// not give them (SPEC §4).
pub const DEFAULT_MU: f64 = 0.8;
pub const DEFAULT_FMIN: f64 = 1.0;
pub const DEFAULT_FMAX: f64 = 30.0;

/// Largest supported number of joints and of synergies (a real hand has tens).
pub const MAX_JOINTS: usize = 256;
/// Largest supported `nc · nq²`: the per-grasp model and workspaces hold a few nq x nq blocks
/// per contact, so this bounds their memory (~32 MiB each) instead of aborting on allocation.
pub const MAX_MODEL_SIZE: usize = 1 << 22;

/// Normals whose length is off by more than this are renormalised with a warning.
pub const NORMAL_WARN_TOL: f64 = 1e-6;
/// Normals shorter than this are rejected.
pub const NORMAL_MIN_LEN: f64 = 0.5;

/// A number in 4 significant digits (like C's `%.4g`): what a message needs, not 17 digits.
pub fn short(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        return format!("{:.3e}", x);
    }
    let s = format!("{:.4}", x);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Largest magnitude accepted in points, centre, Jacobian, synergy, stiffness and wrench:
/// the maps square and multiply these, which must stay finite (mm, N: far beyond any real grasp).
pub const MAX_MAGNITUDE: f64 = 1e100;

fn check_finite(field: &str, values: &[f64]) -> Result<(), FieldError> {
    if let Some(i) = values.iter().position(|v| v.is_finite() && v.abs() > MAX_MAGNITUDE) {
        return Err(FieldError::new(field, format!("entry {} is {} (magnitudes above {:e} are not supported)", i, short(values[i]), MAX_MAGNITUDE)));
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(FieldError::new(field, format!("entry {} is {} (not finite)", i, values[i]))),
    }
}

fn check_shape(field: &str, a: &Array2, rows: usize, cols: usize, what: &str) -> Result<(), FieldError> {
    if a.rows != rows || a.cols != cols {
        return Err(FieldError::new(field, format!("shape {}x{}, expected {}x{} ({})", a.rows, a.cols, rows, cols, what)));
    }
    if rows.checked_mul(cols) != Some(a.data.len()) {
        return Err(FieldError::new(field, "data length does not match its shape"));
    }
    check_finite(field, &a.data)
}

fn check_spd(field: &str, a: &Array2) -> Result<(), FieldError> {
    let n = a.rows;
    for i in 0..n {
        for j in 0..i {
            let (x, y) = (a.at(i, j), a.at(j, i));
            if (x - y).abs() > 1e-9 * (1.0 + x.abs().max(y.abs())) {
                return Err(FieldError::new(field, format!("not symmetric at ({}, {})", i, j)));
            }
        }
    }
    let mut l = a.data.clone();
    if !crate::linalg::cholesky_in_place(&mut l, n) {
        return Err(FieldError::new(field, "not positive definite"));
    }
    Ok(())
}

/// The friction and force bounds of a grasp: finite, mu > 0, 0 <= fmin < fmax.
pub fn check_bounds(mu: f64, fmin: f64, fmax: f64) -> Result<(), FieldError> {
    check_given_bounds(Some(mu), Some(fmin), Some(fmax))
}

/// The bounds that are given (an option or a config key; `None`: each grasp's own): the rules
/// of [`check_bounds`], fmax above the fmin given, else above 0.
pub fn check_given_bounds(mu: Option<f64>, fmin: Option<f64>, fmax: Option<f64>) -> Result<(), FieldError> {
    if let Some(mu) = mu.filter(|&mu| !(mu.is_finite() && mu > 0.0)) {
        return Err(FieldError::new("mu", format!("must be a finite number > 0, got {:?}", mu)));
    }
    if let Some(fmin) = fmin.filter(|&f| !(f.is_finite() && f >= 0.0)) {
        return Err(FieldError::new("fmin", format!("must be a finite number >= 0, got {:?}", fmin)));
    }
    if let Some(fmax) = fmax {
        if !fmax.is_finite() {
            return Err(FieldError::new("fmax", format!("must be a finite number, got {:?}", fmax)));
        }
        let lower = fmin.unwrap_or(0.0);
        if fmax <= lower {
            let lower = fmin.map_or("0".to_string(), |f| format!("fmin {:?}", f));
            return Err(FieldError::new("fmax", format!("must be > {}, got {:?}", lower, fmax)));
        }
    }
    Ok(())
}

impl Grasp {
    /// Validate and build a grasp. Returns the grasp and human-readable warnings.
    pub fn new(p: GraspParts) -> Result<(Grasp, Vec<String>), FieldError> {
        let mut warnings = Vec::new();
        let nc = p.points.rows;
        if nc == 0 {
            return Err(FieldError::new("points", "no contacts (a grasp needs at least one)"));
        }
        check_shape("points", &p.points, nc, 3, "nc rows of x, y, z")?;
        check_shape("normals", &p.normals, nc, 3, "one normal per contact")?;
        if p.center.len() != 3 {
            return Err(FieldError::new("center", format!("length {}, expected 3", p.center.len())));
        }
        check_finite("center", &p.center)?;
        let nq = p.jacobian.cols;
        if nq == 0 {
            return Err(FieldError::new("jacobian", "no joint columns"));
        }
        if nq > MAX_JOINTS {
            return Err(FieldError::new("jacobian", format!("{} joint columns; at most {} are supported", nq, MAX_JOINTS)));
        }
        check_shape("jacobian", &p.jacobian, nc.saturating_mul(3), nq, "3 rows per contact, one column per joint")?;
        if nc.saturating_mul(nq * nq) > MAX_MODEL_SIZE {
            return Err(FieldError::new(
                "jacobian",
                format!("{} contacts x {} joints is too large (nc·nq² = {} > {} is not supported)", nc, nq, nc * nq * nq, MAX_MODEL_SIZE),
            ));
        }
        let nz = p.synergy.cols;
        if nz == 0 {
            return Err(FieldError::new("synergy", "no synergy columns"));
        }
        if nz > MAX_JOINTS {
            return Err(FieldError::new("synergy", format!("{} synergy columns; at most {} are supported", nz, MAX_JOINTS)));
        }
        check_shape("synergy", &p.synergy, nq, nz, "one row per joint of the Jacobian")?;
        let kq = p.kq.unwrap_or_else(|| Array2::identity(nq));
        check_shape("kq", &kq, nq, nq, "joint stiffness, nq x nq")?;
        check_spd("kq", &kq)?;
        let kz = p.kz.unwrap_or_else(|| Array2::identity(nz));
        check_shape("kz", &kz, nz, nz, "synergy stiffness, nz x nz")?;
        check_spd("kz", &kz)?;
        let kc = p.kc.unwrap_or_else(|| vec![1.0; nc]);
        if kc.len() != nc {
            return Err(FieldError::new("kc", format!("length {}, expected {} (one per contact)", kc.len(), nc)));
        }
        check_finite("kc", &kc)?;
        if let Some(i) = kc.iter().position(|&k| k <= 0.0) {
            return Err(FieldError::new("kc", format!("entry {} is {} (must be > 0)", i, kc[i])));
        }
        let wv = p.wrench.unwrap_or_else(|| vec![0.0; 6]);
        if wv.len() != 6 {
            return Err(FieldError::new("wrench", format!("length {}, expected 6", wv.len())));
        }
        check_finite("wrench", &wv)?;
        let mut wrench = [0.0; 6];
        wrench.copy_from_slice(&wv);
        check_bounds(p.mu, p.fmin, p.fmax)?;
        let points: Vec<Vector3<f64>> = (0..nc).map(|i| Vector3::new(p.points.at(i, 0), p.points.at(i, 1), p.points.at(i, 2))).collect();
        let mut normals = Vec::with_capacity(nc);
        for i in 0..nc {
            let n = Vector3::new(p.normals.at(i, 0), p.normals.at(i, 1), p.normals.at(i, 2));
            // entries are at most MAX_MAGNITUDE, so the plain length cannot overflow; a scaled
            // one guards the underflow of tiny vectors (refused below anyway)
            let plain = n.norm();
            let len = if plain.is_finite() && plain > 1e-150 { plain } else { (n / n.amax().max(f64::MIN_POSITIVE)).norm() * n.amax() };
            if !(len >= NORMAL_MIN_LEN) {
                return Err(FieldError::new("normals", format!("normal {} has length {} (< {}); normals must be unit vectors", i, short(len), NORMAL_MIN_LEN)));
            }
            if (len - 1.0).abs() > NORMAL_WARN_TOL {
                warnings.push(format!("normal {} has length {} and was renormalised", i, short(len)));
            }
            normals.push(n / len);
        }
        let center = Vector3::new(p.center[0], p.center[1], p.center[2]);
        Ok((
            Grasp { nc, nq, nz, points, normals, center, jacobian: p.jacobian, synergy: p.synergy, kq, kz, kc, wrench, mu: p.mu, fmin: p.fmin, fmax: p.fmax },
            warnings,
        ))
    }
}

#[cfg(test)]
#[path = "grasp_tests.rs"]
pub(crate) mod tests;
