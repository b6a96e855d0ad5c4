//! The fixed-size part of the quasistatic maps (SPEC §3 step 5, from `Uq` to `T`) for several
//! admitted combinations at once, one per lane.
//!
//! From the totals A (as its Cholesky factor), B and C of a combination, these steps form
//! `Uq = C − Bᵀ A⁻¹ B`, the factor of `M = Uq + Kq`, `W = M⁻¹ Kq S`, `Z + Kz = Sᵀ Uq W + Kz`,
//! `Y = (Z + Kz)⁻¹ Kz`, `V = W Y` and `T' = A⁻¹ B V`. Their sizes are the grasp's (6, nq, nz),
//! not the combination's, and their only data-dependent control flow is the failure of a
//! factorisation and the pivots of the nz x nz LU. So [`LANES`] combinations go through them
//! together, lane by lane in structure-of-arrays layout (`[f64; LANES]` per entry), which the
//! compiler turns into vector instructions. Each lane runs the arithmetic of one combination
//! alone, operation for operation (every IEEE operation is rounded the same in a vector lane
//! as in a scalar register, and no product is fused), so every bit of a lane's result is the
//! one the combination gets on its own; a failed factorisation marks its lane and leaves the
//! others alone. The pivoted LU runs per lane on scalars.

use crate::linalg::{self, Chol6};
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx;
use crate::simd::{dot_l, dot_sl, Ops, Portable, L, WIDTH};

/// Combinations per batch: one per lane of the SIMD vectors (`crate::simd`).
pub const LANES: usize = WIDTH;

/// What the fixed-size maps take from the grasp and its terms: Kq (nq x nq), Kz (nz x nz),
/// (Kq S)ᵀ and Sᵀ (nz x nq each), and the diagonal of Kq when Kq is diagonal.
#[derive(Clone, Copy)]
pub(super) struct Stiffness<'a> {
    pub kq: &'a [f64],
    pub kz: &'a [f64],
    pub kqs_t: &'a [f64],
    pub s_t: &'a [f64],
    pub kq_diag: Option<&'a [f64]>,
}

/// Lane-interleaved buffers of the fixed-size maps for one grasp's sizes (nq, nz).
pub(super) struct Lanes {
    nq: usize,
    nz: usize,
    /// factors of A per lane, kept whole for the per-combination tail (λ0)
    pub l6: [Chol6; LANES],
    /// the same factors entry by entry
    l6l: [[L; 6]; 6],
    /// B (6 x nq), C (nq x nq; becomes M = Uq + Kq and its factor), L⁻¹ B (6 x nq)
    b: Vec<L>,
    c: Vec<L>,
    y6: Vec<L>,
    /// W and Uq W, transposed (nz x nq)
    w: Vec<L>,
    uw: Vec<L>,
    /// Z + Kz and Y (nz x nz)
    zk: Vec<L>,
    y: Vec<L>,
    /// V transposed (nz x nq) and T' (6 x nz)
    v: Vec<L>,
    t6: Vec<L>,
    /// one lane's LU and solution, and its pivots
    lu1: Vec<f64>,
    y1: Vec<f64>,
    piv: Vec<usize>,
    /// false where a factorisation failed
    pub ok: [bool; LANES],
}

impl Lanes {
    pub fn new(nq: usize, nz: usize) -> Self {
        Lanes {
            nq,
            nz,
            l6: [Chol6::default(); LANES],
            l6l: [[[0.0; LANES]; 6]; 6],
            b: vec![[0.0; LANES]; 6 * nq],
            c: vec![[0.0; LANES]; nq * nq],
            y6: vec![[0.0; LANES]; 6 * nq],
            w: vec![[0.0; LANES]; nz * nq],
            uw: vec![[0.0; LANES]; nz * nq],
            zk: vec![[0.0; LANES]; nz * nz],
            y: vec![[0.0; LANES]; nz * nz],
            v: vec![[0.0; LANES]; nz * nq],
            t6: vec![[0.0; LANES]; 6 * nz],
            lu1: vec![0.0; nz * nz],
            y1: vec![0.0; nz * nz],
            piv: vec![0; nz],
            ok: [true; LANES],
        }
    }

    /// Put a combination's factor of A and its totals B, C into `lane`: the sums over all
    /// contacts but the last (`prefix`) plus the last contact's shares (`last`; None when it
    /// keeps nothing), added as the prefix sums add them.
    #[inline]
    pub fn load(&mut self, lane: usize, l6: &Chol6, prefix: (&[f64], &[f64]), last: Option<(&[f64], &[f64])>) {
        self.l6[lane] = *l6;
        let (b, c) = prefix;
        match last {
            Some((bs, cs)) => {
                for ((d, &x), &y) in self.b.iter_mut().zip(b).zip(bs) {
                    d[lane] = x + y;
                }
                for ((d, &x), &y) in self.c.iter_mut().zip(c).zip(cs) {
                    d[lane] = x + y;
                }
            }
            None => {
                for (d, &x) in self.b.iter_mut().zip(b) {
                    d[lane] = x;
                }
                for (d, &x) in self.c.iter_mut().zip(c) {
                    d[lane] = x;
                }
            }
        }
    }

    /// Lane `lane`'s V (transposed, nz x nq) and T' (6 x nz) into `v` and `t6`.
    #[inline]
    pub fn unload(&self, lane: usize, v: &mut [f64], t6: &mut [f64]) {
        for (d, x) in v.iter_mut().zip(&self.v) {
            *d = x[lane];
        }
        for (d, x) in t6.iter_mut().zip(&self.t6) {
            *d = x[lane];
        }
    }

    /// The fixed-size maps of every lane. NZ = nz, or 0 (nz at run time).
    ///
    /// On an x86-64 CPU with AVX the same code is compiled for it (four lanes per instruction
    /// instead of SSE2's two); AVX rounds every operation as SSE2 does and fuses none.
    #[inline(always)]
    pub fn run<const NZ: usize>(&mut self, k: Stiffness<'_>) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above)
            unsafe { self.run_avx::<NZ>(k) };
            return;
        }
        // SAFETY: Portable needs no CPU feature
        unsafe { self.run_body::<Portable, NZ>(k) }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn run_avx<const NZ: usize>(&mut self, k: Stiffness<'_>) {
        // SAFETY: this function is only entered with AVX
        unsafe { self.run_body::<Avx, NZ>(k) }
    }

    /// # Safety
    /// O's operations must be available.
    #[inline(always)]
    unsafe fn run_body<O: Ops, const NZ: usize>(&mut self, k: Stiffness<'_>) {
        let Stiffness { kq, kz, kqs_t, s_t, kq_diag } = k;
        let nq = self.nq;
        let nz = if NZ == 0 { self.nz } else { NZ };
        debug_assert_eq!(nz, self.nz);
        for i in 0..6 {
            for j in 0..=i {
                for l in 0..LANES {
                    self.l6l[i][j][l] = self.l6[l].l[i][j];
                }
            }
        }
        let l6 = &self.l6l;
        unsafe {
            // Y6 = L⁻¹ B (Chol6::forward_rows)
            self.y6.copy_from_slice(&self.b);
            forward6::<O>(l6, &mut self.y6, nq);
            // M = Uq + Kq = (C − Y6ᵀ Y6) + Kq in place, entry by entry: the six products taken
            // off in the order of Y6's rows, then Kq added. Only the lower triangle: C and Uq
            // are symmetric and the Cholesky reads no more (the upper one is left as it is).
            let c = &mut self.c[..nq * nq];
            let y6 = &self.y6[..6 * nq];
            for (p, (row, kr)) in c.chunks_exact_mut(nq).zip(kq.chunks_exact(nq)).enumerate() {
                let yp: [O::V; 6] = std::array::from_fn(|r6| O::ld(&y6[r6 * nq + p]));
                for (q, (u, &k)) in row[..=p].iter_mut().zip(kr).enumerate() {
                    let mut x = O::ld(u);
                    for (r6, &ypr) in yp.iter().enumerate() {
                        x = O::sub(x, O::mul(ypr, O::ld(&y6[r6 * nq + q])));
                    }
                    O::st(u, O::add(x, O::splat(k)));
                }
            }
            // Cholesky of M in place (linalg::cholesky_in_place); `okv` stays 1 in the lanes
            // whose pivots are all positive and finite (a NaN fails both tests)
            let (zero, inf) = (O::splat(0.0), O::splat(f64::INFINITY));
            let mut okv = O::splat(1.0);
            for j in 0..nq {
                let (upto, below) = c.split_at_mut((j + 1) * nq);
                let rowj = &mut upto[j * nq..];
                let d = O::sub(O::ld(&rowj[j]), dot_l::<O>(rowj, rowj, j));
                okv = O::where_lt(zero, d, O::where_lt(d, inf, okv, zero), zero);
                let d = O::sqrt(d);
                O::st(&mut rowj[j], d);
                let lj = &rowj[..j];
                for rowi in below.chunks_exact_mut(nq) {
                    let s = dot_l::<O>(rowi, lj, j);
                    let x = O::div(O::sub(O::ld(&rowi[j]), s), d);
                    O::st(&mut rowi[j], x);
                }
            }
            let mut okl = [0.0; LANES];
            O::st(&mut okl, okv);
            self.ok = okl.map(|x| x != 0.0);
            // W = M⁻¹ Kq S, the nz columns together (linalg::cholesky_solve_vecs)
            for (d, &x) in self.w.iter_mut().zip(kqs_t) {
                *d = [x; LANES];
            }
            let m = &*c;
            let w = &mut self.w[..nz * nq];
            for i in 0..nq {
                let (li, lii) = (&m[i * nq..i * nq + i], O::ld(&m[i * nq + i]));
                for xv in w.chunks_exact_mut(nq) {
                    let s = dot_l::<O>(li, xv, i);
                    let x = O::div(O::sub(O::ld(&xv[i]), s), lii);
                    O::st(&mut xv[i], x);
                }
            }
            for i in (0..nq).rev() {
                let (li, lii) = (&m[i * nq..i * nq + i], O::ld(&m[i * nq + i]));
                for xv in w.chunks_exact_mut(nq) {
                    let (head, xi) = xv.split_at_mut(i);
                    let v = O::div(O::ld(&xi[0]), lii);
                    O::st(&mut xi[0], v);
                    // a zero multiplier leaves the entry as it is (the scalar kernel skips it)
                    for (xk, lik) in head.iter_mut().zip(li) {
                        let x = O::ld(xk);
                        O::st(xk, O::where_nonzero(v, O::sub(x, O::mul(O::ld(lik), v)), x));
                    }
                }
            }
            // Uq W = Kq S − Kq W
            let uw = &mut self.uw[..nz * nq];
            match kq_diag {
                Some(dg) => {
                    for z in 0..nz {
                        for p in 0..nq {
                            let t = O::mul(O::splat(dg[p]), O::ld(&w[z * nq + p]));
                            O::st(&mut uw[z * nq + p], O::sub(O::splat(kqs_t[z * nq + p]), t));
                        }
                    }
                }
                None => {
                    for z in 0..nz {
                        for p in 0..nq {
                            let s = dot_sl::<O>(&kq[p * nq..(p + 1) * nq], &w[z * nq..(z + 1) * nq], nq);
                            O::st(&mut uw[z * nq + p], O::sub(O::splat(kqs_t[z * nq + p]), s));
                        }
                    }
                }
            }
            // Z + Kz = Sᵀ Uq W + Kz
            for a in 0..nz {
                for bb in 0..nz {
                    let s = dot_sl::<O>(&s_t[a * nq..(a + 1) * nq], &uw[bb * nq..(bb + 1) * nq], nq);
                    O::st(&mut self.zk[a * nz + bb], O::add(O::splat(kz[a * nz + bb]), s));
                }
            }
        }
        // Y = (Z + Kz)⁻¹ Kz, lane by lane (pivoted LU)
        for l in 0..LANES {
            for (d, x) in self.lu1.iter_mut().zip(&self.zk) {
                *d = x[l];
            }
            self.y1.copy_from_slice(&kz[..nz * nz]);
            if linalg::lu_in_place(&mut self.lu1, nz, &mut self.piv) {
                linalg::lu_solve(&self.lu1, nz, &self.piv, &mut self.y1, nz);
            } else {
                self.ok[l] = false;
            }
            for (d, &x) in self.y.iter_mut().zip(&self.y1) {
                d[l] = x;
            }
        }
        unsafe {
            // V = W Y: row z of Vᵀ = Σ_t Y[t][z] · row t of Wᵀ
            let (w, v) = (&self.w[..nz * nq], &mut self.v[..nz * nq]);
            v.iter_mut().for_each(|x| *x = [0.0; LANES]);
            for z in 0..nz {
                for t in 0..nz {
                    let ytz = O::ld(&self.y[t * nz + z]);
                    for (x, wv) in v[z * nq..(z + 1) * nq].iter_mut().zip(&w[t * nq..(t + 1) * nq]) {
                        O::st(x, O::add(O::ld(x), O::mul(ytz, O::ld(wv))));
                    }
                }
            }
            // T = B V ; T' = A⁻¹ T (Chol6::solve_rows)
            for r in 0..6 {
                for z in 0..nz {
                    let s = dot_l::<O>(&self.b[r * nq..(r + 1) * nq], &v[z * nq..(z + 1) * nq], nq);
                    O::st(&mut self.t6[r * nz + z], s);
                }
            }
            forward6::<O>(l6, &mut self.t6, nz);
            backward6::<O>(l6, &mut self.t6, nz);
        }
    }
}

/// B ← L⁻¹ B per lane (B 6 x nrhs; [`Chol6::forward_rows`]).
///
/// # Safety
/// O's operations must be available.
#[inline(always)]
unsafe fn forward6<O: Ops>(l6: &[[L; 6]; 6], b: &mut [L], nrhs: usize) {
    let b = &mut b[..6 * nrhs];
    unsafe {
        for i in 0..6 {
            let (done, rest) = b.split_at_mut(i * nrhs);
            let bi = &mut rest[..nrhs];
            for k in 0..i {
                let lik = O::ld(&l6[i][k]);
                for (x, y) in bi.iter_mut().zip(&done[k * nrhs..(k + 1) * nrhs]) {
                    O::st(x, O::sub(O::ld(x), O::mul(lik, O::ld(y))));
                }
            }
            let inv = O::div(O::splat(1.0), O::ld(&l6[i][i]));
            for x in bi.iter_mut() {
                O::st(x, O::mul(O::ld(x), inv));
            }
        }
    }
}

/// B ← L⁻ᵀ B per lane (the backward half of [`Chol6::solve_rows`]).
///
/// # Safety
/// O's operations must be available.
#[inline(always)]
unsafe fn backward6<O: Ops>(l6: &[[L; 6]; 6], b: &mut [L], nrhs: usize) {
    let b = &mut b[..6 * nrhs];
    unsafe {
        for i in (0..6).rev() {
            let (head, later) = b.split_at_mut((i + 1) * nrhs);
            let bi = &mut head[i * nrhs..];
            for k in (i + 1)..6 {
                let lki = O::ld(&l6[k][i]);
                for (x, y) in bi.iter_mut().zip(&later[(k - i - 1) * nrhs..(k - i) * nrhs]) {
                    O::st(x, O::sub(O::ld(x), O::mul(lki, O::ld(y))));
                }
            }
            let inv = O::div(O::splat(1.0), O::ld(&l6[i][i]));
            for x in bi.iter_mut() {
                O::st(x, O::mul(O::ld(x), inv));
            }
        }
    }
}

#[cfg(test)]
#[path = "lanes_tests.rs"]
mod tests;
