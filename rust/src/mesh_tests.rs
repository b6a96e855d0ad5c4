//! The unit tests of `mesh`.
use super::*;
use parry3d_f64::query;
use proptest::prelude::*;

fn v() -> impl Strategy<Value = PVec> {
    (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| PVec::new(x, y, z))
}

proptest! {
    /// The closed-form segment-triangle distance equals parry's GJK distance, and its
    /// points lie on the triangle and the segment at that distance.
    #[test]
    fn segment_triangle_is_parrys_distance(a in v(), b in v(), p in v(), q in v(), r in v()) {
        let (seg, tri) = (Segment::new(a, b), Triangle::new(p, q, r));
        prop_assume!((q - p).cross(r - p).length() > 1e-3);
        let c = SegmentTriangle::of(&seg, &tri);
        let gjk = query::distance(&Pose::IDENTITY, &tri, &Pose::IDENTITY, &seg).unwrap().distance;
        prop_assert!((c.dist - gjk).abs() < 1e-9 * (1.0 + gjk), "{} vs {}", c.dist, gjk);
        prop_assert!((c.on_segment - c.on_triangle).length() - c.dist < 1e-12);
        prop_assert!(tri.distance_to_local_point(c.on_triangle, true) < 1e-9);
        prop_assert!(seg.distance_to_local_point(c.on_segment, true) < 1e-9);
    }
}
