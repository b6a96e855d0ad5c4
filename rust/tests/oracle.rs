//! Independent oracles for the quasistatic maps (SPEC §3) and the SynGrasp index (SPEC §4a).
//!
//! The maps are computed here the slow, obvious way: `Gc`, `Jc` and `Kc` assembled as dense
//! nalgebra matrices from SPEC §3's definitions, `A⁻¹`, `(Uq + Kq)⁻¹`, `(Z + Kz)⁻¹` by dense
//! inversion, the rank of P by SVD; the index is written out from SPEC §4a's formulas. The core
//! (prefix sums, Cholesky factors, pivoted Gram–Schmidt, Newton on the exact derivatives,
//! Clarabel's conic form) is compared with them on random grasps (every Kq / Kz / Kc kind,
//! with and without an external wrench, r = 0…5 internal-force directions) and on the Vizzy
//! grasp of `common`, for every combination of states, in both state-2 frames. The tolerances
//! are the measured agreement times a safety factor, far below the 0.5 % a wrong term gives.

mod common;

use common::{six_contacts, vizzy_parts};
use nalgebra::{DMatrix, DVector, SymmetricEigen, Vector3};
use pgr::grasp::{Array2, Grasp, GraspParts};
use pgr::objective::index::{barrier, value, value_at, BARRIER_K};
use pgr::objective::syngrasp::{self, MinimiserSettings, NewtonSettings, NewtonWorkspace};
use pgr::objective::Quality;
use pgr::quasistatic::{ForceMap, Forces, GraspTerms, StateTwoFrame, Workspace};

/// A small deterministic generator (xorshift64*), so that the fixtures need no RNG crate API.
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// uniform in [a, b)
    fn in_(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    fn unit(&mut self) -> Vector3<f64> {
        loop {
            let v = Vector3::new(self.in_(-1.0, 1.0), self.in_(-1.0, 1.0), self.in_(-1.0, 1.0));
            if v.norm() > 0.2 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }
    /// An SPD n x n matrix (row-major): diagonal in [0.5, 2] when `diagonal`, else `D + 0.3 BBᵀ/n`.
    fn spd(&mut self, n: usize, diagonal: bool) -> Array2 {
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = self.in_(0.5, 2.0);
        }
        if !diagonal {
            let b: Vec<f64> = (0..n * n).map(|_| self.in_(-1.0, 1.0)).collect();
            for i in 0..n {
                for j in 0..n {
                    a[i * n + j] += 0.3 * (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum::<f64>() / n as f64;
                }
            }
        }
        Array2::new(a, n, n)
    }
}

#[derive(Clone, Copy)]
enum Stiff {
    Identity,
    Diagonal,
    Full,
}

/// A random grasp: nc contacts on a sphere of radius 30 around a random centre, normals inward
/// tilted by up to ~25°, a random Jacobian (entries in mm) and synergy matrix, random contact
/// stiffnesses; Kq and Kz of the given kind; a random wrench (N, N·mm) when `wrench`.
fn random_grasp(seed: u64, nc: usize, nq: usize, nz: usize, kq: Stiff, kz: Stiff, wrench: bool) -> Grasp {
    let mut r = Gen(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let c = Vector3::new(r.in_(-50.0, 50.0), r.in_(-50.0, 50.0), r.in_(0.0, 100.0));
    let (mut pts, mut nrm) = (vec![], vec![]);
    for _ in 0..nc {
        let d = r.unit();
        let n = (-d + 0.45 * r.unit()).normalize();
        pts.extend((c + 30.0 * d).iter());
        nrm.extend(n.iter());
    }
    let jac: Vec<f64> = (0..3 * nc * nq).map(|_| r.in_(-40.0, 40.0)).collect();
    let syn: Vec<f64> = (0..nq * nz).map(|_| r.in_(-1.0, 1.0)).collect();
    let mut stiff = |n: usize, k: Stiff| match k {
        Stiff::Identity => None,
        Stiff::Diagonal => Some(r.spd(n, true)),
        Stiff::Full => Some(r.spd(n, false)),
    };
    let (kq, kz) = (stiff(nq, kq), stiff(nz, kz));
    let kc: Vec<f64> = (0..nc).map(|_| r.in_(0.5, 2.0)).collect();
    let w = wrench.then(|| (0..6).map(|i| if i < 3 { r.in_(-5.0, 5.0) } else { r.in_(-100.0, 100.0) }).collect());
    let parts = GraspParts {
        points: Array2::new(pts, nc, 3),
        normals: Array2::new(nrm, nc, 3),
        center: c.iter().copied().collect(),
        jacobian: Array2::new(jac, 3 * nc, nq),
        synergy: Array2::new(syn, nq, nz),
        kq,
        kz,
        kc: Some(kc),
        wrench: w,
        mu: r.in_(0.4, 1.2),
        fmin: 1.0,
        fmax: 30.0,
    };
    Grasp::new(parts).unwrap().0
}

/// The grasps every oracle runs on: random ones covering r up to 5 and every stiffness kind,
/// the Vizzy six-contact grasp, and the Vizzy grasp with a wrench and non-unit Kc.
fn fixtures() -> Vec<(String, Grasp)> {
    let mut v = vec![
        ("random nz=1".to_string(), random_grasp(1, 5, 7, 1, Stiff::Diagonal, Stiff::Identity, true)),
        ("random nz=2".to_string(), random_grasp(2, 5, 7, 2, Stiff::Full, Stiff::Full, false)),
        ("random nz=3".to_string(), random_grasp(3, 5, 7, 3, Stiff::Identity, Stiff::Diagonal, true)),
        ("random nz=4".to_string(), random_grasp(4, 5, 8, 4, Stiff::Full, Stiff::Diagonal, true)),
        ("random nz=5".to_string(), random_grasp(5, 5, 8, 5, Stiff::Diagonal, Stiff::Full, false)),
        ("vizzy".to_string(), six_contacts()),
    ];
    let mut p = vizzy_parts(&[(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (1, 2, 0.4), (2, 2, 0.5), (4, 3, 0.5)]);
    p.wrench = Some(vec![0.8, -1.5, 2.0, 20.0, -35.0, 10.0]);
    p.kc = Some(vec![1.0, 0.7, 1.3, 0.9, 1.6, 0.5]);
    v.push(("vizzy with a wrench".to_string(), Grasp::new(p).unwrap().0));
    v
}

/// Every combination of nc states, in the reference (odometer) order.
fn combinations(nc: usize) -> Vec<Vec<u8>> {
    let mut out = vec![];
    let mut s = vec![1u8; nc];
    loop {
        out.push(s.clone());
        let mut i = nc;
        loop {
            if i == 0 {
                return out;
            }
            i -= 1;
            if s[i] < 3 {
                s[i] += 1;
                break;
            }
            s[i] = 1;
        }
    }
}

/// The state-2 direction of contact i.
fn kept_direction(g: &Grasp, frame: StateTwoFrame, i: usize) -> Vector3<f64> {
    match frame {
        StateTwoFrame::Normal => g.normals[i],
        StateTwoFrame::SyngraspZ => Vector3::z(),
    }
}

/// SPEC §3 for one combination, dense.
struct Maps {
    /// (contact, state) of the kept contacts, in index order
    kept: Vec<(usize, u8)>,
    /// smallest eigenvalue of the unit-diagonal A (the core's scale-free rank test, SPEC §3
    /// step 4); None when m < 6
    lambda_min: Option<f64>,
    /// σ_min / σ_max of Kc^½ Gcᵀ itself (no row scaling)
    plain_rank_ratio: f64,
    /// the following are computed only when admissible
    lam0: DVector<f64>,
    p: DMatrix<f64>,
    /// singular values of P and the rank tolerance 1e-9 ||Kc Jc X S Y||_F
    sv: Vec<f64>,
    tol: f64,
}

fn maps(g: &Grasp, frame: StateTwoFrame, states: &[u8]) -> Maps {
    let (nq, nz) = (g.nq, g.nz);
    let kept: Vec<(usize, u8)> = states.iter().enumerate().filter(|(_, &s)| s != 3).map(|(i, &s)| (i, s)).collect();
    let m: usize = kept.iter().map(|&(_, s)| if s == 1 { 3 } else { 1 }).sum();
    let none = Maps { kept: kept.clone(), lambda_min: None, plain_rank_ratio: 0.0, lam0: DVector::zeros(0), p: DMatrix::zeros(0, 0), sv: vec![], tol: 0.0 };
    if m < 6 {
        return none;
    }
    // Σ as explicit columns: Gc = G Σ, Jc = Σᵀ J
    let (mut gc, mut jc, mut kc) = (DMatrix::zeros(6, m), DMatrix::zeros(m, nq), DVector::zeros(m));
    let mut col = 0;
    for &(i, s) in &kept {
        let d = g.points[i] - g.center;
        #[rustfmt::skip]
        let gi = DMatrix::from_row_slice(6, 3, &[
            1.0, 0.0, 0.0,
            0.0, 1.0, 0.0,
            0.0, 0.0, 1.0,
            0.0, -d.z, d.y,
            d.z, 0.0, -d.x,
            -d.y, d.x, 0.0,
        ]);
        let ji = DMatrix::from_fn(3, nq, |a, q| g.jacobian.at(3 * i + a, q));
        let sel: Vec<Vector3<f64>> = if s == 1 { vec![Vector3::x(), Vector3::y(), Vector3::z()] } else { vec![kept_direction(g, frame, i)] };
        for v in sel {
            let v = DVector::from_column_slice(v.as_slice());
            gc.set_column(col, &(&gi * &v));
            jc.set_row(col, &(v.transpose() * &ji));
            kc[col] = g.kc[i];
            col += 1;
        }
    }
    let kcm = DMatrix::from_diagonal(&kc);
    let a = &gc * &kcm * gc.transpose();
    let dinv = DMatrix::from_fn(6, 6, |i, j| if i == j { 1.0 / a[(i, i)].sqrt() } else { 0.0 });
    let lambda_min = SymmetricEigen::new(&dinv * &a * &dinv).eigenvalues.min();
    let b_sv = singular_values(DMatrix::from_diagonal(&kc.map(f64::sqrt)) * gc.transpose());
    let plain = b_sv.iter().copied().fold(f64::INFINITY, f64::min) / b_sv.iter().copied().fold(0.0, f64::max);
    let mut out = Maps { lambda_min: Some(lambda_min), plain_rank_ratio: plain, ..none };
    if lambda_min < 1e-10 || plain < 1e-12 {
        return out;
    }
    // the K-weighted projection through an orthonormal basis: with B = Kc^½ Gcᵀ = Q R
    // (Householder), (I − GK+ Gc) Kc = Kc^½ (I − Q Qᵀ) Kc^½ and GK+ = Kc^½ Q R⁻ᵀ
    let ks = DMatrix::from_diagonal(&kc.map(f64::sqrt));
    let qr = (&ks * gc.transpose()).qr();
    let (u, rt) = (qr.q(), qr.r().transpose());
    let gkp = &ks * &u * rt.try_inverse().unwrap();
    let pq = &ks * (DMatrix::identity(m, m) - &u * u.transpose()) * &ks * &jc;
    let uq = jc.transpose() * &pq;
    let kq = DMatrix::from_row_slice(nq, nq, &g.kq.data);
    let kz = DMatrix::from_row_slice(nz, nz, &g.kz.data);
    let s = DMatrix::from_row_slice(nq, nz, &g.synergy.data);
    let x = (&uq + &kq).try_inverse().unwrap() * &kq;
    let z = s.transpose() * &uq * &x * &s;
    let y = (&z + &kz).try_inverse().unwrap() * &kz;
    out.p = &pq * &x * &s * &y;
    out.tol = 1e-9 * (&kcm * &jc * &x * &s * &y).norm();
    out.sv = singular_values(out.p.clone());
    out.lam0 = -&gkp * DVector::from_column_slice(&g.wrench);
    out
}

/// Singular values by one-sided Jacobi rotations (Hestenes), to full relative accuracy
/// (nalgebra's `svd` reconstructs some of these 13 x 6 matrices only to ~1e-4).
fn singular_values(mut a: DMatrix<f64>) -> Vec<f64> {
    let n = a.ncols();
    for _sweep in 0..60 {
        let mut rotated = false;
        for i in 0..n {
            for j in i + 1..n {
                let (al, be, ga) = (a.column(i).norm_squared(), a.column(j).norm_squared(), a.column(i).dot(&a.column(j)));
                if ga == 0.0 || ga.abs() <= 1e-16 * (al * be).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (be - al) / (2.0 * ga);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                let (ci, cj) = (a.column(i).clone_owned(), a.column(j).clone_owned());
                a.set_column(i, &(&ci * c - &cj * s));
                a.set_column(j, &(&ci * s + &cj * c));
            }
        }
        if !rotated {
            break;
        }
    }
    (0..n).map(|c| a.column(c).norm()).collect()
}

/// E of the core's map as a dense m x r matrix.
fn basis(map: &ForceMap<'_>) -> DMatrix<f64> {
    DMatrix::from_fn(map.m, map.r, |i, c| map.e(i, c))
}

/// φ of SPEC §4a, written out.
fn phi(s: f64) -> f64 {
    let k = 0.001;
    if s < -k {
        1.0 / (2.0 * s * s)
    } else {
        3.0 / (2.0 * k.powi(4)) * s * s + 4.0 / k.powi(3) * s + 3.0 / (k * k)
    }
}

/// `(Σ φ(σ), max σ)` of SPEC §4 at the contact forces λ (rows as in the oracle's kept list).
fn index_of(g: &Grasp, kept: &[(usize, u8)], lam: &DVector<f64>) -> (f64, f64) {
    let cmu = (1.0 + g.mu * g.mu).sqrt();
    let (mut v, mut smax, mut row) = (0.0, f64::NEG_INFINITY, 0);
    for &(i, s) in kept {
        let sig: Vec<f64> = if s == 1 {
            let l = Vector3::new(lam[row], lam[row + 1], lam[row + 2]);
            row += 3;
            vec![g.fmin - l.dot(&g.normals[i]), l.norm() - g.fmax, l.norm() / cmu - l.dot(&g.normals[i])]
        } else {
            let f = lam[row];
            row += 1;
            vec![g.fmin - f, f.abs() - g.fmax]
        };
        for x in sig {
            v += phi(x);
            smax = smax.max(x);
        }
    }
    (v, smax)
}

/// The index at y through the core's λ0 and E (whose range is checked against the oracle's).
fn index_at(g: &Grasp, kept: &[(usize, u8)], map: &ForceMap<'_>, y: &DVector<f64>) -> (f64, f64) {
    let lam = DVector::from_column_slice(map.lam0) + basis(map) * y;
    index_of(g, kept, &lam)
}

/// Visit every combination of every fixture, in both frames, with one workspace per grasp and
/// frame reused in enumeration order (so the prefix sums are reused), calling `f` with the
/// oracle's maps and the core's result for every admissible one.
fn each_admissible(mut f: impl FnMut(&str, &Grasp, &[u8], &Maps, &ForceMap<'_>)) -> usize {
    let (mut seen, mut skipped, mut noise_rank) = (0, 0, 0);
    for (name, g) in fixtures() {
        for frame in StateTwoFrame::ALL {
            let terms = GraspTerms::new(&g, frame);
            let mut ws = Workspace::new(&terms);
            for states in combinations(g.nc) {
                let o = maps(&g, frame, &states);
                let core = ws.forces(&terms, &states);
                let ctx = format!("{} {:?} {:?}", name, frame, states);
                match o.lambda_min {
                    // Gc of rank < 6 whose deficient rows are rounding noise (e.g. state-2
                    // normals through the centre: no torque row at all); the row scaling makes
                    // them look full rank. Known discrepancy, see
                    // `a_gc_whose_torque_rows_are_rounding_noise_is_inadmissible`.
                    Some(l) if l >= 1e-14 && o.plain_rank_ratio < 1e-12 => noise_rank += 1,
                    None => assert_eq!(core, Forces::Inadmissible, "{}: fewer than 6 components", ctx),
                    Some(l) if l < 1e-14 => assert_eq!(core, Forces::Inadmissible, "{}: singular Gc, λmin {:e}", ctx, l),
                    Some(l) if l > 1e-11 && l < 1e-9 => assert_eq!(core, Forces::Undetermined, "{}: not determined, λmin {:e}", ctx, l),
                    Some(l) if l > 1e-7 => {
                        assert_eq!(core, Forces::Ready, "{}: rank 6, λmin {:e}", ctx, l);
                        // the numbers are compared where the oracle's own rounding is small
                        if l > 1e-6 {
                            f(&ctx, &g, &states, &o, &ws.force_map());
                            seen += 1;
                        }
                    }
                    Some(_) => skipped += 1,
                }
            }
        }
    }
    // combinations at the rank threshold are left to the core's rule; the fixtures have few
    assert!(skipped <= 20, "{} combinations near the rank threshold", skipped);
    assert!(noise_rank <= 10, "{} combinations with a Gc of rank < 6 from rounding noise", noise_rank);
    seen
}

/// SPEC §3 steps 4–5: the admissibility decision, the kept rows, λ0 = −GK+ w, E orthonormal
/// with the rank of P above the scaled tolerance, and range(P) inside range(E).
#[test]
fn the_maps_are_the_specs_dense_formulas() {
    let (mut ranks, mut with_wrench) = ([0usize; 6], 0);
    let n = each_admissible(|ctx, g, _states, o, map| {
        // kept contacts and their rows
        let mut row = 0;
        assert_eq!(map.kept.len(), o.kept.len(), "{}", ctx);
        for (k, &(i, s)) in map.kept.iter().zip(&o.kept) {
            assert_eq!((k.contact, k.state, k.row), (i, s, row), "{}", ctx);
            row += if s == 1 { 3 } else { 1 };
        }
        assert_eq!(map.m, row, "{}", ctx);
        // λ0
        let lam0 = DVector::from_column_slice(map.lam0);
        let scale = o.lam0.norm().max(1e-300);
        assert!(
            (&lam0 - &o.lam0).norm() <= 1e-9 * scale,
            "{}: λ0 off by {:e} (relative), λmin {:e}",
            ctx,
            (&lam0 - &o.lam0).norm() / scale,
            o.lambda_min.unwrap()
        );
        if o.lam0.norm() > 0.0 {
            with_wrench += 1;
        }
        // the rank: no singular value of P near the tolerance in these fixtures
        let below = o.sv.iter().filter(|&&s| s <= o.tol).fold(0.0f64, |a, &s| a.max(s / o.tol));
        let above = o.sv.iter().filter(|&&s| s > o.tol).fold(f64::INFINITY, |a, &s| a.min(s / o.tol));
        assert!(below < 1e-3 && above > 30.0, "{}: σ(P) {:?} near the tolerance {:e}", ctx, o.sv, o.tol);
        let r = o.sv.iter().filter(|&&s| s > o.tol).count();
        assert_eq!(map.r, r, "{}: rank of P (σ {:?}, tol {:e})", ctx, o.sv, o.tol);
        ranks[r] += 1;
        let e = basis(map);
        assert!((e.transpose() * &e - DMatrix::identity(r, r)).norm() <= 1e-12, "{}: EᵀE", ctx);
        // range(P) ⊂ range(E) (what E drops is at most the tolerance per column)
        let off = &o.p - &e * (e.transpose() * &o.p);
        assert!(off.norm() <= 1e-9 * o.p.norm() + o.tol * (g.nz as f64).sqrt(), "{}: |(I − EEᵀ)P| {:e}, |P| {:e}", ctx, off.norm(), o.p.norm());
    });
    // the fixtures reach every case the core distinguishes
    assert!(n > 1500, "{} admissible combinations", n);
    assert!(ranks.iter().all(|&c| c > 0), "combinations per rank r = 0..5: {:?}", ranks);
    assert!(with_wrench > 500, "{}", with_wrench);
}

/// φ of SPEC §4a and its derivatives, on both branches and at the switch −k.
#[test]
fn the_barrier_is_the_specs() {
    let k = 0.001;
    assert_eq!(BARRIER_K, k);
    for s in [-10.0, -1.0, -0.05, -0.0011, -0.001000001, -0.001, -0.0009, -1e-4, 0.0, 3e-4, 0.5, 3.0] {
        let (f, d, dd) = barrier(s);
        let (fe, de, dde) = if s < -k {
            (1.0 / (2.0 * s * s), -1.0 / (s * s * s), 3.0 / (s * s * s * s))
        } else {
            let (a, b) = (3.0 / (2.0 * k.powi(4)), 4.0 / k.powi(3));
            (a * s * s + b * s + 3.0 / (k * k), 2.0 * a * s + b, 2.0 * a)
        };
        for (x, e) in [(f, fe), (d, de), (dd, dde)] {
            assert!((x - e).abs() <= 1e-12 * e.abs(), "φ({}) = {:?}, expected {:?}", s, (f, d, dd), (fe, de, dde));
        }
        assert!(f > 0.0 && d > 0.0 && dd > 0.0, "φ is positive, increasing and convex at {}", s);
    }
}

/// `index::value` is Σφ(σ) of SPEC §4 and its gradient and Hessian are V's (central differences
/// of the written-out index for g, of the core's checked g for H), at points on both branches;
/// `value_at` gives max σ.
#[test]
fn the_index_value_gradient_and_hessian_are_vs() {
    let mut rng = Gen(77);
    let (mut points, mut quadratic, mut barrier_only) = (0, 0, 0);
    let mut nws = NewtonWorkspace::new(5, 32);
    each_admissible(|ctx, g, _states, o, map| {
        let r = map.r;
        // around the minimiser (where every σ may be below −k) and at random points
        let _ = syngrasp::newton(g, map, &mut nws, &NewtonSettings::default());
        let ymin = DVector::from_column_slice(&nws.y[..r]);
        for (centre, scale) in [(true, 0.0), (true, 0.05), (false, 0.3), (false, 3.0), (false, 20.0)] {
            let y = DVector::from_fn(r, |i, _| if centre { ymin[i] } else { 0.0 } + rng.in_(-scale, scale));
            let (v, smax) = index_at(g, &o.kept, map, &y);
            let core = value(g, map, y.as_slice(), None);
            assert!((core - v).abs() <= 1e-12 * v, "{}: V {} vs {}", ctx, core, v);
            let (cv, cs) = value_at(g, map, y.as_slice());
            assert!(cv == core && (cs - smax).abs() <= 1e-12 * (1.0 + smax.abs()), "{}: value_at {:?} vs ({}, {})", ctx, (cv, cs), v, smax);
            if smax > -BARRIER_K {
                quadratic += 1
            } else {
                barrier_only += 1
            }
            if r == 0 {
                continue;
            }
            let (mut gr, mut h) = (vec![0.0; r], vec![0.0; r * r]);
            let vd = value(g, map, y.as_slice(), Some((&mut gr, &mut h)));
            assert_eq!(vd.to_bits(), core.to_bits(), "{}: the same value with derivatives", ctx);
            let step = 1e-7 * (1.0 + y.amax());
            let fd = |a: usize, f: &dyn Fn(&DVector<f64>) -> DVector<f64>| {
                let (mut yp, mut ym) = (y.clone(), y.clone());
                yp[a] += step;
                ym[a] -= step;
                (f(&yp) - f(&ym)) / (2.0 * step)
            };
            let gnorm = gr.iter().map(|x| x * x).sum::<f64>().sqrt();
            let hnorm = h.iter().map(|x| x * x).sum::<f64>().sqrt();
            for a in 0..r {
                let ga = fd(a, &|yy| DVector::from_element(1, index_at(g, &o.kept, map, yy).0))[0];
                assert!((ga - gr[a]).abs() <= 1e-6 * (gnorm + v), "{}: ∂V/∂y{} {} vs central difference {}", ctx, a, gr[a], ga);
                let ha = fd(a, &|yy| {
                    let mut gg = vec![0.0; r];
                    let mut hh = vec![0.0; r * r];
                    value(g, map, yy.as_slice(), Some((&mut gg, &mut hh)));
                    DVector::from_vec(gg)
                });
                for b in 0..r {
                    assert!((ha[b] - h[b * r + a]).abs() <= 1e-5 * (hnorm + v), "{}: H[{}][{}] {} vs {}", ctx, b, a, h[b * r + a], ha[b]);
                }
            }
            points += 1;
        }
    });
    assert!(points > 5000 && quadratic > 1000 && barrier_only > 300, "{} points, {} with the quadratic branch, {} without", points, quadratic, barrier_only);
}

/// Newton's y* (left in the workspace) is the minimiser of the written-out index: the quality is
/// nk / V(y*), and no step from y* along ±axes or random directions, at any of four lengths,
/// lowers V. No combination of these fixtures fails. Both with the expanded steps of the damped
/// phase (the default) and without them.
#[test]
fn newton_finds_the_minimum_of_the_index() {
    let mut rng = Gen(99);
    let mut nws = NewtonWorkspace::new(5, 32);
    let (mut solved, mut above_one) = (0, 0);
    // with the expanded steps of the damped phase (default) and without them
    let plain = NewtonSettings { max_expansions: 0, ..NewtonSettings::default() };
    for st in [NewtonSettings::default(), plain] {
        each_admissible(|ctx, g, _states, o, map| {
            let q = match syngrasp::newton(g, map, &mut nws, &st) {
                Quality::Value(q) => q,
                Quality::Failed => panic!("{}: Newton failed", ctx),
            };
            let r = map.r;
            let y = DVector::from_column_slice(&nws.y[..r]);
            let (v, _) = index_at(g, &o.kept, map, &y);
            let nk = o.kept.len() as f64;
            assert!((q - nk / v).abs() <= 1e-9 * q, "{}: quality {} vs nk / V(y*) {}", ctx, q, nk / v);
            let mut dirs: Vec<DVector<f64>> = (0..r).flat_map(|a| [1.0, -1.0].map(|s| DVector::from_fn(r, |i, _| if i == a { s } else { 0.0 }))).collect();
            for _ in 0..2 * r {
                let d = DVector::from_fn(r, |_, _| rng.in_(-1.0, 1.0));
                dirs.push(d.normalize());
            }
            for d in &dirs {
                for h in [1e-4, 1e-2, 1.0, 10.0] {
                    let (vt, _) = index_at(g, &o.kept, map, &(&y + d * h));
                    assert!(vt >= v * (1.0 - 1e-7), "{}: V(y* + {} d) = {} < V(y*) = {} (d = {})", ctx, h, vt, v, d);
                }
            }
            solved += 1;
            if q > 1.0 {
                above_one += 1;
            }
        });
    }
    assert!(solved > 3000 && above_one > 40, "{} solved, {} above 1", solved, above_one);
}

/// The conic form (Clarabel) gives Newton's minimum whenever that minimum has every σ ≤ −k
/// (there it is exact, and it must be the one used: it leaves the Newton workspace untouched),
/// and hands every combination whose minimum has a σ above −k to Newton (the same bits).
#[test]
fn the_conic_form_is_newtons_minimum() {
    let (mut conic_used, mut handed_over, mut declined) = (0, 0, 0);
    let mut worst: f64 = 0.0;
    let st = MinimiserSettings::default();
    let mut nws = NewtonWorkspace::new(5, 32);
    each_admissible(|ctx, g, _states, o, map| {
        let Quality::Value(qn) = syngrasp::newton(g, map, &mut nws, &st.newton) else { panic!("{}", ctx) };
        let (_, smax) = index_at(g, &o.kept, map, &DVector::from_column_slice(&nws.y[..map.r]));
        nws.y.iter_mut().for_each(|x| *x = f64::NAN);
        let Quality::Value(qc) = syngrasp::conic(g, map, &mut nws, &st) else { panic!("{}: conic failed", ctx) };
        if map.r > 0 && nws.y.iter().all(|x| x.is_nan()) {
            // Clarabel's answer: V at its point is at least the minimum, and within its
            // tolerance of it
            assert!(smax <= 0.0, "{}: the conic form answered for a minimum with max σ {:e}", ctx, smax);
            assert!(qc <= qn * (1.0 + 1e-9) && qc >= qn * (1.0 - 1e-5), "{}: conic {} vs Newton {}", ctx, qc, qn);
            worst = worst.max(1.0 - qc / qn);
            conic_used += 1;
        } else {
            assert_eq!(qc.to_bits(), qn.to_bits(), "{}: handed to Newton: Newton's {} expected, got {}", ctx, qn, qc);
            if smax <= -2.0 * BARRIER_K && map.r > 0 {
                declined += 1;
            }
            if smax > 0.0 {
                handed_over += 1;
            }
        }
    });
    assert!(conic_used > 100 && handed_over > 100, "{} by Clarabel, {} handed to Newton", conic_used, handed_over);
    assert!(declined * 10 <= conic_used, "Clarabel declined {} of the {} strictly feasible minima", declined, declined + conic_used);
    eprintln!("conic vs Newton: worst relative shortfall {:e}; {} by Clarabel, {} declined, {} handed over", worst, conic_used, declined, handed_over);
}

/// `--compat syngrasp` selects world z (SPEC §3 step 2's quirk), no compat the normal; the
/// front end's vocabulary names them `syngrasp` and `none`.
#[test]
fn the_state_two_frames_are_the_compat_options() {
    assert_eq!(StateTwoFrame::from_compat(true), StateTwoFrame::SyngraspZ);
    assert_eq!(StateTwoFrame::from_compat(false), StateTwoFrame::Normal);
    assert_eq!(StateTwoFrame::ALL.map(|f| f.compat_name()), ["none", "syngrasp"]);
}

/// SPEC §3 step 4: a combination is admissible only if Gc has rank 6. With every contact of the
/// Vizzy fixture in state 2, the kept directions are the normals, which point at the object
/// centre: `skew(p_i − o) n_i = 0`, so Gc has no torque row (rank 3; its torque rows are
/// rounding noise, ~1e-15 of the force rows). The unit-diagonal scaling of the rank test would
/// blow that noise up to unit rows; the test first refuses rows at rounding level
/// (`NOISE_ROW_TOL`), so the combination is inadmissible (found by this test, fixed in
/// `quasistatic/range.rs`). The rank of Gc does not depend on the stiffness: the same holds
/// with every Kc scaled by 1e-6 or 1e6 (the noise test is relative to A's largest diagonal
/// entry), and the all-state-1 combination stays admissible.
#[test]
fn a_gc_whose_torque_rows_are_rounding_noise_is_inadmissible() {
    let six = [(1, 3, 0.5), (2, 3, 0.6), (3, 3, 0.5), (1, 2, 0.4), (2, 2, 0.5), (4, 3, 0.5)];
    for scale in [1.0, 1e-6, 1e6] {
        let g = Grasp::new(GraspParts { kc: Some(vec![scale; 6]), ..vizzy_parts(&six) }).unwrap().0;
        let states = [2u8; 6];
        let o = maps(&g, StateTwoFrame::Normal, &states);
        assert!(o.plain_rank_ratio < 1e-12, "Gc is rank-deficient: σ ratio {:e}", o.plain_rank_ratio);
        let terms = GraspTerms::new(&g, StateTwoFrame::Normal);
        let mut ws = Workspace::new(&terms);
        let core = ws.forces(&terms, &states);
        if core == Forces::Ready {
            let mut nws = NewtonWorkspace::new(g.nz, g.nc);
            let q = syngrasp::newton(&g, &ws.force_map(), &mut nws, &NewtonSettings::default());
            panic!("Kc x {}: admitted (λmin of the unit-diagonal A {:e}); r = {}, quality {:?}", scale, o.lambda_min.unwrap(), ws.force_map().r, q);
        }
        assert_eq!(ws.forces(&terms, &[1u8; 6]), Forces::Ready, "Kc x {}: all state 1", scale);
    }
}

/// Newton stopped by its iteration limit (SPEC §4a's minimum not reached): on a strictly
/// feasible combination (its minimum has every σ < −2k) that is a numerical failure; where the
/// minimum has a σ above 0 (the barrier's quadratic branch, quality below ~1e-6), the value
/// reached is kept.
#[test]
fn an_unconverged_newton_fails_only_where_the_index_is_smooth() {
    let mut nws = NewtonWorkspace::new(5, 32);
    let one = NewtonSettings { max_iter: 1, ..NewtonSettings::default() };
    let (mut failed_feasible, mut kept_infeasible) = (0, 0);
    each_admissible(|ctx, g, _states, o, map| {
        if map.r == 0 {
            return;
        }
        let Quality::Value(q) = syngrasp::newton(g, map, &mut nws, &NewtonSettings::default()) else { panic!("{}", ctx) };
        let (_, smax) = index_at(g, &o.kept, map, &DVector::from_column_slice(&nws.y[..map.r]));
        let cut = syngrasp::newton(g, map, &mut nws, &one);
        if smax < -2.0 * BARRIER_K && cut == Quality::Failed {
            failed_feasible += 1;
        }
        if smax > 0.0 {
            match cut {
                Quality::Value(qc) => assert!(qc > 0.0 && qc <= q * (1.0 + 1e-9), "{}: {} after one iteration, {} at the minimum", ctx, qc, q),
                Quality::Failed => panic!("{}: one iteration on the quadratic branch failed", ctx),
            }
            kept_infeasible += 1;
        }
    });
    assert!(failed_feasible > 100 && kept_infeasible > 100, "{} feasible failed, {} infeasible kept", failed_feasible, kept_infeasible);
}
