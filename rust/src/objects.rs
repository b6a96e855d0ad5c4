//! Objects to grasp (SPEC §8): cube, sphere, cylinder (and, for surface detection, capsule and
//! triangle mesh) with a pose, the entry of a segment into
//! the inflated object, and the inward contact normal.
//!
//! Pose: centre `c` and rotation `R = Rx(roll) · Ry(pitch) · Rz(yaw)`; the object frame is the
//! homogeneous matrix `[R c; 0 1]`. A cylinder's axis is its local z, centred on `c`.

use crate::error::FieldError;
use crate::mesh::Mesh;
use nalgebra::{Matrix3, Matrix4, Vector3};
use std::sync::Arc;

/// Inflation of a cube's edges for contact detection (2.5 mm per face).
pub const CUBE_INFLATE: f64 = 5.0;
/// Inflation of a cylinder's radius for contact detection.
pub const CYLINDER_INFLATE: f64 = 4.0;
/// Tolerance of the inside-the-box test of a cube entry point.
pub const BOX_TOL: f64 = 1e-3;

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// edge lengths along local x, y, z
    Cube {
        dims: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
    Cylinder {
        radius: f64,
        height: f64,
    },
    /// the points within `radius` of a segment of `length` along local z, centred (surface
    /// detection only)
    Capsule {
        radius: f64,
        length: f64,
    },
    /// a triangle mesh in the object frame (mm; surface detection only)
    Mesh(Arc<Mesh>),
}

impl Shape {
    pub const KINDS: [&'static str; 5] = ["cube", "sphere", "cylinder", "capsule", "mesh"];

    /// Every size finite and > 0.
    pub fn validate(&self) -> Result<(), FieldError> {
        let sizes: &[(&str, f64)] = match self {
            Shape::Cube { dims } => &[("dims", dims[0]), ("dims", dims[1]), ("dims", dims[2])],
            Shape::Sphere { radius } => &[("radius", *radius)],
            Shape::Cylinder { radius, height } => &[("radius", *radius), ("height", *height)],
            Shape::Capsule { radius, length } => &[("radius", *radius), ("length", *length)],
            Shape::Mesh(_) => &[],
        };
        match sizes.iter().find(|(_, v)| !(*v > 0.0 && v.is_finite())) {
            Some((k, v)) => Err(FieldError::new(k, format!("{} (sizes must be finite and > 0)", v))),
            None => Ok(()),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    pub shape: Shape,
    pub rot: Matrix3<f64>,
    pub center: Vector3<f64>,
}

/// `Rx(roll) · Ry(pitch) · Rz(yaw)`.
pub fn rpy_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rx * ry * rz
}

impl Object {
    pub fn new(shape: Shape, center: [f64; 3], rpy: [f64; 3]) -> Object {
        Object { shape, rot: rpy_matrix(rpy[0], rpy[1], rpy[2]), center: Vector3::from(center) }
    }

    /// From a homogeneous pose `[R c; 0 1]` (e.g. SynGrasp's `obj.Htr`).
    /// A valid shape, a finite centre and rotation.
    pub fn validate(&self) -> Result<(), FieldError> {
        self.shape.validate()?;
        if self.center.iter().any(|v| !v.is_finite()) {
            return Err(FieldError::new("center", "three finite coordinates"));
        }
        if self.rot.iter().any(|v| !v.is_finite()) {
            return Err(FieldError::new("rpy", "finite angles"));
        }
        Ok(())
    }

    pub fn from_matrix(shape: Shape, h: &Matrix4<f64>) -> Object {
        Object { shape, rot: h.fixed_view::<3, 3>(0, 0).into_owned(), center: Vector3::new(h[(0, 3)], h[(1, 3)], h[(2, 3)]) }
    }

    /// The same object moved by the rigid motion `p ↦ r p + t`.
    pub fn moved(&self, r: &Matrix3<f64>, t: &Vector3<f64>) -> Object {
        Object { shape: self.shape.clone(), rot: r * self.rot, center: r * self.center + t }
    }

    /// The same object grown by `r` on every side (a cube's edges and a cylinder's height by
    /// 2r): a link of radius r touches the object where its axis enters the grown one.
    pub fn grown(&self, r: f64) -> Object {
        let shape = match self.shape {
            Shape::Cube { dims } => Shape::Cube { dims: dims.map(|d| d + 2.0 * r) },
            Shape::Sphere { radius } => Shape::Sphere { radius: radius + r },
            Shape::Cylinder { radius, height } => Shape::Cylinder { radius: radius + r, height: height + 2.0 * r },
            Shape::Capsule { radius, length } => Shape::Capsule { radius: radius + r, length },
            // reference detection refuses meshes (execution::check_detection)
            Shape::Mesh(ref m) => Shape::Mesh(m.clone()),
        };
        Object { shape, ..self.clone() }
    }

    fn local(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot.transpose() * (p - self.center)
    }

    /// Fraction of the segment `p0 → p1` where it first enters the inflated object, None when
    /// it does not (reference detection of SPEC §8). `quirks`: the reference's quirks (a cube
    /// face parallel to the segment stops the face loop; a segment whose end lies inside a
    /// sphere touches at its end); without them a parallel face is skipped and a sphere is
    /// entered where the segment crosses its surface.
    pub fn entry(&self, p0: &Vector3<f64>, p1: &Vector3<f64>, quirks: bool) -> Option<f64> {
        if (p1 - p0).norm_squared() == 0.0 && !quirks {
            return None; // a zero-length link enters nothing
        }
        match self.shape {
            // reference detection refuses them (execution::check_detection)
            Shape::Mesh(_) | Shape::Capsule { .. } => None,
            Shape::Cube { dims } => self.cube_entry(dims, p0, p1, quirks),
            Shape::Sphere { radius } => {
                let d = p1 - p0;
                let f = p0 - self.center;
                // reference quirk: a segment whose end is inside touches at its end
                if quirks && (p1 - self.center).norm() <= radius {
                    return Some(1.0);
                }
                let (a, b, c) = (d.dot(&d), 2.0 * f.dot(&d), f.dot(&f) - radius * radius);
                let disc = b * b - 4.0 * a * c;
                if a == 0.0 || disc < 0.0 {
                    return None;
                }
                let t = (-b - disc.sqrt()) / (2.0 * a);
                (t > 0.0 && t <= 1.0).then_some(t)
            }
            Shape::Cylinder { radius, height } => {
                let r = radius + CYLINDER_INFLATE;
                let h = height / 2.0;
                let (l0, l1) = (self.local(p0), self.local(p1));
                let d = l1 - l0;
                let inside = |t: f64| {
                    let p = l0 + t * d;
                    p.x * p.x + p.y * p.y <= r * r * (1.0 + 1e-12) && p.z.abs() <= h + BOX_TOL
                };
                let mut cands: Vec<f64> = Vec::with_capacity(4);
                let (a, b, c) = (d.x * d.x + d.y * d.y, 2.0 * (l0.x * d.x + l0.y * d.y), l0.x * l0.x + l0.y * l0.y - r * r);
                if a > 0.0 {
                    let disc = b * b - 4.0 * a * c;
                    if disc >= 0.0 {
                        cands.push((-b - disc.sqrt()) / (2.0 * a));
                    }
                }
                if d.z != 0.0 {
                    cands.push((h - l0.z) / d.z);
                    cands.push((-h - l0.z) / d.z);
                }
                cands.into_iter().filter(|&t| t > 0.0 && t <= 1.0 && inside(t)).reduce(f64::min)
            }
        }
    }

    fn cube_entry(&self, dims: [f64; 3], p0: &Vector3<f64>, p1: &Vector3<f64>, quirks: bool) -> Option<f64> {
        let (a, b, c) = ((dims[0] + CUBE_INFLATE) / 2.0, (dims[1] + CUBE_INFLATE) / 2.0, (dims[2] + CUBE_INFLATE) / 2.0);
        let corner = |x: f64, y: f64, z: f64| self.rot * Vector3::new(x, y, z) + self.center;
        let v = [
            corner(a, -b, -c),
            corner(a, b, -c),
            corner(-a, b, -c),
            corner(-a, -b, -c),
            corner(-a, -b, c),
            corner(a, -b, c),
            corner(a, b, c),
            corner(-a, b, c),
        ];
        // faces +x, +y, -x, -y, -z, +z by their first three corners
        const FACES: [[usize; 3]; 6] = [[0, 1, 6], [1, 2, 7], [2, 3, 4], [3, 0, 5], [0, 3, 2], [6, 7, 4]];
        let mut alphas = [0.0f64; 6]; // faces after a parallel one keep 0 (reference quirk)
        for (k, f) in FACES.iter().enumerate() {
            let (w1, w2, w3) = (v[f[0]], v[f[1]], v[f[2]]);
            let (x1, x2, x3, y1, y2, y3, z1, z2, z3) = (w1.x, w2.x, w3.x, w1.y, w2.y, w3.y, w1.z, w2.z, w3.z);
            let pa = y1 * (z2 - z3) - z1 * (y2 - y3) + (y2 * z3 - y3 * z2);
            let pb = -(x1 * (z2 - z3) - z1 * (x2 - x3) + (x2 * z3 - x3 * z2));
            let pc = x1 * (y2 - y3) - y1 * (x2 - x3) + (x2 * y3 - x3 * y2);
            let pd = -(x1 * (y2 * z3 - y3 * z2) - y1 * (x2 * z3 - x3 * z2) + z1 * (x2 * y3 - x3 * y2));
            let den = pa * (p1.x - p0.x) + pb * (p1.y - p0.y) + pc * (p1.z - p0.z);
            if den == 0.0 {
                alphas[k] = f64::NAN;
                if quirks {
                    break;
                }
                continue;
            }
            let t = -(pa * p0.x + pb * p0.y + pc * p0.z + pd) / den;
            alphas[k] = if t <= 0.0 || t.abs() > 1.0 { f64::NAN } else { t };
        }
        let mut best: Option<f64> = None;
        for &t in &alphas {
            if t.is_nan() {
                continue;
            }
            let l = self.local(&(p0 + t * (p1 - p0)));
            if l.x.abs() <= a + BOX_TOL && l.y.abs() <= b + BOX_TOL && l.z.abs() <= c + BOX_TOL && best.is_none_or(|x| t < x) {
                best = Some(t);
            }
        }
        best
    }

    /// Unit normal at contact `p`, pointing into the object (reference detection, SPEC §8).
    pub fn normal(&self, p: &Vector3<f64>) -> Vector3<f64> {
        match self.shape {
            Shape::Cube { dims } => {
                let l = self.local(p);
                let h = [dims[0] / 2.0, dims[1] / 2.0, dims[2] / 2.0];
                // faces +x, +y, -x, -y, -z, +z: (axis, sign); the nearest plane wins, first on ties
                const FACES: [(usize, f64); 6] = [(0, 1.0), (1, 1.0), (0, -1.0), (1, -1.0), (2, -1.0), (2, 1.0)];
                let mut best = (f64::INFINITY, 0usize);
                for (k, &(ax, s)) in FACES.iter().enumerate() {
                    let d = (l[ax] - s * h[ax]).abs();
                    if d < best.0 {
                        best = (d, k);
                    }
                }
                let (ax, s) = FACES[best.1];
                let mut n = Vector3::zeros();
                n[ax] = -s;
                self.rot * n
            }
            Shape::Sphere { .. } | Shape::Mesh(_) => (self.center - p).normalize(),
            Shape::Cylinder { .. } => {
                let axis = self.rot.column(2).into_owned();
                let d = self.center - p;
                (d - axis * axis.dot(&d)).normalize()
            }
            Shape::Capsule { length, .. } => {
                let axis = self.rot.column(2).into_owned();
                let t = axis.dot(&(p - self.center)).clamp(-length / 2.0, length / 2.0);
                (self.center + axis * t - p).normalize()
            }
        }
    }
}

#[cfg(test)]
#[path = "objects_tests.rs"]
mod tests;
