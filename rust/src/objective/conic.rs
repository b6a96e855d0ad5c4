//! Conic programs with Clarabel (the margin index, SPEC §4b, and the conic form of the SynGrasp
//! minimum): the row builder, the solver settings and the run, and how each solver status
//! counts.
//!
//! Status rule: only `Solved` is a solution. `AlmostSolved` (reduced accuracy) and every other
//! status is not: the margin objective counts the combination in `n_failed`, the conic form of
//! the SynGrasp index hands it to Newton (which minimises the same function; see
//! [`crate::objective::syngrasp::conic`]).

use crate::quasistatic::ForceMap;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::Vector3;

/// Clarabel's settings for these problems (a few tens of rows, at most nz + 1 variables). The
/// tolerances are Clarabel's defaults, named here so that every tolerance the results depend on
/// is visible and tested. Three of Clarabel's options differ from its defaults, all
/// for speed on problems this small and this well scaled (forces in newtons, E with
/// orthonormal columns): no equilibration (the Ruiz scaling iterations cost more than these
/// problems need, and an equilibrated solver could not be reused: its scaling would be the
/// first problem's), no iterative refinement of the KKT solves (a few tens of rows factor
/// accurately), no presolve (it only drops rows with infinite bounds, which these problems do
/// not have, and it forbids data updates). With them the margin values move by at most
/// 2.3e-8 relative on the 132 Vizzy grasps and no status changes (docs: README).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConicSettings {
    /// interior-point iterations before `MaxIterations`
    pub max_iter: u32,
    /// absolute and relative duality-gap tolerances
    pub tol_gap_abs: f64,
    pub tol_gap_rel: f64,
    /// primal and dual feasibility tolerance (relative)
    pub tol_feas: f64,
    /// infeasibility certificate tolerances (absolute, relative)
    pub tol_infeas_abs: f64,
    pub tol_infeas_rel: f64,
    /// κ/τ ratio below which the homogeneous embedding counts as converged
    pub tol_ktratio: f64,
}

impl Default for ConicSettings {
    fn default() -> Self {
        ConicSettings { max_iter: 200, tol_gap_abs: 1e-8, tol_gap_rel: 1e-8, tol_feas: 1e-8, tol_infeas_abs: 1e-8, tol_infeas_rel: 1e-8, tol_ktratio: 1e-6 }
    }
}

impl ConicSettings {
    /// Every tolerance finite and > 0, at least one iteration.
    pub fn validate(&self) -> Result<(), String> {
        let tols = [self.tol_gap_abs, self.tol_gap_rel, self.tol_feas, self.tol_infeas_abs, self.tol_infeas_rel, self.tol_ktratio];
        if self.max_iter == 0 || tols.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
            return Err("conic settings: max_iter >= 1 and every tolerance finite and > 0".into());
        }
        Ok(())
    }

    /// Clarabel's settings with these values (quiet).
    pub fn clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            max_iter: self.max_iter,
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            tol_feas: self.tol_feas,
            tol_infeas_abs: self.tol_infeas_abs,
            tol_infeas_rel: self.tol_infeas_rel,
            tol_ktratio: self.tol_ktratio,
            verbose: false,
            equilibrate_enable: false,
            iterative_refinement_enable: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..DefaultSettings::default()
        }
    }
}

/// Per-thread Clarabel solvers kept by problem shape, so that a combination of a shape met
/// before updates the data of a solver already set up (no allocation, no symbolic
/// factorisation) instead of building one. A shape is the caller's key plus the rows'
/// sparsity pattern as put (row and column of every coefficient, in order) and the cones
/// (checked, so a key that does not determine them only costs a rebuild). A hit writes the
/// coefficients straight into the solver's matrix through the pattern's permutation to
/// Clarabel's column order, and the cache lends its row, cone and cost buffers to the next
/// problem ([`SolverCache::rows`], [`SolverCache::cones`]): a solve of a shape met before
/// allocates nothing on this side. Clarabel's `solve` starts from its own initial point each
/// time and, with the settings above, depends only on the data: a reused solver's answer is a
/// new one's, bit for bit (tested), so results do not depend on which combinations a thread
/// met before.
#[derive(Default)]
pub struct SolverCache {
    entries: Vec<CachedSolver>,
    spare_rows: Rows,
    spare_cones: Vec<SupportedConeT<f64>>,
}

struct CachedSolver {
    key: u64,
    cones: Vec<SupportedConeT<f64>>,
    /// the pattern as put: row and column of coefficient k
    ri: Vec<usize>,
    ci: Vec<usize>,
    /// coefficient k's place in the matrix's values (column-major, rows ascending)
    perm: Vec<usize>,
    nzval: Vec<f64>,
    q: Vec<f64>,
    solver: DefaultSolver<f64>,
}

/// Shapes kept per thread at most (the oldest goes first).
const CACHE_SHAPES: usize = 64;

impl SolverCache {
    pub fn new() -> Self {
        SolverCache::default()
    }

    /// The number of solvers held.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Empty dense rows ([`Rows::dense`]) on the buffers of the last problem.
    pub fn rows(&mut self) -> Rows {
        let mut rows = std::mem::take(&mut self.spare_rows);
        rows.clear();
        rows.keep_zeros = true;
        rows
    }

    /// An empty cone list on the buffer of the last problem.
    pub fn cones(&mut self) -> Vec<SupportedConeT<f64>> {
        let mut cones = std::mem::take(&mut self.spare_cones);
        cones.clear();
        cones
    }
}

/// Where each coefficient of a pattern lands in a CSC matrix's values: sorted by (column, row).
/// None when two coefficients share a place (Clarabel would sum them).
fn csc_permutation(ri: &[usize], ci: &[usize]) -> Option<Vec<usize>> {
    let mut order: Vec<usize> = (0..ri.len()).collect();
    order.sort_unstable_by_key(|&k| (ci[k], ri[k]));
    if order.windows(2).any(|w| (ci[w[0]], ri[w[0]]) == (ci[w[1]], ri[w[1]])) {
        return None;
    }
    let mut perm = vec![0; ri.len()];
    for (place, &k) in order.iter().enumerate() {
        perm[k] = place;
    }
    Some(perm)
}

/// Whether a solver status is a solution (the status rule above).
pub fn is_solution(status: SolverStatus) -> bool {
    matches!(status, SolverStatus::Solved)
}

/// The outcome of one conic solve: the full status and, when it is a solution, x.
#[derive(Clone, Debug)]
pub struct ConicSolution {
    pub status: SolverStatus,
    pub x: Option<Vec<f64>>,
}

/// Rows of `b - A x ∈ K` under construction, as triplets. Zero coefficients are left out,
/// unless the rows are [`Rows::dense`] (a sparsity pattern that depends on the problem's shape
/// only, so that a [`SolverCache`] can reuse a solver).
#[derive(Default)]
pub struct Rows {
    ri: Vec<usize>,
    ci: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
    keep_zeros: bool,
}

impl Rows {
    pub fn new() -> Self {
        Rows::default()
    }
    /// Rows that keep every coefficient put, zeros included.
    pub fn dense() -> Self {
        Rows { keep_zeros: true, ..Rows::default() }
    }
    fn clear(&mut self) {
        self.ri.clear();
        self.ci.clear();
        self.v.clear();
        self.b.clear();
    }
    /// Start a row with constant `b`; returns its index.
    pub fn row(&mut self, b: f64) -> usize {
        self.b.push(b);
        self.b.len() - 1
    }
    pub fn put(&mut self, row: usize, col: usize, a: f64) {
        if a != 0.0 || self.keep_zeros {
            self.ri.push(row);
            self.ci.push(col);
            self.v.push(a);
        }
    }
    /// A row for the affine form `offset + coef·y + extra` (the slack is that form):
    /// A = −coef, b = offset.
    pub fn affine(&mut self, offset: f64, coef: impl Iterator<Item = f64>) -> usize {
        let r = self.row(offset);
        for (c, a) in coef.enumerate() {
            self.put(r, c, -a);
        }
        r
    }
}

/// Coefficients of `w·λ` in y for a state-1 contact whose rows start at `row`.
pub fn dir_coef<'a>(map: &'a ForceMap<'_>, row: usize, w: Vector3<f64>) -> impl Iterator<Item = f64> + 'a {
    (0..map.r).map(move |c| w.x * map.e(row, c) + w.y * map.e(row + 1, c) + w.z * map.e(row + 2, c))
}

pub fn dir_offset(map: &ForceMap<'_>, row: usize, w: Vector3<f64>) -> f64 {
    w.x * map.lam0[row] + w.y * map.lam0[row + 1] + w.z * map.lam0[row + 2]
}

/// Minimise `qᵀx` subject to `b − A x ∈ K` (the rows) with `n` variables.
pub fn solve(n: usize, q: &[f64], rows: Rows, cones: Vec<SupportedConeT<f64>>, settings: &ConicSettings) -> ConicSolution {
    solve_with(n, q, rows, cones, settings, None)
}

/// [`solve`], reusing a solver of `cache` set up for a problem of the same shape (`key`, the
/// pattern and the cones) when there is one, and keeping this one's otherwise; `rows` and
/// `cones` go back to the cache as its spare buffers.
pub fn solve_with(
    n: usize,
    q: &[f64],
    rows: Rows,
    cones: Vec<SupportedConeT<f64>>,
    settings: &ConicSettings,
    cache: Option<(&mut SolverCache, u64)>,
) -> ConicSolution {
    let unsolved = ConicSolution { status: SolverStatus::Unsolved, x: None };
    let m = rows.b.len();
    let Some((cache, key)) = cache else {
        let a = CscMatrix::new_from_triplets(m, n, rows.ri, rows.ci, rows.v);
        return new_solver(n, q, &a, &rows.b, &cones, settings).map_or(unsolved, |mut s| run(&mut s));
    };
    let hit = cache.entries.iter().position(|e| e.key == key && e.q.len() == n && e.ri == rows.ri && e.ci == rows.ci && e.cones == cones);
    let out = match hit {
        Some(i) => {
            let e = &mut cache.entries[i];
            for (&place, &v) in e.perm.iter().zip(&rows.v) {
                e.nzval[place] = v;
            }
            e.q.copy_from_slice(q);
            if e.solver.update_A(&e.nzval).is_ok() && e.solver.update_b(&rows.b).is_ok() && e.solver.update_q(&e.q).is_ok() {
                Some(run(&mut e.solver))
            } else {
                cache.entries.remove(i);
                None
            }
        }
        None => None,
    };
    let out = out.unwrap_or_else(|| {
        let a = CscMatrix::new_from_triplets(m, n, rows.ri.clone(), rows.ci.clone(), rows.v.clone());
        let Some(mut solver) = new_solver(n, q, &a, &rows.b, &cones, settings) else {
            return unsolved;
        };
        let out = run(&mut solver);
        if let Some(perm) = csc_permutation(&rows.ri, &rows.ci) {
            if cache.entries.len() == CACHE_SHAPES {
                cache.entries.remove(0);
            }
            let (ri, ci) = (rows.ri.clone(), rows.ci.clone());
            cache.entries.push(CachedSolver { key, cones: cones.clone(), ri, ci, perm, nzval: a.nzval, q: q.to_vec(), solver });
        }
        out
    });
    cache.spare_rows = rows;
    cache.spare_cones = cones;
    out
}

fn new_solver(n: usize, q: &[f64], a: &CscMatrix<f64>, b: &[f64], cones: &[SupportedConeT<f64>], settings: &ConicSettings) -> Option<DefaultSolver<f64>> {
    DefaultSolver::new(&CscMatrix::<f64>::zeros((n, n)), q, a, b, cones, settings.clarabel()).ok()
}

fn run(solver: &mut DefaultSolver<f64>) -> ConicSolution {
    solver.solve();
    let status = solver.solution.status;
    let x = is_solution(status).then(|| solver.solution.x.clone());
    ConicSolution { status, x }
}

/// An orthonormal tangent basis of the plane normal to `n`.
pub fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let a = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let t1 = n.cross(&a).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

#[cfg(test)]
#[path = "conic_tests.rs"]
mod tests;
