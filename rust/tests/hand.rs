//! The Vizzy hand model (SPEC §7): coupling tables and the synergy matrix.

mod common;

use common::vizzy;

#[test]
fn vizzy_synergy_and_strict_segments() {
    let h = vizzy();
    assert_eq!(h.nq(), 13);
    assert_eq!(h.fingers_of(2), vec![2, 3]);
    // m = 0 lies on no segment (strict): q = 0 and a zero synergy matrix
    assert!(h.joint_angles(&[0.0; 3]).iter().all(|&q| q == 0.0));
    assert!(h.synergy(&[0.0; 3]).data.iter().all(|&s| s == 0.0));
    let m = [2.0, 1.0, 1.0];
    let q = h.joint_angles(&m);
    assert!((q[1] - (0.294205 * 2.0 + 0.752880)).abs() < 1e-12);
    let s = h.synergy(&m);
    assert_eq!(s.at(1, 0), 0.294205);
    assert_eq!(s.at(10, 2), s.at(7, 2));
    assert_eq!(s.at(0, 0), 0.0);
}
