//! The SynGrasp index of [`crate::objective::index`], four kept contacts per lane register: the
//! Newton minimiser's evaluations of `V`, its gradient and its Hessian for the usual hands (r =
//! 1–4 internal-force coordinates).
//!
//! [`IndexLanes::prepare`] copies a combination's kept forces (λ0, E's rows, the normals) into
//! groups of [`WIDTH`] contacts of one state, structure of arrays. [`IndexLanes::value`] then
//! computes every contact's terms (forces, the three barriers, the gradient and Hessian shares)
//! one group per lane operation, each lane with the scalar code's own operations in its order
//! (the barrier's two branches become a per-lane select), and adds the shares up contact by
//! contact in the kept order, as the scalar code does: every bit of V, g and H is the scalar
//! [`index::value`]'s. Any other r goes to the scalar code itself.

use super::index::{self, BA, BARRIER_K, BB, BC};
use crate::grasp::Grasp;
use crate::quasistatic::ForceMap;
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx;
use crate::simd::{Ops, Portable, L, WIDTH};

/// The largest r the lanes take.
const MAX_R: usize = 4;

/// Inputs per group of state-1 contacts: λ0 (3), the normal (3), E's three rows (3 r).
const fn in1(r: usize) -> usize {
    6 + 3 * r
}
/// Inputs per group of state-2 contacts: λ0, E's row.
const fn in2(r: usize) -> usize {
    1 + r
}
/// Shares per contact: the value, the gradient (r), the Hessian's upper triangle.
const fn shares(r: usize) -> usize {
    1 + r + r * (r + 1) / 2
}

/// A share's place in the output, counted in f64 values: `SPAN` values from a contact's first
/// share hold all of its shares (they are `WIDTH` apart).
const SPAN: usize = (shares(MAX_R) - 1) * WIDTH + 1;

/// A combination's kept forces in lane layout, and the per-contact shares of one evaluation.
pub struct IndexLanes {
    /// r of the prepared combination; 0 when it is left to the scalar code
    r: usize,
    n1: usize,
    n2: usize,
    in1: Vec<L>,
    in2: Vec<L>,
    /// the state-1 groups' shares, then the state-2 groups'
    out: Vec<L>,
    /// where in `out` (in f64 values) each kept contact's first share is, in the kept order
    order: Vec<usize>,
}

impl IndexLanes {
    /// For combinations of up to `nc` kept contacts.
    pub fn new(nc: usize) -> Self {
        let groups = nc.div_ceil(WIDTH);
        let l = |n| vec![[0.0; WIDTH]; n];
        // two group counts' shares, and room for the last contact's SPAN
        let out = l(2 * groups * shares(MAX_R) + SPAN.div_ceil(WIDTH));
        IndexLanes { r: 0, n1: 0, n2: 0, in1: l(groups * in1(MAX_R)), in2: l(groups * in2(MAX_R)), out, order: vec![0; groups * WIDTH] }
    }

    /// The contacts it was sized for.
    pub fn nc(&self) -> usize {
        self.order.len()
    }

    /// Copy `map`'s kept forces in (the lanes of a group's unused contacts are zero).
    pub fn prepare(&mut self, grasp: &Grasp, map: &ForceMap<'_>) {
        let r = map.r;
        self.r = if (1..=MAX_R).contains(&r) && map.kept.len() <= self.nc() { r } else { 0 };
        if self.r == 0 {
            return;
        }
        let st = map.stride;
        let n1 = map.kept.iter().filter(|k| k.state == 1).count();
        let n2 = map.kept.len() - n1;
        let (g1, g2) = (n1.div_ceil(WIDTH), n2.div_ceil(WIDTH));
        self.in1[..g1 * in1(r)].iter_mut().for_each(|x| *x = [0.0; WIDTH]);
        self.in2[..g2 * in2(r)].iter_mut().for_each(|x| *x = [0.0; WIDTH]);
        let (mut i1, mut i2) = (0, 0);
        let no = shares(r);
        for (kc, slot) in map.kept.iter().zip(&mut self.order) {
            if kc.state == 1 {
                *slot = i1 / WIDTH * no * WIDTH + i1 % WIDTH;
                let (base, l) = (i1 / WIDTH * in1(r), i1 % WIDTH);
                let n = grasp.normals[kc.contact];
                let v = &mut self.in1[base..base + in1(r)];
                for k in 0..3 {
                    v[k][l] = map.lam0[kc.row + k];
                    for a in 0..r {
                        v[6 + k * r + a][l] = map.e[(kc.row + k) * st + a];
                    }
                }
                (v[3][l], v[4][l], v[5][l]) = (n.x, n.y, n.z);
                i1 += 1;
            } else {
                *slot = (g1 + i2 / WIDTH) * no * WIDTH + i2 % WIDTH;
                let (base, l) = (i2 / WIDTH * in2(r), i2 % WIDTH);
                let v = &mut self.in2[base..base + in2(r)];
                v[0][l] = map.lam0[kc.row];
                for a in 0..r {
                    v[1 + a][l] = map.e[kc.row * st + a];
                }
                i2 += 1;
            }
        }
        (self.n1, self.n2) = (n1, n2);
    }

    /// [`index::value`] of the prepared `map` at y, bit for bit.
    pub fn value(&mut self, grasp: &Grasp, map: &ForceMap<'_>, y: &[f64], deriv: Option<(&mut [f64], &mut [f64])>) -> f64 {
        match self.r {
            1 => self.run::<1>(grasp, map, y, deriv),
            2 => self.run::<2>(grasp, map, y, deriv),
            3 => self.run::<3>(grasp, map, y, deriv),
            4 => self.run::<4>(grasp, map, y, deriv),
            _ => index::value(grasp, map, y, deriv),
        }
    }

    #[inline(always)]
    fn run<const R: usize>(&mut self, grasp: &Grasp, map: &ForceMap<'_>, y: &[f64], deriv: Option<(&mut [f64], &mut [f64])>) -> f64 {
        let d = deriv.is_some();
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above)
            unsafe { self.terms_avx::<R>(grasp, y, d) };
            return self.sum::<R>(map, deriv);
        }
        // SAFETY: Portable needs no CPU feature
        unsafe { self.terms::<Portable, R>(grasp, y, d) };
        self.sum::<R>(map, deriv)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn terms_avx<const R: usize>(&mut self, grasp: &Grasp, y: &[f64], d: bool) {
        // SAFETY: this function is only entered with AVX
        unsafe { self.terms::<Avx, R>(grasp, y, d) }
    }

    /// Every group's shares (value; with `d`, gradient and Hessian too).
    ///
    /// # Safety
    /// O's operations must be available.
    #[inline(always)]
    unsafe fn terms<O: Ops, const R: usize>(&mut self, grasp: &Grasp, y: &[f64], d: bool) {
        unsafe {
            let s = O::splat;
            let (fmin, fmax) = (s(grasp.fmin), s(grasp.fmax));
            let cmu_f = (1.0 + grasp.mu * grasp.mu).sqrt();
            let (cmu, icmu, minus) = (s(cmu_f), s(1.0 / cmu_f), s(-1.0));
            let yv: [O::V; R] = std::array::from_fn(|a| s(y[a]));
            // λ0 + E y of one force component: lam + Σ_a e[a] y[a], the sum from −0.0 (linalg::dot)
            let force = |lam: &L, e: &[L]| {
                let mut t = s(-0.0);
                for a in 0..R {
                    t = O::add(t, O::mul(O::ld(&e[a]), yv[a]));
                }
                O::add(O::ld(lam), t)
            };
            let (ni, no) = (in1(R), shares(R));
            let g1 = self.n1.div_ceil(WIDTH);
            let (out1, out2) = self.out.split_at_mut(g1 * no);
            for (v, o) in self.in1.chunks_exact(ni).zip(out1.chunks_exact_mut(no)).take(g1) {
                let (e0, e1, e2) = (&v[6..6 + R], &v[6 + R..6 + 2 * R], &v[6 + 2 * R..6 + 3 * R]);
                let (lx, ly, lz) = (force(&v[0], e0), force(&v[1], e1), force(&v[2], e2));
                let (nx, ny, nz) = (O::ld(&v[3]), O::ld(&v[4]), O::ld(&v[5]));
                // l·n and |l| as nalgebra's Vector3 computes them
                let ln = O::add(O::add(O::mul(lx, nx), O::mul(ly, ny)), O::mul(lz, nz));
                let nr = O::sqrt(O::add(s(0.0), O::add(O::add(O::mul(lx, lx), O::mul(ly, ly)), O::mul(lz, lz))));
                let (p1, d1, dd1) = barrier::<O>(O::sub(fmin, ln));
                let (p2, d2, dd2) = barrier::<O>(O::sub(nr, fmax));
                let (p3, d3, dd3) = barrier::<O>(O::sub(O::div(nr, cmu), ln));
                O::st(&mut o[0], O::add(O::add(p1, p2), p3));
                if !d {
                    continue;
                }
                let inv = O::where_lt(s(1e-300), nr, O::div(s(1.0), nr), s(0.0));
                let curv = O::mul(O::add(d2, O::mul(d3, icmu)), inv);
                let md1 = O::mul(minus, d1);
                let mut en = [s(0.0); R];
                let mut eu = [s(0.0); R];
                let mut eg = [s(0.0); R];
                for a in 0..R {
                    let (x0, x1, x2) = (O::ld(&e0[a]), O::ld(&e1[a]), O::ld(&e2[a]));
                    en[a] = O::add(O::add(O::mul(x0, nx), O::mul(x1, ny)), O::mul(x2, nz));
                    eu[a] = O::mul(O::add(O::add(O::mul(x0, lx), O::mul(x1, ly)), O::mul(x2, lz)), inv);
                    eg[a] = O::sub(O::mul(eu[a], icmu), en[a]);
                    O::st(&mut o[1 + a], O::add(O::add(O::mul(md1, en[a]), O::mul(d2, eu[a])), O::mul(d3, eg[a])));
                }
                let cu = O::sub(dd2, curv);
                let mut k = 1 + R;
                for a in 0..R {
                    let (na, ua, ga) = (O::mul(dd1, en[a]), O::mul(cu, eu[a]), O::mul(dd3, eg[a]));
                    let (x0, x1, x2) = (O::mul(curv, O::ld(&e0[a])), O::mul(curv, O::ld(&e1[a])), O::mul(curv, O::ld(&e2[a])));
                    for b in a..R {
                        let t = O::add(O::add(O::mul(na, en[b]), O::mul(ua, eu[b])), O::mul(ga, eg[b]));
                        let c = O::add(O::add(O::mul(x0, O::ld(&e0[b])), O::mul(x1, O::ld(&e1[b]))), O::mul(x2, O::ld(&e2[b])));
                        O::st(&mut o[k], O::add(t, c));
                        k += 1;
                    }
                }
            }
            let ni = in2(R);
            for (v, o) in self.in2.chunks_exact(ni).zip(out2.chunks_exact_mut(no)).take(self.n2.div_ceil(WIDTH)) {
                let e0 = &v[1..1 + R];
                let f = force(&v[0], e0);
                let (p1, d1, dd1) = barrier::<O>(O::sub(fmin, f));
                let (p2, d2, dd2) = barrier::<O>(O::sub(O::abs(f), fmax));
                O::st(&mut o[0], O::add(p1, p2));
                if !d {
                    continue;
                }
                let gs = O::add(O::mul(minus, d1), O::mul(d2, O::signum(f)));
                let hs = O::add(dd1, dd2);
                let mut k = 1 + R;
                for a in 0..R {
                    let x = O::ld(&e0[a]);
                    O::st(&mut o[1 + a], O::mul(x, gs));
                    let w = O::mul(x, hs);
                    for b in a..R {
                        O::st(&mut o[k], O::mul(w, O::ld(&e0[b])));
                        k += 1;
                    }
                }
            }
        }
    }

    /// The shares added up contact by contact in the kept order (V; g and H into `deriv`).
    #[inline(always)]
    fn sum<const R: usize>(&self, map: &ForceMap<'_>, deriv: Option<(&mut [f64], &mut [f64])>) -> f64 {
        let out = self.out.as_flattened();
        let order = &self.order[..map.kept.len()];
        let mut f = 0.0;
        let Some((g, h)) = deriv else {
            for &o in order {
                f += out[o];
            }
            return f;
        };
        let (mut gs, mut hs) = ([0.0; R], [[0.0; R]; R]);
        for &o in order {
            let p = &out[o..o + SPAN];
            f += p[0];
            for a in 0..R {
                gs[a] += p[(1 + a) * WIDTH];
            }
            let mut k = 1 + R;
            for a in 0..R {
                for b in a..R {
                    hs[a][b] += p[k * WIDTH];
                    k += 1;
                }
            }
        }
        g[..R].copy_from_slice(&gs);
        for a in 0..R {
            for b in 0..R {
                h[a * R + b] = if b >= a { hs[a][b] } else { hs[b][a] };
            }
        }
        f
    }
}

/// [`index::barrier`] per lane: both branches, the `1/(2σ²)` one taken where σ < −k.
///
/// # Safety
/// O's operations must be available.
#[inline(always)]
unsafe fn barrier<O: Ops>(x: O::V) -> (O::V, O::V, O::V) {
    unsafe {
        let s = O::splat;
        let i = O::div(s(1.0), x);
        let i2 = O::mul(i, i);
        let inner = (O::mul(s(0.5), i2), O::mul(s(-1.0), O::mul(i2, i)), O::mul(s(3.0), O::mul(i2, i2)));
        let quad = (O::add(O::add(O::mul(O::mul(s(BA), x), x), O::mul(s(BB), x)), s(BC)), O::add(O::mul(s(2.0 * BA), x), s(BB)), s(2.0 * BA));
        let k = s(-BARRIER_K);
        (O::where_lt(x, k, inner.0, quad.0), O::where_lt(x, k, inner.1, quad.1), O::where_lt(x, k, inner.2, quad.2))
    }
}

#[cfg(test)]
#[path = "index_lanes_tests.rs"]
pub(super) mod tests;
