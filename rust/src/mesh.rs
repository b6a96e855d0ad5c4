//! Triangle-mesh objects: the parry mesh with its bounding-volume hierarchy, whether it has an
//! inside, and the closest points between a segment and it.

use crate::error::FieldError;
use parry3d_f64::math::{Pose, Vector as PVec};
use parry3d_f64::partitioning::{BvhLeafCost, BvhNode};
use parry3d_f64::query::details::closest_points_segment_segment_with_locations;
use parry3d_f64::query::{PointQuery, Ray, RayCast};
use parry3d_f64::shape::{Segment, TriMesh, TriMeshFlags, Triangle};

/// The most triangles a mesh object may have.
pub const MAX_TRIANGLES: usize = 2_000_000;

/// A triangle mesh object in its own frame (mm): the parry mesh, and whether it is closed and
/// consistently oriented (then points inside it are told from points outside).
#[derive(Clone)]
pub struct Mesh {
    pub mesh: TriMesh,
    pub oriented: bool,
    /// the smallest edge of its axis-aligned bounding box (mm)
    pub min_extent: f64,
    /// its axis-aligned bounding box: centre and half edges (mm)
    pub aabb: (PVec, PVec),
    /// the length of the pieces a segment is cut into for its queries (mm): twice a
    /// triangle's typical edge
    pub piece: f64,
}

impl std::fmt::Debug for Mesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Mesh({} triangles, oriented: {})", self.mesh.num_triangles(), self.oriented)
    }
}

impl PartialEq for Mesh {
    fn eq(&self, other: &Self) -> bool {
        self.mesh.vertices() == other.mesh.vertices() && self.mesh.indices() == other.mesh.indices()
    }
}

impl Mesh {
    /// A mesh from its vertices (mm) and triangles (vertex indices): at least one triangle, at
    /// most [`MAX_TRIANGLES`], finite vertices within 1e6 mm, indices in range, no triangle of
    /// zero area. `oriented` when parry's half-edge topology finds it closed (every edge has a
    /// twin) and consistently oriented.
    pub fn new(vertices: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Result<Mesh, FieldError> {
        if faces.is_empty() {
            return Err(FieldError::new("faces", "the mesh has no triangles"));
        }
        if faces.len() > MAX_TRIANGLES {
            return Err(FieldError::new("faces", format!("{} triangles, over the limit of {}", faces.len(), MAX_TRIANGLES)));
        }
        if let Some(i) = vertices.iter().position(|v| !v.iter().all(|x| x.is_finite() && x.abs() <= 1e6)) {
            return Err(FieldError::new("vertices", format!("vertex {} is not finite or beyond 1e6 mm: {:?}", i + 1, vertices[i])));
        }
        let v: Vec<PVec> = vertices.iter().map(|p| PVec::new(p[0], p[1], p[2])).collect();
        for (k, f) in faces.iter().enumerate() {
            if let Some(&i) = f.iter().find(|&&i| i as usize >= v.len()) {
                return Err(FieldError::new("faces", format!("triangle {} names vertex {}, the mesh has {}", k + 1, i + 1, v.len())));
            }
            let (a, b, c) = (v[f[0] as usize], v[f[1] as usize], v[f[2] as usize]);
            let area2 = (b - a).cross(c - a).length();
            let scale = (b - a).length().max((c - a).length()).max(1e-300);
            if !(area2 > 1e-12 * scale * scale) {
                return Err(FieldError::new("faces", format!("triangle {} has zero area (a degenerate mesh)", k + 1)));
            }
        }
        let (lo, hi) = v.iter().fold((PVec::splat(f64::INFINITY), PVec::splat(f64::NEG_INFINITY)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        let ext = hi - lo;
        let area: f64 = faces.iter().map(|f| (v[f[1] as usize] - v[f[0] as usize]).cross(v[f[2] as usize] - v[f[0] as usize]).length() / 2.0).sum();
        let piece = 2.0 * (2.0 * area / faces.len() as f64).sqrt();
        let oriented_flags = TriMeshFlags::ORIENTED | TriMeshFlags::HALF_EDGE_TOPOLOGY;
        // closed: parry's half-edge topology (consistent orientation) finds a twin for every edge
        let closed = |m: &TriMesh| m.topology().is_some_and(|t| t.half_edges.iter().all(|h| h.twin != u32::MAX));
        let (mesh, oriented) = match TriMesh::with_flags(v.clone(), faces.clone(), oriented_flags) {
            Ok(m) if closed(&m) => (m, true),
            _ => (TriMesh::new(v, faces).map_err(|e| FieldError::new("faces", format!("not a triangle mesh: {}", e)))?, false),
        };
        Ok(Mesh { mesh, oriented, min_extent: ext.x.min(ext.y).min(ext.z), aabb: ((lo + hi) / 2.0, ext / 2.0), piece })
    }
}

impl Mesh {
    /// The closest points (on the mesh, on the segment `a → b`, the mesh's frame) when they are
    /// at most `max` apart: None beyond, Some(None) when the segment touches the surface. The
    /// segment is cut into pieces of about [`Mesh::piece`]: parry's search bounds a part by the
    /// distance of its box to the *segment's box*, which for a long slanted segment holds many
    /// triangles; the pieces' boxes hold few, and each later piece is searched only within the
    /// best distance so far. Each piece is searched by parry's best-first BVH traversal.
    pub fn closest(&self, a: PVec, b: PVec, max: f64) -> Option<Option<(PVec, PVec)>> {
        let n = (((b - a).length() / self.piece).ceil() as usize).clamp(1, 64);
        let (mins, maxs) = (self.aabb.0 - self.aabb.1, self.aabb.0 + self.aabb.1);
        let part = |k: usize| (a + (b - a) * (k as f64 / n as f64), a + (b - a) * ((k + 1) as f64 / n as f64));
        // the pieces nearest the mesh's box first (the gap between their boxes bounds them)
        let mut order = [(0.0, 0usize); 64];
        for (k, o) in order.iter_mut().enumerate().take(n) {
            let (p, q) = part(k);
            *o = ((mins - p.max(q)).max(p.min(q) - maxs).max(PVec::ZERO).length(), k);
        }
        let order = &mut order[..n];
        order.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut best: Option<(f64, PVec, PVec)> = None;
        for &mut (lb, k) in order {
            let limit = best.map_or(max, |b| b.0);
            if lb > limit {
                break;
            }
            let (p, q) = part(k);
            match self.closest_piece(p, q, limit) {
                Some((0.0, ..)) => return Some(None),
                Some((d, x, y)) if best.is_none_or(|b| d < b.0) => best = Some((d, x, y)),
                _ => {}
            }
        }
        best.map(|(_, x, y)| Some((x, y)))
    }

    /// The closest triangle of the mesh to the segment `p → q` nearer than `limit`: (distance,
    /// point on the mesh, point on the segment), distance 0 when the segment crosses a triangle.
    /// The BVH's nodes are bounded by the distance between their box and the segment's box.
    fn closest_piece(&self, p: PVec, q: PVec, limit: f64) -> Option<(f64, PVec, PVec)> {
        let seg = Segment::new(p, q);
        let (lo, hi) = (p.min(q), p.max(q));
        let node_bound = |n: &BvhNode, _: f64| (n.mins() - hi).max(lo - n.maxs()).max(PVec::ZERO).length();
        let leaf = |i: u32, _: f64| Some(SegmentTriangle::of(&seg, &self.mesh.triangle(i)));
        self.mesh.bvh().find_best(limit, node_bound, leaf).map(|(_, c)| (c.dist, c.on_triangle, c.on_segment))
    }
}

/// The closest points of a segment and a triangle, from parry's closed-form queries: the
/// segment's crossing of the triangle (a ray cast), else the nearest of its end points'
/// projections on the triangle and its closest points to the triangle's three edges (a
/// closest pair of a segment and a triangle that do not meet always has a point on the
/// segment's end or on the triangle's edge).
#[derive(Clone, Copy, Debug)]
struct SegmentTriangle {
    dist: f64,
    on_triangle: PVec,
    on_segment: PVec,
}

impl BvhLeafCost for SegmentTriangle {
    fn cost(&self) -> f64 {
        self.dist
    }
}

impl SegmentTriangle {
    fn of(seg: &Segment, tri: &Triangle) -> SegmentTriangle {
        let dir = seg.b - seg.a;
        if dir.length_squared() > 0.0 {
            if let Some(t) = tri.cast_local_ray(&Ray::new(seg.a, dir), 1.0, true) {
                let x = seg.a + dir * t;
                return SegmentTriangle { dist: 0.0, on_triangle: x, on_segment: x };
            }
        }
        let mut best = SegmentTriangle { dist: f64::INFINITY, on_triangle: seg.a, on_segment: seg.a };
        let mut take = |on_triangle: PVec, on_segment: PVec| {
            let dist = (on_segment - on_triangle).length();
            if dist < best.dist {
                best = SegmentTriangle { dist, on_triangle, on_segment };
            }
        };
        for end in [seg.a, seg.b] {
            take(tri.project_local_point(end, true).point, end);
        }
        if dir.length_squared() > 0.0 {
            for (u, v) in [(tri.a, tri.b), (tri.b, tri.c), (tri.c, tri.a)] {
                let edge = Segment::new(u, v);
                let (ls, le) = closest_points_segment_segment_with_locations(&Pose::IDENTITY, seg, &edge);
                take(edge.point_at(&le), seg.point_at(&ls));
            }
        }
        best
    }
}

#[cfg(test)]
#[path = "mesh_tests.rs"]
mod tests;
