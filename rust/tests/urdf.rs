//! URDF hands: mimic chains in S, units, located errors, and closing stopped by the
//! joint limits.

use nalgebra::{Matrix4, Vector3};
use pgr::control::Control;
use pgr::execution::{execute, Closing};
use pgr::objects::{Object, Shape};
use pgr::urdf::{hand, MotorSpec, UrdfSpec};

const TWO: &str = r#"<robot name="t">
  <link name="palm"/><link name="a"/><link name="b"/><link name="c"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="palm"/><child link="a"/>
    <origin xyz="0.01 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.03 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="1.5" effort="1" velocity="1"/>
    <mimic joint="j1" multiplier="0.5" offset="0.1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0.02 0 0"/><axis xyz="0 0 1"/><limit lower="0" upper="1.5" effort="1" velocity="1"/>
    <mimic joint="j2" multiplier="0.4" offset="0.0"/></joint>
  <joint name="jt" type="fixed"><parent link="c"/><child link="tip"/><origin xyz="0.015 0 0"/></joint>
</robot>"#;

#[test]
fn mimic_chains_give_the_products_of_multipliers_in_s() {
    let h = hand(TWO, &UrdfSpec { palm: "palm".into(), ..Default::default() }).unwrap();
    assert_eq!(h.motor_names, vec!["j1"]);
    let s = h.hand.synergy(&[0.3]);
    assert_eq!((s.rows, s.cols), (3, 1));
    assert_eq!(s.data, vec![1.0, 0.5, 0.5 * 0.4]);
    let q = h.hand.joint_angles(&[0.3]);
    assert!((q[2] - 0.4 * (0.5 * 0.3 + 0.1)).abs() < 1e-15);
    // one finger to the fixed tip: links j1→j2 (30 mm), j2→j3, j3→tip
    let o = h.hand.finger_segments(0, &[0.0]);
    assert_eq!(o.len(), 3);
    assert!((o[0].0 - Vector3::new(10.0, 0.0, 0.0)).norm() < 1e-12);
    for (k, len) in [(0, 30.0), (1, 20.0), (2, 15.0)] {
        assert!(((o[k].1 - o[k].0).norm() - len).abs() < 1e-9);
    }
}

#[test]
fn bad_input_names_the_element() {
    let spec = UrdfSpec { palm: "palm".into(), ..Default::default() };
    let err = |text: &str| hand(text, &spec).unwrap_err().to_string();
    assert!(err(&TWO.replace("multiplier=\"0.4\"", "multiplier=\"nan\"")).contains("joint 'j3'"));
    assert!(err(&TWO.replace("<mimic joint=\"j1\"", "<mimic joint=\"j3\"")).contains("cycle"));
    assert!(err(&TWO.replace(
        "<axis xyz=\"0 0 1\"/><limit lower=\"0\" upper=\"1.5\" effort=\"1\" velocity=\"1\"/></joint>",
        "<axis xyz=\"0 0 0\"/><limit lower=\"0\" upper=\"1.5\" effort=\"1\" velocity=\"1\"/></joint>"
    ))
    .contains("axis is zero"));
    assert!(err("<robot").contains("not a valid URDF"));
    let tips = UrdfSpec { palm: "palm".into(), tips: Some(vec!["nope".into()]), ..Default::default() };
    assert!(hand(TWO, &tips).unwrap_err().to_string().contains("link 'nope'"));
    let m = UrdfSpec { palm: "palm".into(), motors: Some(vec![MotorSpec { name: "m".into(), weights: vec![("j2".into(), 1.0)] }]), ..Default::default() };
    assert!(hand(TWO, &m).unwrap_err().to_string().contains("mimic joint"));
}

#[test]
fn an_origin_given_replaces_the_urdfs_verbatim() {
    // j1's origin: not rigid (y scaled by 1.01), at (5, 7, 0) mm; the 30 mm link j1 -> j2 is
    // then M · Rz(q) · (30, 0, 0)
    let m = Matrix4::new(1.0, 0.0, 0.0, 5.0, 0.0, 1.01, 0.0, 7.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let spec = |name: &str, m: Matrix4<f64>| UrdfSpec { palm: "palm".into(), origins: vec![(name.into(), m)], ..Default::default() };
    let h = hand(TWO, &spec("j1", m)).unwrap().hand;
    for q in [0.0, 0.4, 1.2] {
        let (start, end) = h.finger_segments(0, &[q])[0];
        assert_eq!(start, Vector3::new(5.0, 7.0, 0.0));
        assert!((end - Vector3::new(5.0 + 30.0 * q.cos(), 7.0 + 1.01 * 30.0 * q.sin(), 0.0)).norm() < 1e-12, "{}", q);
    }
    let err = |name: &str, m: Matrix4<f64>| hand(TWO, &spec(name, m)).unwrap_err().to_string();
    assert_eq!(err("j9", m), "joint 'j9': field 'origins': is not a joint of the URDF");
    let mut bad = m;
    bad[(1, 3)] = f64::NAN;
    assert!(err("jt", bad).contains("joint 'jt': field 'origins': non-finite"));
    bad = m;
    bad[(3, 2)] = 1e-12;
    assert!(err("j1", bad).contains("last row of its origin matrix is not 0 0 0 1"));
}

#[test]
fn closing_stops_at_the_joint_limit() {
    // nothing to touch: the motor steps until j1 (limit 1.5) would pass it, within the stop step
    let h = hand(TWO, &UrdfSpec { palm: "palm".into(), ..Default::default() }).unwrap().hand;
    let far = Object::new(Shape::Cube { dims: [1.0, 1.0, 1.0] }, [1e4, 0.0, 0.0], [0.0; 3]);
    for c in [Closing { palm: false, ..Closing::reference() }, Closing { palm: false, ..Closing::default() }] {
        let e = execute(&h, &far, &c, &Control::default()).unwrap();
        assert!(e.labels.is_empty());
        let q = h.joint_angles(&e.motors);
        assert!(q[0] <= 1.5 && q[0] > 1.5 - c.stop_step, "{:?} ({:?})", q, c.detection);
        assert!(h.within_limits(&e.motors));
    }
}

use proptest::prelude::*;

/// Characters that make XML, numbers and names go wrong.
const HOSTILE: &[u8] = b"<>/\"'= \n0123456789.-+eEinfaxyzjlp&;";

proptest! {
    #![proptest_config(ProptestConfig { cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(300), ..ProptestConfig::default() })]

    /// A URDF mangled at random places (and a random palm, tips and motors) gives a hand or a
    /// clean error, never a panic; a hand it gives poses and has a Jacobian at random motors.
    #[test]
    fn a_mangled_urdf_never_panics(
        edits in proptest::collection::vec((0usize..10_000, 0usize..HOSTILE.len()), 0..6),
        palm in prop_oneof![Just("palm"), Just("a"), Just("tip"), Just("zz")],
        tips in proptest::option::of(proptest::collection::vec(prop_oneof![Just("tip"), Just("c"), Just("palm"), Just("q")], 1..3)),
        motor in proptest::option::of(prop_oneof![Just("j1"), Just("j2"), Just("jt"), Just("m")]),
        m in -4.0..4.0f64,
    ) {
        let mut text = TWO.as_bytes().to_vec();
        for (at, c) in edits {
            let i = at % text.len();
            text[i] = HOSTILE[c];
        }
        let text = String::from_utf8_lossy(&text).into_owned();
        let spec = UrdfSpec {
            palm: palm.into(),
            tips: tips.map(|t| t.into_iter().map(String::from).collect()),
            motors: motor.map(|j| vec![MotorSpec { name: j.into(), weights: vec![(j.into(), 1.0)] }]),
            ..Default::default()
        };
        if let Ok(h) = hand(&text, &spec) {
            let motors = vec![m; h.hand.n_motors];
            let posed = h.hand.posed(&motors);
            let pts: Vec<Vector3<f64>> = (0..h.hand.n_fingers()).filter_map(|f| posed.link_point(f as i64 + 1, 1, 0.5, 0).ok()).collect();
            let n = pts.len() as i64;
            let fingers: Vec<i64> = (1..=n).collect();
            let _ = h.hand.jacobian(&posed, &pts, &fingers, &vec![1; pts.len()]);
        }
    }
}
