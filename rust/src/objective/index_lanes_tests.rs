//! The lanes' V, gradient and Hessian against the scalar [`index::value`], bit for bit, on both
//! lane arithmetics (its random grasps and forces also serve `syngrasp_tests.rs`).
use super::*;
use crate::grasp::Array2;
use crate::objective::index::BARRIER_K;
use crate::quasistatic::Kept;
use nalgebra::Vector3;

/// A small deterministic generator of values in (-1, 1).
pub(crate) struct Rng(pub(crate) u64);
impl Rng {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A grasp with `nc` random unit normals (only the normals and the bounds enter V).
pub(crate) fn grasp(rng: &mut Rng, nc: usize) -> Grasp {
    let normals = (0..nc).map(|_| Vector3::new(rng.next(), rng.next(), rng.next() + 2.0).normalize()).collect();
    let zero = |r, c| Array2::new(vec![0.0; r * c], r, c);
    Grasp {
        nc,
        nq: 1,
        nz: 1,
        points: vec![Vector3::zeros(); nc],
        normals,
        center: Vector3::zeros(),
        jacobian: zero(3 * nc, 1),
        synergy: zero(1, 1),
        kq: zero(1, 1),
        kz: zero(1, 1),
        kc: vec![1.0; nc],
        wrench: [0.0; 6],
        mu: 0.8,
        fmin: 1.0,
        fmax: 30.0,
    }
}

/// Random kept contacts (state 1, 2 or dropped) with forces of either barrier branch; contact
/// `zero` (when kept) has λ0 = 0 and E's rows 0, so its force is exactly zero (λ0 = −0.0 for a
/// state-2 contact: the sign its signum sees).
pub(crate) fn forces(rng: &mut Rng, nc: usize, r: usize, zero: usize) -> (Vec<Kept>, Vec<f64>, Vec<f64>, usize) {
    let stride = r + 2;
    let mut kept = Vec::new();
    let (mut lam0, mut e) = (Vec::new(), Vec::new());
    for contact in 0..nc {
        let state = [1u8, 2, 1, 3, 2][((rng.next() + 1.0) * 2.5) as usize % 5];
        if state == 3 {
            continue;
        }
        kept.push(Kept { contact, state, row: lam0.len() });
        for _ in 0..if state == 1 { 3 } else { 1 } {
            let z = contact == zero;
            lam0.push(if z {
                if state == 2 {
                    -0.0
                } else {
                    0.0
                }
            } else {
                25.0 * rng.next()
            });
            e.extend((0..stride).map(|_| if z { 0.0 } else { 8.0 * rng.next() }));
        }
    }
    (kept, lam0, e, stride)
}

pub(crate) fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The lanes' value at y on lane arithmetic O (with derivatives when `d`).
fn lanes_value<O: Ops, const R: usize>(il: &mut IndexLanes, grasp: &Grasp, map: &ForceMap<'_>, y: &[f64], d: bool) -> (f64, Vec<f64>, Vec<f64>) {
    let (mut g, mut h) = (vec![7.0; R], vec![7.0; R * R]);
    // SAFETY: Portable needs nothing; Avx is only passed when the CPU has it
    unsafe { il.terms::<O, R>(grasp, y, d) };
    let f = il.sum::<R>(map, d.then_some((&mut g[..], &mut h[..])));
    (f, g, h)
}

/// Which barrier branches the kept contacts' σ take at y: [σ1, σ2, σ3 of state 1, σ1, σ2 of
/// state 2] x [1/(2σ²), quadratic].
fn branches(gr: &Grasp, map: &ForceMap<'_>, y: &[f64], hits: &mut [[usize; 2]; 5]) {
    let cmu = (1.0 + gr.mu * gr.mu).sqrt();
    let mut hit = |k: usize, s: f64| hits[k][usize::from(s >= -BARRIER_K)] += 1;
    for kc in map.kept {
        let f = |row: usize| map.lam0[row] + (0..map.r).map(|a| map.e[row * map.stride + a] * y[a]).sum::<f64>();
        if kc.state == 1 {
            let l = Vector3::new(f(kc.row), f(kc.row + 1), f(kc.row + 2));
            let (ln, nr) = (l.dot(&gr.normals[kc.contact]), l.norm());
            hit(0, gr.fmin - ln);
            hit(1, nr - gr.fmax);
            hit(2, nr / cmu - ln);
        } else {
            let s = f(kc.row);
            hit(3, gr.fmin - s);
            hit(4, s.abs() - gr.fmax);
        }
    }
}

fn check<const R: usize>(seed: u64) {
    let mut rng = Rng(seed);
    let mut il = IndexLanes::new(16);
    let mut hits = [[0; 2]; 5];
    for case in 0..60 {
        // 16: every slot of the workspace filled (cases 53 and 59: every contact kept, in one state)
        let nc = [1, 3, 5, 9, 13, 16][case % 6];
        let gr = grasp(&mut rng, nc);
        let (mut kept, mut lam0, mut e, mut stride) = forces(&mut rng, nc, R, case % nc.max(2));
        if case == 53 {
            // 16 contacts all kept in state 1 (every group full), then all in state 2
            (kept, lam0, e, stride) = one_state(&mut rng, 16, R, 1);
        } else if case == 59 {
            (kept, lam0, e, stride) = one_state(&mut rng, 16, R, 2);
        }
        let map = ForceMap { kept: &kept, lam0: &lam0, e: &e, stride, r: R, m: lam0.len() };
        il.prepare(&gr, &map);
        assert_eq!(il.r, R);
        for _ in 0..4 {
            let y: Vec<f64> = (0..R).map(|_| 3.0 * rng.next()).collect();
            branches(&gr, &map, &y, &mut hits);
            let (mut g, mut h) = (vec![0.0; R], vec![0.0; R * R]);
            let f = index::value(&gr, &map, &y, Some((&mut g, &mut h)));
            let want = (f.to_bits(), bits(&g), bits(&h));
            let mut got = vec![lanes_value::<Portable, R>(&mut il, &gr, &map, &y, true)];
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx") {
                got.push(lanes_value::<Avx, R>(&mut il, &gr, &map, &y, true));
            }
            for (f2, g2, h2) in got {
                assert_eq!((f2.to_bits(), bits(&g2), bits(&h2)), want, "r {R} case {case}");
            }
            let (mut g3, mut h3) = (vec![0.0; R], vec![0.0; R * R]);
            assert_eq!(il.value(&gr, &map, &y, Some((&mut g3, &mut h3))).to_bits(), want.0);
            assert_eq!((bits(&g3), bits(&h3)), (want.1.clone(), want.2.clone()));
            assert_eq!(il.value(&gr, &map, &y, None).to_bits(), index::value(&gr, &map, &y, None).to_bits());
        }
    }
    // every σ took both of the barrier's branches somewhere
    assert!(hits.iter().all(|h| h[0] > 0 && h[1] > 0), "r {R}: branch hits {hits:?}");
}

/// `nc` contacts, every one kept in `state`, forces of either barrier branch.
fn one_state(rng: &mut Rng, nc: usize, r: usize, state: u8) -> (Vec<Kept>, Vec<f64>, Vec<f64>, usize) {
    let stride = r + 1;
    let rows = if state == 1 { 3 } else { 1 };
    let kept = (0..nc).map(|contact| Kept { contact, state, row: rows * contact }).collect();
    let lam0 = (0..rows * nc).map(|_| 25.0 * rng.next()).collect();
    let e = (0..rows * nc * stride).map(|_| 8.0 * rng.next()).collect();
    (kept, lam0, e, stride)
}

#[test]
fn lanes_match_the_scalar_index_bit_for_bit() {
    check::<1>(1);
    check::<2>(2);
    check::<3>(3);
    check::<4>(4);
}

#[test]
fn other_r_and_too_many_contacts_go_to_the_scalar_code() {
    let mut rng = Rng(9);
    let gr = grasp(&mut rng, 9);
    for (r, room) in [(5, 9), (2, 4), (2, 9)] {
        let (kept, lam0, e, stride) = forces(&mut rng, 9, r, 99);
        let map = ForceMap { kept: &kept, lam0: &lam0, e: &e, stride, r, m: lam0.len() };
        let mut il = IndexLanes::new(room);
        il.prepare(&gr, &map);
        assert_eq!(il.r, if r <= MAX_R && kept.len() <= il.nc() { r } else { 0 });
        let y: Vec<f64> = (0..r).map(|_| rng.next()).collect();
        assert_eq!(il.value(&gr, &map, &y, None).to_bits(), index::value(&gr, &map, &y, None).to_bits());
        let (mut g, mut h, mut g2, mut h2) = (vec![0.0; r], vec![0.0; r * r], vec![0.0; r], vec![0.0; r * r]);
        let f = il.value(&gr, &map, &y, Some((&mut g, &mut h)));
        assert_eq!(f.to_bits(), index::value(&gr, &map, &y, Some((&mut g2, &mut h2))).to_bits());
        assert_eq!((bits(&g), bits(&h)), (bits(&g2), bits(&h2)), "r {r}");
    }
}
