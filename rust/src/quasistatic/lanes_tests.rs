//! The lanes against the scalar kernels, bit for bit, on both lane arithmetics.
use super::*;
use crate::linalg;
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx;
use crate::simd::Portable;

/// A small deterministic generator of values in (-1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A symmetric positive definite n x n matrix (row-major), bits symmetric.
fn spd(r: &mut Rng, n: usize, shift: f64) -> Vec<f64> {
    let g: Vec<f64> = (0..n * n).map(|_| r.next()).collect();
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = (0..n).map(|k| g[i * n + k] * g[j * n + k]).sum::<f64>() + if i == j { shift } else { 0.0 };
        }
    }
    a
}

/// The same steps with the scalar kernels, one combination at a time: (V transposed, T', W
/// transposed).
fn scalar(l6: &Chol6, b: &[f64], c: &[f64], k: Stiffness<'_>, nq: usize, nz: usize) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let Stiffness { kq, kz, kqs_t, s_t, kq_diag: diag } = k;
    let mut y6 = b.to_vec();
    l6.forward_rows(&mut y6, nq);
    let mut m = c.to_vec();
    for yr in y6.chunks_exact(nq) {
        for (row, &yp) in m.chunks_exact_mut(nq).zip(yr) {
            for (u, &yq) in row.iter_mut().zip(yr) {
                *u -= yp * yq;
            }
        }
    }
    for (x, k) in m.iter_mut().zip(kq) {
        *x += k;
    }
    if !linalg::cholesky_in_place(&mut m, nq) {
        return None;
    }
    let mut w = kqs_t.to_vec();
    linalg::cholesky_solve_vecs(&m, nq, &mut w, nz);
    let uw: Vec<f64> = (0..nz * nq)
        .map(|t| match diag {
            Some(d) => kqs_t[t] - d[t % nq] * w[t],
            None => kqs_t[t] - linalg::dot(&kq[(t % nq) * nq..(t % nq + 1) * nq], &w[(t / nq) * nq..(t / nq + 1) * nq]),
        })
        .collect();
    let mut zk: Vec<f64> = (0..nz * nz).map(|t| kz[t] + linalg::dot(&s_t[(t / nz) * nq..(t / nz + 1) * nq], &uw[(t % nz) * nq..(t % nz + 1) * nq])).collect();
    let (mut y, mut piv) = (kz.to_vec(), vec![0; nz]);
    if !linalg::lu_in_place(&mut zk, nz, &mut piv) {
        return None;
    }
    linalg::lu_solve(&zk, nz, &piv, &mut y, nz);
    let mut v = vec![0.0; nz * nq];
    for z in 0..nz {
        for t in 0..nz {
            for q in 0..nq {
                v[z * nq + q] += y[t * nz + z] * w[t * nq + q];
            }
        }
    }
    let mut t6: Vec<f64> = (0..6 * nz).map(|t| linalg::dot(&b[(t / nz) * nq..(t / nz + 1) * nq], &v[(t % nz) * nq..(t % nz + 1) * nq])).collect();
    l6.solve_rows(&mut t6, nz);
    Some((v, t6, w))
}

#[test]
fn every_lane_has_the_bits_of_the_scalar_kernels() {
    for (seed, nq, nz) in [(1u64, 7usize, 3usize), (2, 5, 1), (3, 9, 4), (4, 6, 6), (5, 6, 1)] {
        let mut r = Rng(seed);
        // seeds 2 and 4: a diagonal Kq, which the maps use through its diagonal
        let mut kq = spd(&mut r, nq, 0.5);
        if seed % 2 == 0 {
            kq.iter_mut().enumerate().for_each(|(t, x)| *x = if t / nq == t % nq { x.abs() + 0.5 } else { 0.0 });
        }
        let diag: Option<Vec<f64>> = (seed % 2 == 0).then(|| (0..nq).map(|p| kq[p * nq + p]).collect());
        let kz = spd(&mut r, nz, 0.5);
        // the last synergy's column of Kq S −0.0 (nz > 1): its solve meets zero multipliers and
        // entries −0.0, where the scalar kernel's skip of a zero multiplier decides a zero's sign
        // (seed 5: the only synergy's, so that the zeros' signs reach V and T)
        let kqs_t: Vec<f64> = (0..nz * nq).map(|t| if (nz > 1 || seed == 5) && t / nq == nz - 1 { -0.0 } else { r.next() }).collect();
        let s_t: Vec<f64> = (0..nz * nq).map(|_| r.next()).collect();
        let stiff = Stiffness { kq: &kq, kz: &kz, kqs_t: &kqs_t, s_t: &s_t, kq_diag: diag.as_deref() };
        let mut lanes = Lanes::new(nq, nz);
        let mut want = vec![];
        for lane in 0..LANES {
            // A, B, C the blocks of one positive definite matrix, so that Uq is too; lane 2:
            // C so negative that M = Uq + Kq is not positive definite; lane 1: M's last pivot
            // infinite (the only failure there: its solves stay finite, so only the pivot
            // test can tell)
            let n = 6 + nq;
            let k = spd(&mut r, n, 0.1);
            let a6: [[f64; 6]; 6] = std::array::from_fn(|i| std::array::from_fn(|j| k[i * n + j]));
            let l6 = Chol6::new(&a6).unwrap();
            let b: Vec<f64> = (0..6 * nq).map(|t| k[(t / nq) * n + 6 + t % nq]).collect();
            let shift = if lane == 2 { -50.0 } else { 0.0 };
            let mut c: Vec<f64> = (0..nq * nq).map(|t| k[(6 + t / nq) * n + 6 + t % nq] + if t / nq == t % nq { shift } else { 0.0 }).collect();
            if lane == 1 {
                c[nq * nq - 1] = f64::INFINITY;
            }
            // the totals as a prefix plus a last share (lane 3: a last contact that keeps nothing)
            let (bl, cl): (Vec<f64>, Vec<f64>) = ((0..6 * nq).map(|_| 0.1 * r.next()).collect(), (0..nq * nq).map(|_| 0.1 * r.next()).collect());
            let (bp, cp): (Vec<f64>, Vec<f64>) = (b.iter().zip(&bl).map(|(x, y)| x - y).collect(), c.iter().zip(&cl).map(|(x, y)| x - y).collect());
            let (b, c) = if lane == 3 {
                (b.clone(), c.clone())
            } else {
                (bp.iter().zip(&bl).map(|(x, y)| x + y).collect(), cp.iter().zip(&cl).map(|(x, y)| x + y).collect())
            };
            if lane == 3 {
                lanes.load(lane, &l6, (&b, &c), None);
            } else {
                lanes.load(lane, &l6, (&bp, &cp), Some((&bl, &cl)));
            }
            want.push(scalar(&l6, &b, &c, stiff, nq, nz));
        }
        assert_eq!(want.iter().map(Option::is_some).collect::<Vec<_>>(), [true, false, false, true]);
        // C's upper triangle poisoned: the maps read only its lower one
        for p in 0..nq {
            for q in p + 1..nq {
                lanes.c[p * nq + q] = [f64::NAN; LANES];
            }
        }
        let copy = |from: &Lanes| {
            let mut a = Lanes::new(nq, nz);
            a.l6 = from.l6;
            a.b.copy_from_slice(&from.b);
            a.c.copy_from_slice(&from.c);
            a
        };
        // what a search runs (nz known at compile time where it is 1–4, the CPU's arithmetic),
        // and each lane arithmetic with nz at run time
        let mut done = vec![copy(&lanes)];
        match nz {
            1 => done[0].run::<1>(stiff),
            3 => done[0].run::<3>(stiff),
            4 => done[0].run::<4>(stiff),
            _ => done[0].run::<0>(stiff),
        }
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx") {
            let mut a = copy(&lanes);
            // SAFETY: the CPU has AVX
            unsafe { a.run_body::<Avx, 0>(stiff) };
            done.push(a);
        }
        // SAFETY: Portable needs no CPU feature
        unsafe { lanes.run_body::<Portable, 0>(stiff) };
        done.push(lanes);
        let bits = |x: &[f64]| x.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        for done in &done {
            for (lane, w) in want.iter().enumerate() {
                assert_eq!(done.ok[lane], w.is_some(), "nq {nq} nz {nz} lane {lane}");
                if let Some((v, t6, wt)) = w {
                    let gw: Vec<f64> = done.w.iter().map(|x| x[lane]).collect();
                    assert_eq!(bits(&gw), bits(wt), "W, nq {nq} nz {nz} lane {lane}");
                    let (mut gv, mut gt) = (vec![0.0; nz * nq], vec![0.0; 6 * nz]);
                    done.unload(lane, &mut gv, &mut gt);
                    assert_eq!(bits(&gv), bits(v), "V, nq {nq} nz {nz} lane {lane}");
                    assert_eq!(bits(&gt), bits(t6), "T', nq {nq} nz {nz} lane {lane}");
                }
            }
        }
    }
}
