//! From a combination of contact states to its controllable contact forces (SPEC §3).
//!
//! [`Model`] is built once per grasp (and per state-2 frame): it holds, for every contact and
//! kept state, the contact's additive share of the combination matrices
//! `A = Gc Kc Gcᵀ` (6x6), `B = Gc Kc Jc` (6 x nq) and `C = Jcᵀ Kc Jc` (nq x nq). A
//! [`Workspace`] (one per thread) keeps prefix sums of these shares over the contacts in index
//! order, recomputed only from the first contact whose state changed since the previous
//! combination. Sums are always formed in the same order, so every combination's numbers are
//! bit-identical whatever path the enumeration took (thread count, chunking). Nothing is
//! allocated per combination.

use crate::grasp::Grasp;
use crate::linalg::{self, Chol6};
use nalgebra::{Matrix3, Matrix6, Matrix6x3, Vector3, Vector6};

/// `Gc` counts as rank-deficient when the smallest eigenvalue of the unit-diagonal scaling of
/// `A = Gc Kc Gcᵀ` is below this (σ_min/σ_max of the row-scaled `Gc` below 1e-6). On the
/// reference data singular combinations give ≤ 1e-15 and the worst-conditioned admissible
/// ones ~1e-7.
pub const RANK_TOL: f64 = 1e-12;
/// Internal-force directions are kept above this fraction of `||Kc Jc X S Y||_F` (SPEC §3.5).
pub const FORCE_RANK_TOL: f64 = 1e-9;

/// How a state-2 contact keeps its one force component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateTwoFrame {
    /// The contact normal (correct mechanics, default).
    Normal,
    /// World z, as SynGrasp does (`--compat syngrasp`, SPEC §3 step 2 quirk).
    SyngraspZ,
}

/// The per-grasp precomputation.
pub struct Model<'g> {
    pub grasp: &'g Grasp,
    pub frame: StateTwoFrame,
    /// Contact i's shares for state 1 (index 2i) and state 2 (index 2i+1).
    a_share: Vec<Matrix6<f64>>,
    b_share: Vec<f64>,
    c_share: Vec<f64>,
    /// G_i = [I; skew(p_i - o)]
    g: Vec<Matrix6x3<f64>>,
    /// state-2 kept direction v_i, `G_i v_i` and `v_iᵀ J_i`
    g2: Vec<Vector6<f64>>,
    j2: Vec<f64>,
    /// (Kq S)ᵀ and Sᵀ (nz x nq: one contiguous row per synergy)
    kqs_t: Vec<f64>,
    s_t: Vec<f64>,
    /// the diagonal of Kq when Kq is diagonal
    kq_diag: Option<Vec<f64>>,
}

fn skew(d: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -d.z, d.y, d.z, 0.0, -d.x, -d.y, d.x, 0.0)
}

impl<'g> Model<'g> {
    pub fn new(grasp: &'g Grasp, frame: StateTwoFrame) -> Self {
        let (nc, nq, nz) = (grasp.nc, grasp.nq, grasp.nz);
        let jac = &grasp.jacobian.data;
        let mut m = Model {
            grasp,
            frame,
            a_share: Vec::with_capacity(2 * nc),
            b_share: vec![0.0; 2 * nc * 6 * nq],
            c_share: vec![0.0; 2 * nc * nq * nq],
            g: Vec::with_capacity(nc),
            g2: Vec::with_capacity(nc),
            j2: vec![0.0; nc * nq],
            kqs_t: vec![0.0; nz * nq],
            s_t: vec![0.0; nz * nq],
            kq_diag: None,
        };
        for i in 0..nc {
            let k = grasp.kc[i];
            let mut gi = Matrix6x3::zeros();
            gi.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
            gi.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&(grasp.points[i] - grasp.center)));
            let v = match frame {
                StateTwoFrame::Normal => grasp.normals[i],
                StateTwoFrame::SyngraspZ => Vector3::new(0.0, 0.0, 1.0),
            };
            let g2 = gi * v;
            let ji = |r: usize, q: usize| jac[(3 * i + r) * nq + q];
            for q in 0..nq {
                m.j2[i * nq + q] = (0..3).map(|r| v[r] * ji(r, q)).sum();
            }
            m.a_share.push(gi * gi.transpose() * k);
            m.a_share.push(g2 * g2.transpose() * k);
            let b1 = &mut m.b_share[(2 * i) * 6 * nq..(2 * i + 1) * 6 * nq];
            for r in 0..6 {
                for q in 0..nq {
                    b1[r * nq + q] = k * (0..3).map(|c| gi[(r, c)] * ji(c, q)).sum::<f64>();
                }
            }
            let b2 = &mut m.b_share[(2 * i + 1) * 6 * nq..(2 * i + 2) * 6 * nq];
            for r in 0..6 {
                for q in 0..nq {
                    b2[r * nq + q] = k * g2[r] * m.j2[i * nq + q];
                }
            }
            let c1 = &mut m.c_share[(2 * i) * nq * nq..(2 * i + 1) * nq * nq];
            for p in 0..nq {
                for q in 0..nq {
                    c1[p * nq + q] = k * (0..3).map(|c| ji(c, p) * ji(c, q)).sum::<f64>();
                }
            }
            let c2 = &mut m.c_share[(2 * i + 1) * nq * nq..(2 * i + 2) * nq * nq];
            for p in 0..nq {
                for q in 0..nq {
                    c2[p * nq + q] = k * m.j2[i * nq + p] * m.j2[i * nq + q];
                }
            }
            m.g.push(gi);
            m.g2.push(g2);
        }
        let (kq, s) = (&grasp.kq.data, &grasp.synergy.data);
        for p in 0..nq {
            for z in 0..nz {
                m.kqs_t[z * nq + p] = (0..nq).map(|q| kq[p * nq + q] * s[q * nz + z]).sum();
                m.s_t[z * nq + p] = s[p * nz + z];
            }
        }
        let diagonal = (0..nq).all(|p| (0..nq).all(|q| p == q || kq[p * nq + q] == 0.0));
        if diagonal {
            m.kq_diag = Some((0..nq).map(|p| kq[p * nq + p]).collect());
        }
        m
    }
}

/// One kept contact of the current combination and where its force rows start.
#[derive(Clone, Copy, Debug)]
pub struct Kept {
    pub contact: usize,
    /// 1 (three world force components) or 2 (one scalar along the kept direction)
    pub state: u8,
    pub row: usize,
}

/// What [`Workspace::forces`] found for a combination.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Forces {
    /// No contact kept, fewer than 6 force components, or `Gc` not of rank 6: quality 0.
    Inadmissible,
    /// A factorisation that should succeed did not (counted as a numerical failure).
    Failed,
    /// `lambda0()` and `basis()` describe the reachable forces `λ0 + E y`.
    Ready,
}

/// Per-thread scratch space for one grasp model.
pub struct Workspace {
    nc: usize,
    nq: usize,
    nz: usize,
    a_states: Vec<u8>,
    a_valid: usize,
    a_pref: Vec<Matrix6<f64>>,
    bc_states: Vec<u8>,
    bc_valid: usize,
    b_pref: Vec<f64>,
    c_pref: Vec<f64>,
    l6: Chol6,
    y6: Vec<f64>,
    uq: Vec<f64>,
    mq: Vec<f64>,
    w: Vec<f64>,
    uw: Vec<f64>,
    zk: Vec<f64>,
    y: Vec<f64>,
    piv: Vec<usize>,
    v: Vec<f64>,
    t6: Vec<f64>,
    p: Vec<f64>,
    e: Vec<f64>,
    lam0: Vec<f64>,
    col_used: Vec<bool>,
    kept: Vec<Kept>,
    m: usize,
    r: usize,
}

/// The reachable forces of a combination: kept contacts, `λ0` (m) and `E` (m x r, row stride
/// `stride`), rows as described on [`Kept`].
pub struct ForceMap<'a> {
    pub kept: &'a [Kept],
    pub lam0: &'a [f64],
    pub e: &'a [f64],
    pub stride: usize,
    pub r: usize,
    pub m: usize,
}

impl ForceMap<'_> {
    /// Entry (row, col) of E.
    #[inline]
    pub fn e(&self, row: usize, col: usize) -> f64 {
        self.e[row * self.stride + col]
    }
}

impl Workspace {
    pub fn new(model: &Model<'_>) -> Self {
        let g = model.grasp;
        let (nc, nq, nz) = (g.nc, g.nq, g.nz);
        let mmax = 3 * nc;
        Workspace {
            nc,
            nq,
            nz,
            a_states: vec![0; nc],
            a_valid: 0,
            a_pref: vec![Matrix6::zeros(); nc + 1],
            bc_states: vec![0; nc],
            bc_valid: 0,
            b_pref: vec![0.0; (nc + 1) * 6 * nq],
            c_pref: vec![0.0; (nc + 1) * nq * nq],
            l6: Chol6::default(),
            y6: vec![0.0; 6 * nq],
            uq: vec![0.0; nq * nq],
            mq: vec![0.0; nq * nq],
            w: vec![0.0; nq * nz],
            uw: vec![0.0; nq * nz],
            zk: vec![0.0; nz * nz],
            y: vec![0.0; nz * nz],
            piv: vec![0; nz],
            v: vec![0.0; nq * nz],
            t6: vec![0.0; 6 * nz],
            p: vec![0.0; mmax * nz],
            e: vec![0.0; mmax * nz],
            lam0: vec![0.0; mmax],
            col_used: vec![false; nz],
            kept: Vec::with_capacity(nc),
            m: 0,
            r: 0,
        }
    }

    /// The reachable forces of the last combination for which [`Workspace::forces`] returned
    /// [`Forces::Ready`].
    pub fn force_map(&self) -> ForceMap<'_> {
        ForceMap { kept: &self.kept, lam0: &self.lam0[..self.m], e: &self.e, stride: self.nz, r: self.r, m: self.m }
    }

    fn update_a(&mut self, model: &Model<'_>, states: &[u8]) {
        let mut k = 0;
        while k < self.a_valid && self.a_states[k] == states[k] {
            k += 1;
        }
        for i in k..self.nc {
            let s = states[i];
            self.a_pref[i + 1] = match s {
                1 | 2 => self.a_pref[i] + model.a_share[2 * i + (s as usize - 1)],
                _ => self.a_pref[i],
            };
            self.a_states[i] = s;
        }
        self.a_valid = self.nc;
    }

    fn update_bc(&mut self, model: &Model<'_>, states: &[u8]) {
        let (nq, nc) = (self.nq, self.nc);
        let mut k = 0;
        while k < self.bc_valid && self.bc_states[k] == states[k] {
            k += 1;
        }
        let (bs, cs) = (6 * nq, nq * nq);
        for i in k..nc {
            let s = states[i];
            let (bp, bn) = self.b_pref.split_at_mut((i + 1) * bs);
            let (bprev, bnext) = (&bp[i * bs..], &mut bn[..bs]);
            let (cp, cn) = self.c_pref.split_at_mut((i + 1) * cs);
            let (cprev, cnext) = (&cp[i * cs..], &mut cn[..cs]);
            match s {
                1 | 2 => {
                    let idx = 2 * i + (s as usize - 1);
                    let bsh = &model.b_share[idx * bs..(idx + 1) * bs];
                    for t in 0..bs {
                        bnext[t] = bprev[t] + bsh[t];
                    }
                    let csh = &model.c_share[idx * cs..(idx + 1) * cs];
                    for t in 0..cs {
                        cnext[t] = cprev[t] + csh[t];
                    }
                }
                _ => {
                    bnext.copy_from_slice(bprev);
                    cnext.copy_from_slice(cprev);
                }
            }
            self.bc_states[i] = s;
        }
        self.bc_valid = nc;
    }

    /// Structural check (SPEC §3 step 4) and quasistatic maps (step 5) of a combination.
    pub fn forces(&mut self, model: &Model<'_>, states: &[u8]) -> Forces {
        if !self.structural(model, states) {
            return Forces::Inadmissible;
        }
        self.maps(model, states)
    }

    /// The structural check alone (SPEC §3 step 4): true when the combination is admissible.
    /// Leaves the factor of A for [`Workspace::maps`].
    pub fn structural(&mut self, model: &Model<'_>, states: &[u8]) -> bool {
        let nc = self.nc;
        debug_assert_eq!(states.len(), nc);
        // kept components
        self.kept.clear();
        let mut m = 0;
        for (i, &s) in states.iter().enumerate() {
            if s == 1 || s == 2 {
                self.kept.push(Kept { contact: i, state: s, row: m });
                m += if s == 1 { 3 } else { 1 };
            }
        }
        self.m = m;
        if m < 6 {
            return false;
        }
        self.update_a(model, states);
        let a = self.a_pref[nc];
        match cholesky6(&a) {
            Some(c) => {
                self.l6 = c;
                true
            }
            None => false,
        }
    }

    /// The quasistatic maps (SPEC §3 step 5) of the combination that [`Workspace::structural`]
    /// just admitted.
    pub fn maps(&mut self, model: &Model<'_>, states: &[u8]) -> Forces {
        let (nc, nq, nz, m) = (self.nc, self.nq, self.nz, self.m);
        self.update_bc(model, states);
        let grasp = model.grasp;
        let b = &self.b_pref[nc * 6 * nq..(nc + 1) * 6 * nq];
        let c = &self.c_pref[nc * nq * nq..(nc + 1) * nq * nq];
        // Y6 = L⁻¹ B, so that Bᵀ A⁻¹ B = Y6ᵀ Y6
        let y6 = &mut self.y6;
        y6.copy_from_slice(b);
        self.l6.forward_rows(y6, nq);
        // Uq = C − Y6ᵀ Y6 (upper triangle, then mirrored); M = Uq + Kq
        self.uq.copy_from_slice(c);
        for r in 0..6 {
            let yr = &y6[r * nq..(r + 1) * nq];
            for p in 0..nq {
                let yp = yr[p];
                if yp != 0.0 {
                    let row = &mut self.uq[p * nq + p..(p + 1) * nq];
                    for (u, &yq) in row.iter_mut().zip(&yr[p..]) {
                        *u -= yp * yq;
                    }
                }
            }
        }
        for p in 0..nq {
            for q in 0..p {
                self.uq[p * nq + q] = self.uq[q * nq + p];
            }
        }
        for ((m_, u), k) in self.mq.iter_mut().zip(&self.uq).zip(&grasp.kq.data) {
            *m_ = u + k;
        }
        if !linalg::cholesky_in_place(&mut self.mq, nq) {
            return Forces::Failed;
        }
        // W = (Uq + Kq)⁻¹ Kq S = X S. The nq x nz matrices W, Uq W and V are stored
        // transposed (one contiguous row of nq per synergy).
        self.w.copy_from_slice(&model.kqs_t);
        for z in 0..nz {
            linalg::cholesky_solve_vec(&self.mq, nq, &mut self.w[z * nq..(z + 1) * nq]);
        }
        // Uq W = (M − Kq) M⁻¹ Kq S = Kq S − Kq W
        match &model.kq_diag {
            Some(d) => {
                for ((u, &ks), (&w, &dp)) in self.uw.iter_mut().zip(&model.kqs_t).zip(self.w.iter().zip(d.iter().cycle())) {
                    *u = ks - dp * w;
                }
            }
            None => {
                let kq = &grasp.kq.data;
                for z in 0..nz {
                    let wz = &self.w[z * nq..(z + 1) * nq];
                    for p in 0..nq {
                        self.uw[z * nq + p] = model.kqs_t[z * nq + p] - linalg::dot(&kq[p * nq..(p + 1) * nq], wz);
                    }
                }
            }
        }
        // Z + Kz = Sᵀ Uq X S + Kz ; Y = (Z + Kz)⁻¹ Kz
        let kz = &grasp.kz.data;
        for a in 0..nz {
            let sa = &model.s_t[a * nq..(a + 1) * nq];
            for bb in 0..nz {
                self.zk[a * nz + bb] = kz[a * nz + bb] + linalg::dot(sa, &self.uw[bb * nq..(bb + 1) * nq]);
            }
        }
        self.y.copy_from_slice(kz);
        if !linalg::lu_in_place(&mut self.zk, nz, &mut self.piv) {
            return Forces::Failed;
        }
        linalg::lu_solve(&self.zk, nz, &self.piv, &mut self.y, nz);
        // V = X S Y: row z of Vᵀ = Σ_t Y[t][z] · row t of Wᵀ
        self.v.iter_mut().for_each(|x| *x = 0.0);
        for z in 0..nz {
            let vz = &mut self.v[z * nq..(z + 1) * nq];
            for t in 0..nz {
                let ytz = self.y[t * nz + z];
                for (x, &w) in vz.iter_mut().zip(&self.w[t * nq..(t + 1) * nq]) {
                    *x += ytz * w;
                }
            }
        }
        // T = Gc F0 = Gc Kc Jc V = B V ; T' = A⁻¹ T
        for r in 0..6 {
            for z in 0..nz {
                self.t6[r * nz + z] = linalg::dot(&b[r * nq..(r + 1) * nq], &self.v[z * nq..(z + 1) * nq]);
            }
        }
        self.l6.solve_rows(&mut self.t6, nz);
        // per kept row: F0 = k (row of Jc) V ; P = F0 − k (column of Gc)ᵀ T'
        let jac = &grasp.jacobian.data;
        let mut f0_norm2 = 0.0;
        for kc in &self.kept {
            let i = kc.contact;
            let k = grasp.kc[i];
            let rows = if kc.state == 1 { 3 } else { 1 };
            for rr in 0..rows {
                let (jrow, g): (&[f64], [f64; 6]) = if kc.state == 1 {
                    let gi = &model.g[i];
                    (&jac[(3 * i + rr) * nq..(3 * i + rr + 1) * nq], std::array::from_fn(|r6| gi[(r6, rr)]))
                } else {
                    (&model.j2[i * nq..(i + 1) * nq], std::array::from_fn(|r6| model.g2[i][r6]))
                };
                let prow = &mut self.p[(kc.row + rr) * nz..(kc.row + rr + 1) * nz];
                for (z, pz) in prow.iter_mut().enumerate() {
                    let f0 = k * linalg::dot(jrow, &self.v[z * nq..(z + 1) * nq]);
                    f0_norm2 += f0 * f0;
                    let gt: f64 = (0..6).map(|r6| g[r6] * self.t6[r6 * nz + z]).sum();
                    *pz = f0 - k * gt;
                }
            }
        }
        // λ0 = −Kc Gcᵀ A⁻¹ w
        let wr = &grasp.wrench;
        if wr.iter().any(|&x| x != 0.0) {
            let mut aw = *wr;
            self.l6.solve(&mut aw);
            for kc in &self.kept {
                let i = kc.contact;
                let k = grasp.kc[i];
                let rows = if kc.state == 1 { 3 } else { 1 };
                for rr in 0..rows {
                    let acc: f64 = (0..6)
                        .map(|r6| (if kc.state == 1 { model.g[i][(r6, rr)] } else { model.g2[i][r6] }) * aw[r6])
                        .sum();
                    self.lam0[kc.row + rr] = -k * acc;
                }
            }
        } else {
            self.lam0[..m].iter_mut().for_each(|x| *x = 0.0);
        }
        self.r = orthonormal_range(&mut self.p, &mut self.e, m, nz, FORCE_RANK_TOL * f0_norm2.sqrt(), &mut self.col_used);
        Forces::Ready
    }
}

/// Cholesky factor of the 6x6 `A`; None when `Gc` is not of rank 6.
///
/// The test is scale-free: with D = diag(A), the unit-diagonal `S = D^-½ A D^-½` must have
/// its smallest eigenvalue above [`RANK_TOL`] (estimated by three steps of inverse iteration
/// on the Cholesky factor of S, which can only overestimate λ_min, by a factor the steps
/// make negligible next to the ~1e-16 of a singular S). `L_A = D^½ L_S`.
fn cholesky6(a: &Matrix6<f64>) -> Option<Chol6> {
    let mut d = [0.0; 6];
    for i in 0..6 {
        let aii = a[(i, i)];
        if !(aii > 0.0) || !aii.is_finite() {
            return None;
        }
        d[i] = aii.sqrt();
    }
    let s: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)] / (d[i] * d[j])));
    let mut c = Chol6::new(&s)?;
    // inverse iteration: x ← S⁻¹ x / |S⁻¹ x|, λ_min ≈ 1 / |S⁻¹ x| for unit x
    let mut x = [0.41, -0.32, 0.47, 0.29, -0.44, 0.49];
    let mut growth = 0.0;
    for _ in 0..3 {
        let n: f64 = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x.iter_mut().for_each(|v| *v /= n);
        c.solve(&mut x);
        growth = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !growth.is_finite() {
            return None;
        }
    }
    if !(1.0 / growth > RANK_TOL) {
        return None;
    }
    for i in 0..6 {
        for j in 0..=i {
            c.l[i][j] *= d[i];
        }
    }
    Some(c)
}

/// Orthonormal basis of the range of `p` (m x nz, row-major; destroyed) by modified
/// Gram–Schmidt with column pivoting and re-orthogonalisation; directions whose residual norm
/// is at most `tol` are dropped. Writes the basis into the first r columns of `e` (stride nz),
/// returns r.
fn orthonormal_range(p: &mut [f64], e: &mut [f64], m: usize, nz: usize, tol: f64, used: &mut [bool]) -> usize {
    used.iter_mut().for_each(|u| *u = false);
    let mut r = 0;
    while r < nz {
        let mut best = usize::MAX;
        let mut best_norm = 0.0;
        for c in 0..nz {
            if used[c] {
                continue;
            }
            let n2: f64 = (0..m).map(|i| p[i * nz + c] * p[i * nz + c]).sum();
            if best == usize::MAX || n2 > best_norm {
                best = c;
                best_norm = n2;
            }
        }
        if best == usize::MAX || !(best_norm.sqrt() > tol) {
            break;
        }
        used[best] = true;
        // re-orthogonalise the chosen column against the basis so far
        for j in 0..r {
            let d: f64 = (0..m).map(|i| e[i * nz + j] * p[i * nz + best]).sum();
            for i in 0..m {
                p[i * nz + best] -= d * e[i * nz + j];
            }
        }
        let nrm: f64 = (0..m).map(|i| p[i * nz + best] * p[i * nz + best]).sum::<f64>().sqrt();
        if !(nrm > tol) {
            break;
        }
        for i in 0..m {
            e[i * nz + r] = p[i * nz + best] / nrm;
        }
        for c in 0..nz {
            if used[c] {
                continue;
            }
            let d: f64 = (0..m).map(|i| e[i * nz + r] * p[i * nz + c]).sum();
            for i in 0..m {
                p[i * nz + c] -= d * e[i * nz + r];
            }
        }
        r += 1;
    }
    r
}
