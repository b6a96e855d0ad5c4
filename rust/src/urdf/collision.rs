//! Link geometry from a URDF's `<collision>` elements: per finger link (the tree links between
//! two movable joints of its chain), the boxes, cylinders, capsules and spheres of those links,
//! and the convex hulls of their meshes (the vertices the caller read from each mesh file).

use super::{finite, link_err, MM};
use crate::error::FieldError;
use crate::geometry::LinkShape;
use crate::hand::LinkParts;
use crate::kinematics::{Chain, Tree};
use nalgebra::{Rotation3, Vector3};

/// Per finger and link (between consecutive movable joints), the `<collision>` shapes of the
/// tree links on the chain that make it up, in mm in their link's frame.
pub type Parts = Vec<Vec<LinkParts>>;

/// The parts, and the (link, mesh file) pairs whose vertices `meshes` (file name → vertices in
/// the file's units) lacks: those links keep their other shapes.
pub fn parts(
    robot: &urdf_rs::Robot,
    tree: &Tree,
    chains: &[Chain],
    sub: &[usize],
    meshes: &[(String, Vec<[f64; 3]>)],
) -> Result<(Parts, Vec<(String, String)>), FieldError> {
    let (mut out, mut ignored) = (Vec::with_capacity(chains.len()), Vec::new());
    for chain in chains {
        let n = chain.path.iter().filter(|&&k| tree.joints[k].column.is_some()).count();
        let mut links: Vec<LinkParts> = vec![Vec::new(); n];
        let mut l: Option<usize> = None;
        for &k in &chain.path {
            let j = &tree.joints[k];
            if j.column.is_some() {
                l = Some(l.map_or(0, |x| x + 1));
            }
            let (Some(l), Some(&u)) = (l, sub.get(j.child)) else {
                continue;
            }; // before the first joint, or a tip point
            let link = &robot.links[u];
            for c in &link.collision {
                let mut centre = Vector3::zeros();
                let shape = match &c.geometry {
                    urdf_rs::Geometry::Box { size } => LinkShape::Box { half: size.0.map(|v| v * MM / 2.0) },
                    urdf_rs::Geometry::Cylinder { radius, length } => LinkShape::Cylinder { radius: radius * MM, half_length: length * MM / 2.0 },
                    urdf_rs::Geometry::Capsule { radius, length } => LinkShape::Capsule { radius: radius * MM, half_length: length * MM / 2.0 },
                    urdf_rs::Geometry::Sphere { radius } => LinkShape::Sphere { radius: radius * MM },
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let Some((_, vertices)) = meshes.iter().find(|(f, _)| f == filename) else {
                            ignored.push((link.name.clone(), filename.clone()));
                            continue;
                        };
                        let s = scale.as_ref().map_or([1.0; 3], |s| s.0);
                        let points: Vec<[f64; 3]> = vertices.iter().map(|v| [v[0] * s[0] * MM, v[1] * s[1] * MM, v[2] * s[2] * MM]).collect();
                        let Some((hull, c)) = LinkShape::hull(&points).filter(|_| finite(&s)) else {
                            return Err(link_err("urdf", &link.name, format!("its collision mesh {filename} spans no volume (no convex hull)")));
                        };
                        centre = c;
                        hull
                    }
                };
                let [x, y, z] = c.origin.xyz.0;
                let [r, p, w] = c.origin.rpy.0;
                if !shape.is_valid() || !finite(&[x, y, z, r, p, w]) {
                    return Err(link_err(
                        "urdf",
                        &link.name,
                        format!("its collision geometry {:?} is not a finite shape of positive size", c.geometry).to_lowercase(),
                    ));
                }
                let mut origin = Rotation3::from_euler_angles(r, p, w).to_homogeneous();
                let at = Vector3::new(x * MM, y * MM, z * MM) + origin.fixed_view::<3, 3>(0, 0) * centre;
                origin.fixed_view_mut::<3, 1>(0, 3).copy_from(&at);
                links[l].push((j.child, origin, shape));
            }
        }
        out.push(links);
    }
    Ok((out, ignored))
}
