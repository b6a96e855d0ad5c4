//! Contact geometry of grasp execution, on the parry collision library (`parry3d-f64`): the
//! object as a parry shape (box, ball, cylinder, triangle mesh with its bounding-volume
//! hierarchy), distances from a link's axis segment to it, contacts (closest points and the
//! surface normal) and point containment.
//!
//! Every query runs in the object's own frame (the segment is brought into it, the answer taken
//! back), so no rotation is converted to parry's quaternions. parry's cylinder stands on its local
//! y axis and pgr's on z: the map `(x, y, z) ↦ (x, z, -y)` turns one into the other.

use crate::objects::{Object, Shape};
use nalgebra::Vector3;
use parry3d_f64::math::{Pose, Vector as PVec};
use parry3d_f64::query::{self, ClosestPoints};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, Segment, Shape as PShape};

pub use crate::mesh::{Mesh, MAX_TRIANGLES};

fn to_p(v: &Vector3<f64>) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

fn from_p(v: PVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A primitive of a link's collision geometry, in its own frame (mm): a cylinder's and a
/// capsule's axis is its local z (URDF's convention). A collision mesh is its convex hull
/// (as physics simulators take link meshes), its vertices about their centroid.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkShape {
    Box { half: [f64; 3] },
    Cylinder { radius: f64, half_length: f64 },
    Capsule { radius: f64, half_length: f64 },
    Sphere { radius: f64 },
    Hull(Hull),
}

/// A convex hull shared by the postures of its link.
#[derive(Clone, Debug)]
pub struct Hull(pub std::sync::Arc<parry3d_f64::shape::ConvexPolyhedron>);

impl PartialEq for Hull {
    fn eq(&self, other: &Self) -> bool {
        self.0.points() == other.0.points()
    }
}

impl LinkShape {
    /// The radius of a ball about its centre that holds it.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            LinkShape::Box { half } => (half[0] * half[0] + half[1] * half[1] + half[2] * half[2]).sqrt(),
            LinkShape::Cylinder { radius, half_length } => (radius * radius + half_length * half_length).sqrt(),
            LinkShape::Capsule { radius, half_length } => radius + half_length,
            LinkShape::Sphere { radius } => radius,
            LinkShape::Hull(ref h) => h.0.points().iter().map(|p| p.length()).fold(0.0, f64::max),
        }
    }

    /// The convex hull of `points` (mm, a link's frame) and the centroid its vertices are
    /// taken about; None when the points span no volume.
    pub fn hull(points: &[[f64; 3]]) -> Option<(LinkShape, Vector3<f64>)> {
        let c = points.iter().fold(Vector3::zeros(), |a, p| a + Vector3::from(*p)) / points.len().max(1) as f64;
        let centred: Vec<PVec> = points.iter().map(|p| PVec::new(p[0] - c.x, p[1] - c.y, p[2] - c.z)).collect();
        let h = parry3d_f64::shape::ConvexPolyhedron::from_convex_hull(&centred)?;
        h.points().iter().all(|p| p.is_finite()).then(|| (LinkShape::Hull(Hull(std::sync::Arc::new(h))), c))
    }

    /// Every size finite and > 0 (a cylinder's and a capsule's length >= 0).
    pub fn is_valid(&self) -> bool {
        let ok = |v: f64| v > 0.0 && v.is_finite();
        match *self {
            LinkShape::Box { half } => half.iter().all(|&h| ok(h)),
            LinkShape::Cylinder { radius, half_length } | LinkShape::Capsule { radius, half_length } => {
                ok(radius) && half_length >= 0.0 && half_length.is_finite()
            }
            LinkShape::Sphere { radius } => ok(radius),
            LinkShape::Hull(_) => true,
        }
    }
}

/// A link shape posed in the world: rotation and centre.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    pub shape: LinkShape,
    pub rot: nalgebra::Matrix3<f64>,
    pub center: Vector3<f64>,
}

/// What a query found between a segment and the object (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Near {
    /// distance from the segment to the object's surface; negative: the segment penetrates it
    pub dist: f64,
    /// the closest point of the object's surface
    pub on_object: Vector3<f64>,
    /// the closest point of the segment
    pub on_segment: Vector3<f64>,
    /// unit normal of the surface at `on_object`, pointing into the object
    pub normal: Vector3<f64>,
}

impl Object {
    /// A world point in the object's frame, in parry's axes for this shape.
    fn to_shape(&self, p: &Vector3<f64>) -> PVec {
        let l = self.rot.transpose() * (p - self.center);
        match self.shape {
            Shape::Cylinder { .. } | Shape::Capsule { .. } => PVec::new(l.x, l.z, -l.y),
            _ => to_p(&l),
        }
    }

    /// A vector of parry's axes for this shape in the world frame.
    fn shape_to_world(&self, v: PVec, point: bool) -> Vector3<f64> {
        let l = match self.shape {
            Shape::Cylinder { .. } | Shape::Capsule { .. } => Vector3::new(v.x, -v.z, v.y),
            _ => from_p(v),
        };
        if point {
            self.rot * l + self.center
        } else {
            self.rot * l
        }
    }

    /// The parry shape of the object (in its own frame), passed to `f`.
    fn with_shape<T>(&self, f: impl FnOnce(&dyn PShape) -> T) -> T {
        match &self.shape {
            Shape::Cube { dims } => f(&Cuboid::new(PVec::new(dims[0] / 2.0, dims[1] / 2.0, dims[2] / 2.0))),
            Shape::Sphere { radius } => f(&Ball::new(*radius)),
            Shape::Cylinder { radius, height } => f(&Cylinder::new(height / 2.0, *radius)),
            Shape::Capsule { radius, length } => f(&parry3d_f64::shape::Capsule::new_y(length / 2.0, *radius)),
            Shape::Mesh(m) => f(&m.mesh),
        }
    }

    /// Distance from the segment `a → b` to the object (0 when they touch or overlap).
    pub fn distance(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        if let Shape::Mesh(m) = &self.shape {
            let (la, lb) = (self.to_shape(a), self.to_shape(b));
            return m.closest(la, lb, f64::MAX).map_or(f64::MAX, |c| c.map_or(0.0, |(p, q)| (q - p).length()));
        }
        let (la, lb) = (self.to_shape(a), self.to_shape(b));
        let id = Pose::IDENTITY;
        self.with_shape(|s| {
            let d = if (lb - la).length_squared() > 0.0 {
                query::distance(&id, s, &id, &Segment::new(la, lb))
            } else {
                query::distance(&id, s, &Pose::from_translation(la), &Ball::new(0.0))
            };
            d.map(|d| d.distance).unwrap_or(f64::NAN)
        })
    }

    /// A lower bound of [`Object::distance`], exact below `exact` (mm): a mesh's distance is
    /// its bounding box's while that is at least `exact` (the box holds the mesh, so it is no
    /// farther), which spares the search of its triangles while a link is far.
    pub fn clearance(&self, a: &Vector3<f64>, b: &Vector3<f64>, exact: f64) -> f64 {
        if let Shape::Mesh(m) = &self.shape {
            let (la, lb) = (self.to_shape(a) - m.aabb.0, self.to_shape(b) - m.aabb.0);
            let id = Pose::IDENTITY;
            let bx = Cuboid::new(m.aabb.1);
            let d = if (lb - la).length_squared() > 0.0 {
                query::distance(&id, &bx, &id, &Segment::new(la, lb))
            } else {
                query::distance(&id, &bx, &Pose::from_translation(la), &Ball::new(0.0))
            };
            if let Ok(d) = d {
                if d.distance >= exact {
                    return d.distance;
                }
            }
        }
        self.distance(a, b)
    }

    /// The contact between the segment `a → b` and the object when they are at most
    /// `prediction` apart (a penetration gives a negative distance; a mesh's, only near its
    /// surface: see [`Object::contains`]).
    pub fn near(&self, a: &Vector3<f64>, b: &Vector3<f64>, prediction: f64) -> Option<Near> {
        let (la, lb) = (self.to_shape(a), self.to_shape(b));
        let id = Pose::IDENTITY;
        let (seg_pose, point) = (Pose::from_translation(la), Ball::new(0.0));
        let segment = Segment::new(la, lb);
        let apart = (lb - la).length_squared() > 0.0;
        // apart: the closest points (the BVH's best-first search), the normal from the segment's
        // point to the object's; touching or overlapping: parry's contact
        let closest = match &self.shape {
            Shape::Mesh(m) => match m.closest(la, lb, prediction) {
                None => ClosestPoints::Disjoint,
                Some(None) => ClosestPoints::Intersecting,
                Some(Some((p, q))) => ClosestPoints::WithinMargin(p, q),
            },
            _ => self
                .with_shape(|s| {
                    if apart {
                        query::closest_points(&id, s, &id, &segment, prediction)
                    } else {
                        query::closest_points(&id, s, &seg_pose, &point, prediction)
                    }
                })
                .ok()?,
        };
        match closest {
            ClosestPoints::Disjoint => return None,
            ClosestPoints::WithinMargin(p1, p2) if (p2 - p1).length() > 0.0 => {
                let dist = (p2 - p1).length();
                let normal = self.shape_to_world((p1 - p2) / dist, false);
                return Some(Near { dist, on_object: self.shape_to_world(p1, true), on_segment: self.shape_to_world(p2, true), normal: normal.normalize() });
            }
            _ => {}
        }
        let c =
            self.with_shape(|s| if apart { query::contact(&id, s, &id, &segment, prediction) } else { query::contact(&id, s, &seg_pose, &point, prediction) });
        let c = c.ok().flatten()?;
        let normal = self.shape_to_world(-c.normal1, false);
        let n = normal.norm();
        if !(n > 0.0) || !c.dist.is_finite() {
            return None;
        }
        Some(Near { dist: c.dist, on_object: self.shape_to_world(c.point1, true), on_segment: self.shape_to_world(c.point2, true), normal: normal / n })
    }

    /// The pose of a link part in the object's shape frame (parry's axes on both sides).
    fn part_pose(&self, part: &Part) -> Pose {
        let flip = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0); // (x, y, z) -> (x, z, -y)
        let mut r = self.rot.transpose() * part.rot;
        if matches!(self.shape, Shape::Cylinder { .. } | Shape::Capsule { .. }) {
            r = flip * r;
        }
        if matches!(part.shape, LinkShape::Cylinder { .. } | LinkShape::Capsule { .. }) {
            r *= flip.transpose();
        }
        let m = parry3d_f64::math::Mat3::from_cols(
            PVec::new(r[(0, 0)], r[(1, 0)], r[(2, 0)]),
            PVec::new(r[(0, 1)], r[(1, 1)], r[(2, 1)]),
            PVec::new(r[(0, 2)], r[(1, 2)], r[(2, 2)]),
        );
        Pose::from_parts(self.to_shape(&part.center), parry3d_f64::math::Rot3::from_mat3(&m).normalize())
    }

    /// A link part as a parry shape, passed to `f`.
    fn with_part<T>(part: &Part, f: impl FnOnce(&dyn PShape) -> T) -> T {
        match part.shape {
            LinkShape::Hull(ref h) => f(h.0.as_ref()),
            LinkShape::Box { half } => f(&Cuboid::new(PVec::new(half[0], half[1], half[2]))),
            LinkShape::Cylinder { radius, half_length } => f(&Cylinder::new(half_length, radius)),
            LinkShape::Capsule { radius, half_length } => f(&parry3d_f64::shape::Capsule::new_y(half_length, radius)),
            LinkShape::Sphere { radius } => f(&Ball::new(radius)),
        }
    }

    /// Distance from a link part to the object (0 when they touch or overlap).
    pub fn part_distance(&self, part: &Part) -> f64 {
        let (id, at) = (Pose::IDENTITY, self.part_pose(part));
        self.with_shape(|s| Self::with_part(part, |p| query::distance(&id, s, &at, p).map_or(f64::NAN, |d| d.distance)))
    }

    /// The contact of a link part with the object within `prediction` (as [`Object::near`];
    /// `on_segment` is the part's point).
    pub fn part_near(&self, part: &Part, prediction: f64) -> Option<Near> {
        let (id, at) = (Pose::IDENTITY, self.part_pose(part));
        let c = self.with_shape(|s| Self::with_part(part, |p| query::contact(&id, s, &at, p, prediction))).ok().flatten()?;
        let normal = self.shape_to_world(-c.normal1, false);
        let n = normal.norm();
        if !(n > 0.0) || !c.dist.is_finite() {
            return None;
        }
        Some(Near { dist: c.dist, on_object: self.shape_to_world(c.point1, true), on_segment: self.shape_to_world(c.point2, true), normal: normal / n })
    }

    /// Whether the world point `p` lies inside the object (a mesh: only a closed, consistently
    /// oriented one tells; an open mesh has no inside).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        if let Shape::Mesh(m) = &self.shape {
            if !m.oriented {
                return false;
            }
        }
        let lp = self.to_shape(p);
        self.with_shape(|s| s.contains_point(&Pose::IDENTITY, lp))
    }

    /// The smallest dimension of the object (mm): a cube's shortest edge, a diameter, a
    /// cylinder's diameter or height, a mesh's shortest bounding-box edge.
    pub fn min_extent(&self) -> f64 {
        match &self.shape {
            Shape::Cube { dims } => dims[0].min(dims[1]).min(dims[2]),
            Shape::Sphere { radius } => 2.0 * radius,
            Shape::Cylinder { radius, height } => (2.0 * radius).min(*height),
            Shape::Capsule { radius, .. } => 2.0 * radius,
            Shape::Mesh(m) => m.min_extent,
        }
    }
}

#[cfg(test)]
mod tests;
