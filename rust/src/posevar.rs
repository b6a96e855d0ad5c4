//! Pose uncertainty (SPEC §9): how far an object may be displaced from a pose before the PGR of
//! the grasp executed on it drops by more than ψ, along x, y (and z for precision grasps) and
//! roll, pitch, yaw; `PGRPoseVar = PGR · PosVar · RotVar`, over a grid of poses, parallel over
//! cells.
//!
//! Every displaced pose is grasped anew ([`crate::execution`]) and scored by a PGR search.

use crate::control::Control;
use crate::error::FieldError;
use crate::execution::{self, Closing};
use crate::grasp::Grasp;
use crate::hand::Hand;
use crate::load::{load_grasp, Weight};
use crate::noise::{Noise, NoiseStats};
use crate::objects::{Object, Shape};
use crate::score::{score_grasp, ScoreError};
use crate::settings::Settings;
use crate::states::{Heuristic, Pattern};
use rayon::prelude::*;
use std::time::Instant;

/// How the tolerated variation along one axis is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// the paper's: ±k·step together, k = 1.., stop at the first k where either side drops
    /// below PGR_init − ψ; variation 2(k−1)·step (2·kmax·step if it never drops)
    Symmetric,
    /// the reference scripts': each side grows from the centre in `step`s up to `half` while
    /// PGR ≥ PGR_init − ψ; variation = the interval's length
    Window,
    /// the symmetric steps and bound, each side grown independently (k+ + k−)·step: the count
    /// the paper's published figures follow (6.7 mm = √(6² + 3²) at (83, −5))
    PerSide,
}

impl Method {
    pub const ALL: [Method; 3] = [Method::Symmetric, Method::Window, Method::PerSide];

    pub fn parse(s: &str) -> Option<Method> {
        Self::ALL.into_iter().find(|m| m.name() == s)
    }
    pub fn name(&self) -> &'static str {
        match self {
            Method::Symmetric => "symmetric",
            Method::Window => "window",
            Method::PerSide => "per_side",
        }
    }
}

/// Parameters of the variation study (defaults: SPEC §9).
#[derive(Clone, Debug, PartialEq)]
pub struct Variation {
    pub method: Method,
    /// symmetric steps: mm and rad
    pub pos_step: f64,
    pub rot_step: f64,
    pub kmax: usize,
    /// window half-widths and steps: mm and rad
    pub window_pos_half: f64,
    pub window_pos_step: f64,
    pub window_rot_half: f64,
    pub window_rot_step: f64,
    pub psi: f64,
    /// precision grasp: vary z too (power grasps, against the palm, do not)
    pub precision: bool,
    /// raise a rolled or pitched cube so that its lowest edge stays at the original height
    pub palm_lift: bool,
}

impl Default for Variation {
    fn default() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        Variation {
            method: Method::Symmetric,
            pos_step: 3.0,
            rot_step: 1.6 * deg,
            kmax: 10,
            window_pos_half: 5.0,
            window_pos_step: 1.0,
            window_rot_half: 5.0 * deg,
            window_rot_step: deg,
            psi: 3.0,
            precision: false,
            palm_lift: true,
        }
    }
}

impl Variation {
    /// Steps and half-widths finite and > 0, kmax >= 1, psi finite.
    pub fn validate(&self) -> Result<(), FieldError> {
        let steps = [
            ("pos_step", self.pos_step),
            ("rot_step", self.rot_step),
            ("window_pos_half", self.window_pos_half),
            ("window_pos_step", self.window_pos_step),
            ("window_rot_half", self.window_rot_half),
            ("window_rot_step", self.window_rot_step),
        ];
        if let Some((k, v)) = steps.iter().find(|(_, v)| !(*v > 0.0 && v.is_finite())) {
            return Err(FieldError::new(k, format!("{} (steps and half-widths must be finite and > 0)", v)));
        }
        if self.kmax == 0 {
            return Err(FieldError::new("kmax", "must be at least 1"));
        }
        if !self.psi.is_finite() {
            return Err(FieldError::new("psi", format!("{} is not finite", self.psi)));
        }
        Ok(())
    }
}

/// Everything a PGR-of-a-pose needs.
#[derive(Clone, Debug)]
pub struct Study {
    pub hand: Hand,
    pub shape: Shape,
    /// orientation (roll, pitch, yaw) of every cell's base pose, rad
    pub rpy: [f64; 3],
    pub closing: Closing,
    pub settings: Settings,
    pub heuristic: Heuristic,
    /// the patterns of a learned heuristic ([`Heuristic::Learned`]), else empty
    pub patterns: Vec<Pattern>,
    pub mu: f64,
    pub fmin: f64,
    pub fmax: f64,
    pub variation: Variation,
    /// the combination limit of every pose's search
    pub max_combinations: u64,
    /// the object's weight (zero mass: no load)
    pub weight: Weight,
    /// Monte Carlo pose noise of every cell (None: none)
    pub noise: Option<Noise>,
}

impl Study {
    /// The scoring settings and the bounds of the grasps (the same rules as a grasp's).
    pub fn validate(&self) -> Result<(), FieldError> {
        self.settings.validate()?;
        crate::grasp::check_bounds(self.mu, self.fmin, self.fmax)?;
        self.weight.validate()?;
        if let Some(n) = &self.noise {
            n.validate()?;
        }
        Ok(())
    }
}

/// Why a grid did not finish.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GridError {
    /// A pose's set is over the combination limit (the cell and the pose's count).
    Limit {
        cell: usize,
        heuristic: Heuristic,
        count: u64,
        limit: u64,
    },
    Cancelled,
}

/// PGR of one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseScore {
    pub pgr: f64,
    pub best_states: String,
    pub n_contacts: usize,
    /// "ok", or why the pose has no grasp (scored 0): [`crate::execution::Status::describe`]
    pub status: String,
}

/// One grid cell.
#[derive(Clone, Debug)]
pub struct Cell {
    pub center: [f64; 3],
    pub score: PoseScore,
    /// x, y, z (z = 0 for power grasps), mm
    pub pos_var: [f64; 3],
    pub pos_var_norm: f64,
    /// roll, pitch, yaw, rad
    pub rot_var: [f64; 3],
    pub rot_var_norm: f64,
    pub pgr_pose_var: f64,
    /// the statistics of the noisy poses, when the study has noise
    pub noise: Option<NoiseStats>,
    pub seconds: f64,
}

/// The palm-clearance lift of a cube rolled (`axis` 0) or pitched (1) by `a` (SPEC §9).
pub fn palm_lift(shape: &Shape, axis: usize, a: f64) -> f64 {
    match shape {
        Shape::Cube { dims } => {
            // roll turns the y half-edge up, pitch the x half-edge
            let h = if axis == 0 { dims[1] / 2.0 } else { dims[0] / 2.0 };
            let hz = dims[2] / 2.0;
            -((h * a.sin() - hz * a.cos()).min(-h * a.sin() - hz * a.cos()) + hz)
        }
        _ => 0.0,
    }
}

impl Study {
    /// Grasp the object at `center`, rotated by the base orientation plus `drpy`, and score it.
    pub fn score(&self, center: [f64; 3], drpy: [f64; 3], control: &Control) -> Result<PoseScore, ScoreError> {
        let rpy = [self.rpy[0] + drpy[0], self.rpy[1] + drpy[1], self.rpy[2] + drpy[2]];
        let object = Object::new(self.shape.clone(), center, rpy);
        let e = execution::execute(&self.hand, &object, &self.closing, control).ok_or(ScoreError::Cancelled)?;
        let nc = e.points.len();
        let zero = |why: String| PoseScore { pgr: 0.0, best_states: String::new(), n_contacts: nc, status: why };
        let mut parts = match execution::grasp_parts(&self.hand, &object, &e, self.mu, self.fmin, self.fmax) {
            Ok(p) => p,
            Err(err) => return Ok(zero(err.message)),
        };
        load_grasp(&mut parts, &self.weight, &object);
        let g = match Grasp::new(parts) {
            Ok((g, _)) => g,
            Err(err) => return Ok(zero(format!("not a grasp: {}", err))),
        };
        let o = score_grasp(&g, self.heuristic, &self.patterns, &self.settings, self.max_combinations, control)?;
        Ok(PoseScore { pgr: o.pgr, best_states: o.best_string(), n_contacts: g.nc, status: "ok".into() })
    }

    /// The pose displaced along axis `ax` (0..3 x, y, z; 3..6 roll, pitch, yaw) by `d`.
    fn displaced(&self, c: [f64; 3], ax: usize, d: f64, control: &Control) -> Result<f64, ScoreError> {
        let mut c = c;
        let mut r = [0.0; 3];
        if ax < 3 {
            c[ax] += d;
        } else {
            r[ax - 3] = d;
            if self.variation.palm_lift && ax < 5 {
                c[2] += palm_lift(&self.shape, ax - 3, d);
            }
        }
        Ok(self.score(c, r, control)?.pgr)
    }

    /// Tolerated variation along axis `ax` around `c`, whose PGR is `pgr0`.
    pub fn axis_variation(&self, c: [f64; 3], ax: usize, pgr0: f64, control: &Control) -> Result<f64, ScoreError> {
        let v = &self.variation;
        let floor = pgr0 - v.psi;
        match v.method {
            Method::Symmetric => {
                if pgr0 <= v.psi {
                    return Ok(0.0);
                }
                let step = if ax < 3 { v.pos_step } else { v.rot_step };
                for k in 1..=v.kmax {
                    let d = k as f64 * step;
                    if self.displaced(c, ax, d, control)? < floor || self.displaced(c, ax, -d, control)? < floor {
                        return Ok(2.0 * (k - 1) as f64 * step);
                    }
                }
                Ok(2.0 * v.kmax as f64 * step)
            }
            Method::Window | Method::PerSide => {
                if pgr0 < v.psi {
                    return Ok(0.0);
                }
                let (n, step) = match (v.method, ax < 3) {
                    (Method::Window, true) => ((v.window_pos_half / v.window_pos_step + 1e-9).floor() as usize, v.window_pos_step),
                    (Method::Window, false) => ((v.window_rot_half / v.window_rot_step + 1e-9).floor() as usize, v.window_rot_step),
                    (_, true) => (v.kmax, v.pos_step),
                    (_, false) => (v.kmax, v.rot_step),
                };
                let mut len = 0.0;
                for side in [1.0, -1.0] {
                    for k in 1..=n {
                        if self.displaced(c, ax, side * k as f64 * step, control)? >= floor {
                            len += step;
                        } else {
                            break;
                        }
                    }
                }
                Ok(len)
            }
        }
    }

    /// Score one cell: PGR, the variations and PGRPoseVar.
    /// The noise statistics of pose `k` (the `k`-th cell of a grid) at `c`, nominal PGR `pgr0`.
    pub fn noise_stats(&self, noise: &Noise, k: u64, c: [f64; 3], pgr0: f64, control: &Control) -> Result<NoiseStats, ScoreError> {
        let mut pgrs = Vec::with_capacity(noise.samples);
        for d in noise.draws(k) {
            let center = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
            pgrs.push(self.score(center, [d[3], d[4], d[5]], control)?.pgr);
        }
        Ok(NoiseStats::of(&pgrs, pgr0, noise.psi))
    }

    pub fn cell(&self, k: usize, c: [f64; 3], control: &Control) -> Result<Cell, ScoreError> {
        let t = Instant::now();
        let score = self.score(c, [0.0; 3], control)?;
        let mut pos_var = [0.0; 3];
        let mut rot_var = [0.0; 3];
        let axes = if self.variation.precision { 3 } else { 2 };
        for (ax, pv) in pos_var.iter_mut().enumerate().take(axes) {
            *pv = self.axis_variation(c, ax, score.pgr, control)?;
        }
        for (k, rv) in rot_var.iter_mut().enumerate() {
            *rv = self.axis_variation(c, 3 + k, score.pgr, control)?;
        }
        let noise = match &self.noise {
            Some(n) => Some(self.noise_stats(n, k as u64, c, score.pgr, control)?),
            None => None,
        };
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let (pn, rn) = (norm(&pos_var), norm(&rot_var));
        Ok(Cell {
            center: c,
            pgr_pose_var: score.pgr * pn * rn,
            score,
            pos_var,
            pos_var_norm: pn,
            rot_var,
            rot_var_norm: rn,
            noise,
            seconds: t.elapsed().as_secs_f64(),
        })
    }

    /// Score every cell (in the current rayon pool); `control.done` counts the cells scored. The
    /// first cell over the combination limit (in cell order) or a cancellation stops the grid.
    pub fn grid(&self, centers: &[[f64; 3]], control: &Control) -> Result<Vec<Cell>, GridError> {
        self.grid_from(centers, 0, control)
    }

    /// [`Study::grid`] of the cells `first..` of a larger grid (`centers` are theirs): cell k
    /// of `centers` is cell `first + k` of the grid (its noise draws, its index in a limit
    /// error), so a grid cut into parts gives the cells of the whole.
    pub fn grid_from(&self, centers: &[[f64; 3]], first: usize, control: &Control) -> Result<Vec<Cell>, GridError> {
        control.add_total(centers.len() as u64);
        let cells: Vec<Result<Cell, ScoreError>> = centers
            .par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(k, &c)| {
                let cell = self.cell(first + k, c, control);
                if let Err(ScoreError::Limit { .. }) = cell {
                    control.stop();
                }
                if !matches!(cell, Err(ScoreError::Cancelled)) {
                    control.add_done(1); // a cell scored (a cancelled one is not done)
                }
                cell
            })
            .collect();
        let mut out = Vec::with_capacity(cells.len());
        let mut cancelled = false;
        for (k, cell) in cells.into_iter().enumerate() {
            match cell {
                Ok(c) => out.push(c),
                Err(ScoreError::Limit { heuristic, count, limit }) => return Err(GridError::Limit { cell: first + k, heuristic, count, limit }),
                Err(ScoreError::Cancelled) => cancelled = true,
            }
        }
        if cancelled || control.cancelled() {
            return Err(GridError::Cancelled);
        }
        Ok(out)
    }
}

/// One pose of `pgr grasp` under Monte Carlo noise: the object's shape, centre and orientation.
#[derive(Clone, Debug)]
pub struct NoisyPose {
    pub shape: Shape,
    pub center: [f64; 3],
    pub rpy: [f64; 3],
}

impl Study {
    /// Each pose grasped and scored, with the statistics of its noisy poses (the draws of pose
    /// k keyed by k, as a grid's cell k), parallel over poses. The study's own shape and
    /// orientation are replaced by each pose's; `control.done` counts the grasps scored (a pose
    /// and its noisy samples).
    pub fn noisy_poses(&self, noise: &Noise, poses: &[NoisyPose], control: &Control) -> Result<Vec<(PoseScore, NoiseStats)>, GridError> {
        control.add_total(poses.len() as u64 * (1 + noise.samples as u64));
        let out: Vec<Result<(PoseScore, NoiseStats), ScoreError>> = poses
            .par_iter()
            .with_max_len(1)
            .enumerate()
            .map(|(k, p)| {
                let study = Study { shape: p.shape.clone(), rpy: p.rpy, ..self.clone() };
                let r = study.score(p.center, [0.0; 3], control).and_then(|s| {
                    let stats = study.noise_stats(noise, k as u64, p.center, s.pgr, control)?;
                    Ok((s, stats))
                });
                if let Err(ScoreError::Limit { .. }) = r {
                    control.stop();
                }
                control.add_done(1 + noise.samples as u64);
                r
            })
            .collect();
        let mut cells = Vec::with_capacity(out.len());
        for (k, r) in out.into_iter().enumerate() {
            match r {
                Ok(c) => cells.push(c),
                Err(ScoreError::Limit { heuristic, count, limit }) => return Err(GridError::Limit { cell: k, heuristic, count, limit }),
                Err(ScoreError::Cancelled) => return Err(GridError::Cancelled),
            }
        }
        if control.cancelled() {
            return Err(GridError::Cancelled);
        }
        Ok(cells)
    }
}
