//! Surface closing: no tunnelling whatever the step, the closing direction, the start posture
//! brought into the limits (or refused), an object overlapping the open hand, one contact per
//! touching region, normals of the surface (a cylinder's caps included).

use nalgebra::Vector3;
use pgr::control::Control;
use pgr::execution::{check_start, execute, Closing, Status};
use pgr::objects::{Object, Shape};
use pgr::urdf::{hand, UrdfSpec};

/// One finger in the x-y plane: j1 at (10, 0, 0) about z, links of 30 and 20 mm along x (the
/// second follows the first, j2 = j1), the tip at 60 mm; limits [lo, hi] on j1.
fn finger(lo: f64, hi: f64) -> String {
    finger_with(lo, hi, -3.0, 3.0)
}

fn finger_with(lo: f64, hi: f64, lo2: f64, hi2: f64) -> String {
    format!(
        r#"<robot name="f">
  <link name="palm"/><link name="a"/><link name="b"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="palm"/><child link="a"/>
    <origin xyz="0.01 0 0"/><axis xyz="0 0 1"/><limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.03 0 0"/><axis xyz="0 0 1"/><limit lower="{lo2}" upper="{hi2}" effort="1" velocity="1"/>
    <mimic joint="j1"/></joint>
  <joint name="jt" type="fixed"><parent link="b"/><child link="tip"/><origin xyz="0.02 0 0"/></joint>
</robot>"#
    )
}

fn one_finger(lo: f64, hi: f64) -> pgr::hand::Hand {
    hand(&finger(lo, hi), &UrdfSpec { palm: "palm".into(), ..Default::default() }).unwrap().hand
}

/// A one-joint finger: joint `kind` at `origin` (m) about/along `axis`, limits [lo, hi] (URDF
/// units), its link to a tip at `tip` (m) in the link's frame.
fn one_joint(kind: &str, origin: &str, axis: &str, lo: f64, hi: f64, tip: &str) -> pgr::hand::Hand {
    let urdf = format!(
        r#"<robot name="one">
  <link name="palm"/><link name="a"/><link name="tip"/>
  <joint name="j1" type="{kind}"><parent link="palm"/><child link="a"/>
    <origin xyz="{origin}"/><axis xyz="{axis}"/><limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="a"/><child link="tip"/><origin xyz="{tip}"/></joint>
</robot>"#
    );
    hand(&urdf, &UrdfSpec { palm: "palm".into(), ..Default::default() }).unwrap().hand
}

fn close(h: &pgr::hand::Hand, o: &Object, c: &Closing) -> pgr::execution::Execution {
    execute(h, o, c, &Control::default()).unwrap()
}

fn no_palm() -> Closing {
    Closing { palm: false, ..Closing::default() }
}

#[test]
fn a_small_object_stops_the_finger_whatever_the_step() {
    // a 2 mm cube on the tip's circle (radius 50 about j1) at 60°: one step of 3 rad would jump it
    let h = one_joint("revolute", "0.01 0 0", "0 0 1", 0.0, 3.0, "0.05 0 0");
    let at = Vector3::new(10.0, 0.0, 0.0) + 50.0 * Vector3::new(60f64.to_radians().cos(), 60f64.to_radians().sin(), 0.0);
    let cube = Object::new(Shape::Cube { dims: [2.0; 3] }, at.into(), [0.0; 3]);
    for step in [0.01, 0.783, 3.0] {
        let e = close(&h, &cube, &Closing { step, ..no_palm() });
        assert_eq!(e.status, Status::Ok, "step {}", step);
        assert_eq!(e.labels.len(), 1);
        // stopped before 60° (the cube's near face), within the tolerance of the cube
        assert!(e.motors[0] < 60f64.to_radians() && e.motors[0] > 55f64.to_radians(), "{:?}", e.motors);
        let segs = pgr::execution::links::finger_pose(&h, 0, &e.motors);
        let d = cube.distance(&segs.start[0], &segs.end[0]);
        assert!(d > 0.0 && d <= 1e-3 * (1.0 + 1e-6), "{}", d);
    }
}

#[test]
fn a_finger_closes_towards_its_joint_range() {
    // j1 in [-1.5, 0]: the finger closes clockwise (negative) onto a cube below the x axis
    let h = one_finger(-1.5, 0.0);
    let cube = Object::new(Shape::Cube { dims: [10.0; 3] }, [45.0, -30.0, 0.0], [0.0; 3]);
    let e = close(&h, &cube, &no_palm());
    assert_eq!(e.status, Status::Ok);
    assert!(e.motors[0] < -0.1, "{:?}", e.motors);
    assert!(e.normals.iter().all(|n| (n - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-9 || n.y < 0.0));
    // told to close positive, it reaches nothing: its limit is 0, where it starts
    let e = close(&h, &cube, &Closing { direction: vec![1.0], ..no_palm() });
    assert_eq!((e.status, e.motors[0]), (Status::NoContact, 0.0));
}

#[test]
fn the_start_is_brought_into_the_limits_or_refused() {
    let h = one_finger(0.2, 1.5);
    let far = Object::new(Shape::Cube { dims: [1.0; 3] }, [1e4, 0.0, 0.0], [0.0; 3]);
    let e = close(&h, &far, &Closing { direction: vec![-1.0], ..no_palm() });
    assert_eq!(e.motors, vec![0.2]); // clamped up to its lower limit, and no room below it
    assert!(check_start(&h, &Closing { start: Some(vec![-1.0]), ..Closing::default() }).is_ok());
    // a mimic joint whose limits the leader's cannot meet: refused, naming it
    let h = hand(&finger_with(0.2, 1.5, 0.0, 0.1), &UrdfSpec { palm: "palm".into(), ..Default::default() }).unwrap().hand;
    let e = check_start(&h, &Closing::default()).unwrap_err();
    assert!(e.to_string().contains("joint 'j2'"), "{}", e);
    // reference detection starts where it is told
    assert!(check_start(&h, &Closing::reference()).is_ok());
}

#[test]
fn an_object_in_the_open_hand_is_an_overlap() {
    let h = one_finger(0.0, 1.5);
    let cube = Object::new(Shape::Cube { dims: [10.0; 3] }, [40.0, 0.0, 0.0], [0.0; 3]);
    let e = close(&h, &cube, &no_palm());
    assert_eq!(e.status, Status::Overlap(vec!["a".into(), "b".into()]));
    assert!(e.labels.is_empty());
    assert!(e.status.describe().contains("overlaps the open hand at a, b"));
}

#[test]
fn one_contact_where_two_links_meet() {
    // a straight finger (j2 held at 0 by a mimic of multiplier 0): the joint between its links,
    // at 30 mm from j1, comes down on a sphere; link a at its end and link b at its start touch
    // at one point: one contact (two with merge_distance 0)
    let h = hand(
        &finger(0.0, 1.5).replace(r#"<mimic joint="j1"/>"#, r#"<mimic joint="j1" multiplier="0"/>"#),
        &UrdfSpec { palm: "palm".into(), ..Default::default() },
    )
    .unwrap()
    .hand;
    let q: f64 = 0.3;
    let joint = Vector3::new(10.0, 0.0, 0.0) + 30.0 * Vector3::new(q.cos(), q.sin(), 0.0);
    let sphere = Object::new(Shape::Sphere { radius: 5.0 }, (joint + 5.0 * Vector3::new(-q.sin(), q.cos(), 0.0)).into(), [0.0; 3]);
    let e = close(&h, &sphere, &no_palm());
    assert_eq!(e.status, Status::Ok);
    assert_eq!(e.labels.len(), 1, "{:?}", e.labels);
    assert!((e.motors[0] - q).abs() < 1e-3 && e.labels[0].alpha > 0.999, "{:?} {:?}", e.motors, e.labels);
}

#[test]
fn contacts_at_one_point_are_one() {
    // two fingers at x = ±20 mm: both palm segments start at the palm origin, where a sphere
    // rests; their two contacts there are one (two with merge_distance 0)
    let f = |s: &str, x: f64, axis: &str| {
        format!(
            r#"<link name="{s}a"/><link name="{s}tip"/>
  <joint name="{s}1" type="revolute"><parent link="palm"/><child link="{s}a"/>
    <origin xyz="{x} 0 0"/><axis xyz="{axis}"/><limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="{s}t" type="fixed"><parent link="{s}a"/><child link="{s}tip"/><origin xyz="0 0 0.03"/></joint>"#
        )
    };
    let urdf = format!(r#"<robot name="two"><link name="palm"/>{}{}</robot>"#, f("l", -0.02, "0 1 0"), f("r", 0.02, "0 -1 0"));
    let h = hand(&urdf, &UrdfSpec { palm: "palm".into(), ..Default::default() }).unwrap().hand;
    let sphere = Object::new(Shape::Sphere { radius: 5.0 }, [0.0, 0.0, 5.0005], [0.0; 3]);
    let e = close(&h, &sphere, &Closing::default());
    assert_eq!(e.status, Status::Ok);
    let palm: Vec<_> = e.labels.iter().filter(|l| l.link == 0).collect();
    assert_eq!(palm.len(), 1, "{:?}", e.labels);
    assert_eq!(e.labels.iter().filter(|l| l.link == 1).count(), 2, "{:?}", e.labels);
    let all = close(&h, &sphere, &Closing { merge_distance: 0.0, ..Closing::default() });
    assert_eq!(all.labels.iter().filter(|l| l.link == 0).count(), 2, "{:?}", all.labels);
    for (i, p) in e.points.iter().enumerate() {
        for q in &e.points[..i] {
            assert!((p - q).norm() >= 1.0);
        }
    }
}

#[test]
fn a_cylinder_cap_gives_the_cap_normal() {
    // a standing cylinder under the finger's tip path: the tip comes down on its top cap
    let h = one_joint("revolute", "0 0 0.05", "0 1 0", 0.0, 1.5, "0.04 0 0");
    let cyl = Object::new(Shape::Cylinder { radius: 15.0, height: 20.0 }, [40.0, 0.0, 10.0], [0.0; 3]);
    let e = close(&h, &cyl, &no_palm());
    assert_eq!(e.status, Status::Ok);
    assert_eq!(e.normals.len(), 1);
    assert!((e.normals[0] - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9, "{:?}", e.normals);
    assert!((e.points[0].z - 20.0).abs() < 1e-9);
}

#[test]
fn a_prismatic_finger_travels_its_range_in_mm() {
    // a jaw sliding along -y from 40 mm (open) towards a cube 30 mm away: its travel is its
    // joint range (mm), not max_motor's 3.14
    let h = one_joint("prismatic", "0 0 0.05", "0 1 0", 0.0, 0.04, "0 0 0.05");
    let cube = Object::new(Shape::Cube { dims: [10.0; 3] }, [0.0, 0.0, 75.0], [0.0; 3]);
    let e = close(&h, &cube, &Closing { start: Some(vec![40.0]), ..no_palm() });
    assert_eq!(e.status, Status::Ok);
    assert!((e.motors[0] - 5.001).abs() < 1e-9, "{:?}", e.motors);
    assert!((e.normals[0] - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-9, "{:?}", e.normals);
    // into the cube
}
