//! The unit tests of `index`.
use super::*;

#[test]
fn barrier_is_c2_at_the_switch() {
    let (a, b) = (barrier(-BARRIER_K - 1e-12), barrier(-BARRIER_K + 1e-12));
    assert!((a.0 - b.0).abs() < 1e-6 * a.0);
    assert!((a.1 - b.1).abs() < 1e-6 * a.1);
    assert!((a.2 - b.2).abs() < 1e-3 * a.2);
}
