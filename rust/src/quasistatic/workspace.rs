//! The per-thread workspace of the quasistatic maps (SPEC §3 steps 4–5), bound to the
//! [`GraspTerms`] it serves.

use super::lanes::{Lanes, Stiffness, LANES};
use super::range::{cholesky6, contact_row, orthonormal_range, orthonormal_range_lanes, p_rows, PRows, Refusal, FORCE_RANK_TOL};
use super::terms::GraspTerms;
pub use super::terms::Kept;
use crate::linalg::Chol6;
use crate::simd::{L, WIDTH};
use nalgebra::Matrix6;

/// What [`Workspace::forces`] found for a combination.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Forces {
    /// No contact kept, fewer than 6 force components, or `Gc` not of rank 6: quality 0.
    Inadmissible,
    /// `Gc` of rank 6 but too ill-conditioned for the quality to be determined
    /// ([`super::DETERMINED_TOL`]): inadmissible too, counted apart.
    Undetermined,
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

/// `$body` with the const `$nz_const` = nz for the common numbers of synergies 1–4 (a copy of
/// the code with nz known at compile time: its loops over synergies, the nz x nz LU and the nz
/// right-hand sides unrolled; the arithmetic, and so every bit of the maps, is the general
/// version's), 0 for any other (nz read at run time).
macro_rules! by_nz {
    ($nz:expr, $nz_const:ident => $body:expr) => {
        by_nz!(@arms $nz, $nz_const, $body, 1 2 3 4)
    };
    (@arms $nz:expr, $nz_const:ident, $body:expr, $($n:literal)*) => {
        match $nz {
            $($n => {
                const $nz_const: usize = $n;
                $body
            })*
            _ => {
                const $nz_const: usize = 0;
                $body
            }
        }
    };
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
    /// prefix sums of B (nc blocks of 6 x nq) and C (nc blocks of nq x nq) over contacts 0..i
    /// for i < nc: the last contact's share goes straight into a lane ([`Workspace::admit`])
    b_pref: Vec<f64>,
    c_pref: Vec<f64>,
    /// Cholesky factor of A (6x6) of the combination at hand
    l6: Chol6,
    /// the fixed-size maps of up to [`LANES`] admitted combinations (see [`super::lanes`])
    lanes: Lanes,
    /// admitted combinations waiting in the lanes; their kept contacts and row counts
    pending: usize,
    lane_kept: [Vec<Kept>; LANES],
    lane_m: [usize; LANES],
    /// V = X S Y transposed (nz x nq); T = A⁻¹ B V (6 x nz)
    v: Vec<f64>,
    t6: Vec<f64>,
    /// V's columns with the synergies in lanes (nq), for P's rows
    vt: Vec<L>,
    /// P = F0 − Kc Gcᵀ T, column-major (nz columns of 3nc, first m rows used), destroyed by the
    /// range computation (nz > WIDTH; else `prow`)
    p: Vec<f64>,
    /// P's rows in lanes (3nc, first m used), for nz ≤ WIDTH instead of `p`
    prow: Vec<L>,
    /// the columns of E, column-major like P
    ec: Vec<f64>,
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
            b_pref: vec![0.0; nc * 6 * nq],
            c_pref: vec![0.0; nc * nq * nq],
            l6: Chol6::default(),
            lanes: Lanes::new(nq, nz),
            pending: 0,
            lane_kept: std::array::from_fn(|_| Vec::with_capacity(nc)),
            lane_m: [0; LANES],
            v: vec![0.0; nq * nz],
            t6: vec![0.0; 6 * nz],
            vt: vec![[0.0; WIDTH]; nq],
            p: vec![0.0; mmax * nz],
            prow: vec![[0.0; WIDTH]; mmax],
            ec: vec![0.0; mmax * nz],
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
                self.pending = 0;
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

    /// The reachable forces of the last combination for which [`Workspace::forces`] or
    /// [`Workspace::lane_forces`] returned [`Forces::Ready`] (not valid after a later
    /// [`Workspace::admit`]).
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

    /// The prefix sums of B and C over contacts 0..i for i < nc (the totals over all nc are
    /// formed in the lanes).
    fn update_bc(&mut self, model: &GraspTerms<'_>, states: &[u8]) {
        let (nq, nc) = (self.nq, self.nc);
        let mut k = 0;
        while k < self.bc_valid && self.bc_states[k] == states[k] {
            k += 1;
        }
        let (bs, cs) = (6 * nq, nq * nq);
        for i in k..nc - 1 {
            let s = states[i];
            let (bp, bn) = self.b_pref.split_at_mut((i + 1) * bs);
            let (bprev, bnext) = (&bp[i * bs..], &mut bn[..bs]);
            let (cp, cn) = self.c_pref.split_at_mut((i + 1) * cs);
            let (cprev, cnext) = (&cp[i * cs..], &mut cn[..cs]);
            match model.bc_share(i, s) {
                Some((bsh, csh)) => {
                    for t in 0..bs {
                        bnext[t] = bprev[t] + bsh[t];
                    }
                    for t in 0..cs {
                        cnext[t] = cprev[t] + csh[t];
                    }
                }
                None => {
                    bnext.copy_from_slice(bprev);
                    cnext.copy_from_slice(cprev);
                }
            }
            self.bc_states[i] = s;
        }
        self.bc_valid = nc - 1;
    }

    /// Structural check (SPEC §3 step 4) and quasistatic maps (step 5) of a combination, on its
    /// own (a batch of [`Workspace::admit`] still waiting is dropped).
    pub fn forces(&mut self, model: &GraspTerms<'_>, states: &[u8]) -> Forces {
        self.pending = 0;
        match self.admit(model, states) {
            Ok(()) => {}
            Err(Refusal::RankDeficient) => return Forces::Inadmissible,
            Err(Refusal::Undetermined) => return Forces::Undetermined,
        }
        self.run_lanes(model);
        let f = self.lane_forces(model, 0);
        self.pending = 0;
        f
    }

    /// The structural check of a combination; an admitted one waits in the next free lane for
    /// [`Workspace::run_lanes`]; else why it is refused. At most [`LANES`] wait
    /// ([`Workspace::lanes_full`]); the maps of each are then those it gets on its own.
    #[inline]
    pub fn admit(&mut self, model: &GraspTerms<'_>, states: &[u8]) -> Result<(), Refusal> {
        self.bind(model);
        debug_assert!(self.pending < LANES);
        self.structural(model, states)?;
        self.update_bc(model, states);
        let (last, nq, lane) = (self.nc - 1, self.nq, self.pending);
        let b = &self.b_pref[last * 6 * nq..(last + 1) * 6 * nq];
        let c = &self.c_pref[last * nq * nq..(last + 1) * nq * nq];
        self.lanes.load(lane, &self.l6, (b, c), model.bc_share(last, states[last]));
        std::mem::swap(&mut self.kept, &mut self.lane_kept[lane]);
        self.lane_m[lane] = self.m;
        self.pending += 1;
        Ok(())
    }

    /// The admitted combinations waiting in the lanes.
    #[inline]
    pub fn pending(&self) -> usize {
        self.pending
    }

    /// Whether every lane is taken.
    #[inline]
    pub fn lanes_full(&self) -> bool {
        self.pending == LANES
    }

    /// Forget the waiting combinations (after their [`Workspace::lane_forces`]).
    #[inline]
    pub fn clear_lanes(&mut self) {
        self.pending = 0;
    }

    /// The fixed-size maps of every waiting combination at once.
    pub fn run_lanes(&mut self, model: &GraspTerms<'_>) {
        let g = model.grasp;
        let k = Stiffness { kq: &g.kq.data, kz: &g.kz.data, kqs_t: &model.kqs_t, s_t: &model.s_t, kq_diag: model.kq_diag.as_deref() };
        by_nz!(self.nz, NZ => self.lanes.run::<NZ>(k))
    }

    /// The quasistatic maps of waiting combination `lane` (after [`Workspace::run_lanes`]):
    /// [`Forces::Ready`] with its [`Workspace::force_map`], or [`Forces::Failed`].
    pub fn lane_forces(&mut self, model: &GraspTerms<'_>, lane: usize) -> Forces {
        debug_assert!(lane < self.pending);
        std::mem::swap(&mut self.kept, &mut self.lane_kept[lane]);
        self.m = self.lane_m[lane];
        self.l6 = self.lanes.l6[lane];
        if !self.lanes.ok[lane] {
            return Forces::Failed;
        }
        self.lanes.unload(lane, &mut self.v, &mut self.t6);
        by_nz!(self.nz, NZ => self.tail::<NZ>(model))
    }

    /// The structural check alone (SPEC §3 step 4): Ok when the combination is admissible.
    /// Leaves the factor of A for [`Workspace::admit`]. The workspace must be bound to `model`.
    fn structural(&mut self, model: &GraspTerms<'_>, states: &[u8]) -> Result<(), Refusal> {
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
            return Err(Refusal::RankDeficient);
        }
        self.update_a(model, states);
        self.l6 = cholesky6(&self.a_pref[nc])?;
        Ok(())
    }

    /// The rest of the maps (SPEC §3 step 5) of the combination at hand, whose V and T' the
    /// lanes formed: P, λ0 and the orthonormal range E. NZ = nz, or 0 (nz at run time).
    fn tail<const NZ: usize>(&mut self, model: &GraspTerms<'_>) -> Forces {
        let nz = if NZ == 0 { self.nz } else { NZ };
        debug_assert_eq!(nz, self.nz);
        let (m, mmax) = (self.m, 3 * self.nc);
        let grasp = model.grasp;
        let rows = PRows { v: &self.v, t6: &self.t6, p: &mut self.p, prow: &mut self.prow, mmax, vt: &mut self.vt };
        let f0_norm2 = p_rows::<NZ>(model, &self.kept, rows);
        // λ0 = −Kc Gcᵀ A⁻¹ w
        let wr = &grasp.wrench;
        if wr.iter().any(|&x| x != 0.0) {
            let mut aw = *wr;
            self.l6.solve(&mut aw);
            for kc in &self.kept {
                let k = grasp.kc[kc.contact];
                for rr in 0..if kc.state == 1 { 3 } else { 1 } {
                    let g = contact_row(model, kc, rr).1;
                    let acc: f64 = (0..6).map(|r6| g[r6] * aw[r6]).sum();
                    self.lam0[kc.row + rr] = -k * acc;
                }
            }
        } else {
            self.lam0[..m].iter_mut().for_each(|x| *x = 0.0);
        }
        let tol = FORCE_RANK_TOL * f0_norm2.sqrt();
        self.r = if (1..=WIDTH).contains(&NZ) {
            // p_rows put P's rows in lanes
            orthonormal_range_lanes(&mut self.prow, &mut self.e, &mut self.ec, m, nz, tol)
        } else {
            orthonormal_range(&mut self.p, &mut self.e, &mut self.ec, m, nz, tol, &mut self.col_used)
        };
        Forces::Ready
    }
}
