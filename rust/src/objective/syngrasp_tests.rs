//! Newton's copies for r = 1–4 (loops unrolled, the start's sums on the stack) against its
//! general copy (r read at run time, the sums in the workspace), bit for bit.
use super::*;
use crate::objective::index_lanes::tests::{bits, forces, grasp, Rng};

fn check<const R: usize>(seed: u64) {
    let mut rng = Rng(seed);
    let st = NewtonSettings::default();
    let (mut copy, mut general) = (NewtonWorkspace::new(R, 16), NewtonWorkspace::new(R, 16));
    let mut values = 0;
    for case in 0..60 {
        let nc = [2, 4, 6, 9, 13, 16][case % 6];
        let gr = grasp(&mut rng, nc);
        let (kept, lam0, e, stride) = forces(&mut rng, nc, R, usize::MAX);
        let map = ForceMap { kept: &kept, lam0: &lam0, e: &e, stride, r: R, m: lam0.len() };
        let want = newton_r::<0>(&gr, &map, &mut general, &st);
        let got = newton(&gr, &map, &mut copy, &st);
        match (got, want) {
            (Quality::Value(a), Quality::Value(b)) => {
                assert_eq!(a.to_bits(), b.to_bits(), "r {R} case {case}: {a} vs {b}");
                values += 1;
            }
            (Quality::Failed, Quality::Failed) => {}
            (a, b) => panic!("r {R} case {case}: {a:?} vs {b:?}"),
        }
        assert_eq!(bits(&copy.y[..R]), bits(&general.y[..R]), "r {R} case {case}: y*");
    }
    assert!(values >= 50, "r {R}: {values} values");
}

#[test]
fn the_copies_for_each_r_match_the_general_newton_bit_for_bit() {
    check::<1>(11);
    check::<2>(12);
    check::<3>(13);
    check::<4>(14);
}
