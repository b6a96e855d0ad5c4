use super::*;
use crate::objects::rpy_matrix;

/// The 12 triangles of a box of half edges `h`, outward oriented.
pub fn box_mesh(h: [f64; 3]) -> Mesh {
    let v: Vec<[f64; 3]> =
        (0..8).map(|i| [if i & 1 == 0 { -h[0] } else { h[0] }, if i & 2 == 0 { -h[1] } else { h[1] }, if i & 4 == 0 { -h[2] } else { h[2] }]).collect();
    let f = vec![[0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4], [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5]];
    Mesh::new(v, f).unwrap()
}

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

#[test]
fn a_box_mesh_is_closed_and_answers_as_the_box() {
    let m = box_mesh([30.0, 20.0, 10.0]);
    assert!(m.oriented);
    let rot = rpy_matrix(0.3, -0.2, 1.1);
    let center = Vector3::new(5.0, -7.0, 12.0);
    let cube = Object { shape: Shape::Cube { dims: [60.0, 40.0, 20.0] }, rot, center };
    let mesh = Object { shape: Shape::Mesh(std::sync::Arc::new(m)), rot, center };
    let mut seed = 11u64;
    let mut next = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 120.0 - 60.0
    };
    let mut near = 0;
    for _ in 0..400 {
        let (a, b) = (center + v(next(), next(), next()), center + v(next(), next(), next()));
        let (dc, dm) = (cube.distance(&a, &b), mesh.distance(&a, &b));
        assert!((dc - dm).abs() < 1e-9, "{} vs {}", dc, dm);
        if dc > 1e-6 {
            let (nc, nm) = (cube.near(&a, &b, dc + 1.0).unwrap(), mesh.near(&a, &b, dc + 1.0).unwrap());
            assert!((nc.dist - dc).abs() < 1e-9 && (nm.dist - dm).abs() < 1e-9);
            assert!((nc.on_object - nm.on_object).norm() < 1e-7, "{:?} vs {:?}", nc, nm);
            near += 1;
        }
        for p in [a, b] {
            assert_eq!(cube.contains(&p), mesh.contains(&p), "{:?}", p);
        }
    }
    assert!(near > 100);
}

#[test]
fn normals_are_the_surfaces_pointing_in() {
    // a cylinder's top cap: straight down, not radial
    let cyl = Object::new(Shape::Cylinder { radius: 20.0, height: 50.0 }, [0.0; 3], [0.0; 3]);
    let n = cyl.near(&v(5.0, 3.0, 30.0), &v(8.0, 3.0, 30.0), 10.0).unwrap();
    assert!((n.normal - v(0.0, 0.0, -1.0)).norm() < 1e-9, "{:?}", n);
    assert!((n.dist - 5.0).abs() < 1e-9 && (n.on_object.z - 25.0).abs() < 1e-9);
    // its side: towards the axis
    let n = cyl.near(&v(25.0, 0.0, -5.0), &v(25.0, 0.0, 5.0), 10.0).unwrap();
    assert!((n.normal - v(-1.0, 0.0, 0.0)).norm() < 1e-9, "{:?}", n);
    // a lying cylinder (axis along world x after a pitch of 90°)
    let lying = Object::new(Shape::Cylinder { radius: 20.0, height: 50.0 }, [0.0; 3], [0.0, std::f64::consts::FRAC_PI_2, 0.0]);
    let n = lying.near(&v(30.0, 0.0, 0.0), &v(30.0, 1.0, 0.0), 10.0).unwrap();
    assert!((n.normal - v(-1.0, 0.0, 0.0)).norm() < 1e-9 && (n.dist - 5.0).abs() < 1e-9, "{:?}", n);
    let sphere = Object::new(Shape::Sphere { radius: 10.0 }, [1.0, 2.0, 3.0], [0.0; 3]);
    let n = sphere.near(&v(1.0, 2.0, 20.0), &v(1.0, 2.0, 20.0), 10.0).unwrap();
    assert!((n.normal - v(0.0, 0.0, -1.0)).norm() < 1e-12 && (n.dist - 7.0).abs() < 1e-9);
    // a segment through a cube: penetrating, negative distance
    let cube = Object::new(Shape::Cube { dims: [20.0; 3] }, [0.0; 3], [0.0; 3]);
    assert!(cube.near(&v(-30.0, 0.01, 0.0), &v(30.0, 0.01, 0.0), 0.0).unwrap().dist < -9.0);
    assert_eq!(cube.distance(&v(-30.0, 0.01, 0.0), &v(30.0, 0.01, 0.0)), 0.0);
}

#[test]
fn bad_meshes_are_refused() {
    let tri = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let err = |v: Vec<[f64; 3]>, f: Vec<[u32; 3]>| Mesh::new(v, f).unwrap_err().to_string();
    assert!(err(tri.clone(), vec![]).contains("no triangles"));
    assert!(err(tri.clone(), vec![[0, 1, 3]]).contains("names vertex 4"));
    assert!(err(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], vec![[0, 1, 2]]).contains("zero area"));
    assert!(err(vec![[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).contains("not finite"));
    // an open mesh is a mesh, without an inside
    let open = Mesh::new(tri, vec![[0, 1, 2]]).unwrap();
    assert!(!open.oriented);
}

#[test]
fn link_parts_are_posed_with_their_axis_on_local_z() {
    use crate::geometry::{LinkShape, Part};
    let cube = Object::new(Shape::Cube { dims: [20.0; 3] }, [0.0; 3], [0.0; 3]);
    let rod = |rot: nalgebra::Matrix3<f64>| Part { shape: LinkShape::Cylinder { radius: 5.0, half_length: 20.0 }, rot, center: v(30.0, 0.0, 0.0) };
    // upright (axis z): 30 - 5 - 10 from the cube
    assert!((cube.part_distance(&rod(nalgebra::Matrix3::identity())) - 15.0).abs() < 1e-6); // GJK's tolerance
                                                                                            // lying along x: its end reaches the cube's face
    let along_x = rpy_matrix(0.0, std::f64::consts::FRAC_PI_2, 0.0);
    assert!(cube.part_distance(&rod(along_x)) < 1e-6);
    assert!(cube.part_near(&rod(along_x), 1.0).unwrap().dist <= 1e-6);
    // a capsule lying along y against a standing cylinder object (its axis on z)
    let cyl = Object::new(Shape::Cylinder { radius: 10.0, height: 40.0 }, [0.0; 3], [0.0; 3]);
    let cap = Part {
        shape: LinkShape::Capsule { radius: 2.0, half_length: 15.0 },
        rot: rpy_matrix(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
        center: v(17.0, 0.0, 5.0),
    };
    let n = cyl.part_near(&cap, 10.0).unwrap();
    assert!((n.dist - 5.0).abs() < 1e-6 && (n.normal - v(-1.0, 0.0, 0.0)).norm() < 1e-6, "{:?}", n);
    let ball = Part { shape: LinkShape::Box { half: [1.0, 2.0, 3.0] }, rot: nalgebra::Matrix3::identity(), center: v(0.0, 0.0, 16.0) };
    assert!((cube.part_distance(&ball) - 3.0).abs() < 1e-6);
}
