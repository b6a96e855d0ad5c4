//! The per-thread workspace of the quasistatic maps (SPEC §3 steps 4–5), bound to the
//! [`GraspTerms`] it serves.

use super::range::{cholesky6, orthonormal_range, FORCE_RANK_TOL};
use super::terms::GraspTerms;
use crate::linalg::{self, Chol6};
use nalgebra::Matrix6;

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


/// Per-thread scratch space of the quasistatic maps (nc, nq, nz: the sizes of the grasp of the
/// terms it is bound to; m ≤ 3nc kept force rows; r ≤ nz internal-force directions).
pub struct Workspace {
    /// id of the [`GraspTerms`] whose prefix sums are cached
    bound: u64,
    nc: usize,
    nq: usize,
    nz: usize,
    /// states (nc) the prefix sums of A were formed for; valid up to `a_valid`
    a_states: Vec<u8>,
    a_valid: usize,
    /// prefix sums of A over contacts 0..i (nc + 1 blocks of 6x6)
    a_pref: Vec<Matrix6<f64>>,
    /// states (nc) the prefix sums of B and C were formed for; valid up to `bc_valid`
    bc_states: Vec<u8>,
    bc_valid: usize,
    /// prefix sums of B ((nc + 1) blocks of 6 x nq) and C ((nc + 1) blocks of nq x nq)
    b_pref: Vec<f64>,
    c_pref: Vec<f64>,
    /// Cholesky factor of A (6x6) of the combination admitted last
    l6: Chol6,
    /// L⁻¹ B (6 x nq)
    y6: Vec<f64>,
    /// Uq = C − Bᵀ A⁻¹ B and the Cholesky factor of Uq + Kq (nq x nq each)
    uq: Vec<f64>,
    mq: Vec<f64>,
    /// W = (Uq + Kq)⁻¹ Kq S and Uq W, stored transposed (nz x nq each)
    w: Vec<f64>,
    uw: Vec<f64>,
    /// LU factor of Sᵀ Uq X S + Kz, the solution Y = (…)⁻¹ Kz (nz x nz each) and its pivots (nz)
    zk: Vec<f64>,
    y: Vec<f64>,
    piv: Vec<usize>,
    /// V = X S Y transposed (nz x nq); T = A⁻¹ B V (6 x nz)
    v: Vec<f64>,
    t6: Vec<f64>,
    /// P = F0 − Kc Gcᵀ T (3nc x nz, first m rows used), destroyed by the range computation
    p: Vec<f64>,
    /// E: orthonormal basis of range(P) in its first r columns (3nc x nz, row stride nz)
    e: Vec<f64>,
    /// λ0 (3nc, first m used)
    lam0: Vec<f64>,
    /// pivot bookkeeping of the range computation (nz)
    col_used: Vec<bool>,
    /// kept contacts of the current combination (≤ nc)
    kept: Vec<Kept>,
    m: usize,
    r: usize,
}

impl Workspace {
    /// A workspace bound to `terms`.
    pub fn new(terms: &GraspTerms<'_>) -> Self {
        let g = terms.grasp;
        let (nc, nq, nz) = (g.nc, g.nq, g.nz);
        let mmax = 3 * nc;
        Workspace {
            bound: terms.id(),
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

    /// Bind to `terms`: a workspace last used with other terms forgets its cached prefix sums
    /// (and is rebuilt when the grasp's sizes differ), so it never mixes two grasps.
    #[inline]
    pub fn bind(&mut self, terms: &GraspTerms<'_>) {
        if self.bound != terms.id() {
            let g = terms.grasp;
            if (self.nc, self.nq, self.nz) == (g.nc, g.nq, g.nz) {
                self.a_valid = 0;
                self.bc_valid = 0;
                self.bound = terms.id();
            } else {
                *self = Workspace::new(terms);
            }
        }
    }

    /// The id of the terms this workspace is bound to.
    pub fn bound_to(&self) -> u64 {
        self.bound
    }

    /// The reachable forces of the last combination for which [`Workspace::forces`] returned
    /// [`Forces::Ready`].
    pub fn force_map(&self) -> ForceMap<'_> {
        ForceMap { kept: &self.kept, lam0: &self.lam0[..self.m], e: &self.e, stride: self.nz, r: self.r, m: self.m }
    }

    fn update_a(&mut self, model: &GraspTerms<'_>, states: &[u8]) {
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

    fn update_bc(&mut self, model: &GraspTerms<'_>, states: &[u8]) {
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
    pub fn forces(&mut self, model: &GraspTerms<'_>, states: &[u8]) -> Forces {
        self.bind(model);
        if !self.structural(model, states) {
            return Forces::Inadmissible;
        }
        self.maps(model, states)
    }

    /// The structural check alone (SPEC §3 step 4): true when the combination is admissible.
    /// Leaves the factor of A for [`Workspace::maps`]. The workspace must be bound to `model`.
    fn structural(&mut self, model: &GraspTerms<'_>, states: &[u8]) -> bool {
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
    ///
    /// The common numbers of synergies nz = 1–4 run a copy of the same code with nz known at
    /// compile time (its loops over synergies, the nz x nz LU and the nz right-hand sides
    /// unrolled); the arithmetic, and so every bit of the maps, is the general version's.
    #[inline]
    fn maps(&mut self, model: &GraspTerms<'_>, states: &[u8]) -> Forces {
        match self.nz {
            1 => self.maps_nz::<1>(model, states),
            2 => self.maps_nz::<2>(model, states),
            3 => self.maps_nz::<3>(model, states),
            4 => self.maps_nz::<4>(model, states),
            _ => self.maps_nz::<0>(model, states),
        }
    }

    /// [`Workspace::maps`] for nz = NZ (NZ = 0: nz from the grasp).
    fn maps_nz<const NZ: usize>(&mut self, model: &GraspTerms<'_>, states: &[u8]) -> Forces {
        let nz = if NZ == 0 { self.nz } else { NZ };
        debug_assert_eq!(nz, self.nz);
        let (nc, nq, m) = (self.nc, self.nq, self.m);
        self.update_bc(model, states);
        let grasp = model.grasp;
        let b = &self.b_pref[nc * 6 * nq..(nc + 1) * 6 * nq];
        let c = &self.c_pref[nc * nq * nq..(nc + 1) * nq * nq];
        // Y6 = L⁻¹ B, so that Bᵀ A⁻¹ B = Y6ᵀ Y6
        let y6 = &mut self.y6;
        y6.copy_from_slice(b);
        self.l6.forward_rows(y6, nq);
        // Uq = C − Y6ᵀ Y6 (whole rows: C is symmetric bit for bit and products commute, so
        // Uq is too); M = Uq + Kq
        self.uq.copy_from_slice(c);
        for yr in y6.chunks_exact(nq) {
            for (row, &yp) in self.uq.chunks_exact_mut(nq).zip(yr) {
                for (u, &yq) in row.iter_mut().zip(yr) {
                    *u -= yp * yq;
                }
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
        linalg::cholesky_solve_vecs(&self.mq, nq, &mut self.w, nz);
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

