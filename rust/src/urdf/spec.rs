//! What a hand file adds to a URDF ([`UrdfSpec`]), and the hand built from both ([`UrdfHand`]).

use crate::hand::{Hand, Segment};
use nalgebra::Matrix4;

/// One motor: its name and its weights over leader joints (a named leader: weight 1).
#[derive(Clone, Debug, PartialEq)]
pub struct MotorSpec {
    pub name: String,
    pub weights: Vec<(String, f64)>,
}

/// What a hand file adds to a URDF.
#[derive(Clone, Debug, Default)]
pub struct UrdfSpec {
    pub palm: String,
    /// tip links (None: every leaf below the palm with a movable joint on its path)
    pub tips: Option<Vec<String>>,
    /// motors (None: every leader joint that is not fixed, in file order)
    pub motors: Option<Vec<MotorSpec>>,
    /// leader joints held at a value (rad, or mm for a prismatic joint)
    pub fixed: Vec<(String, f64)>,
    /// the palm frame in the world (None: the identity)
    pub base: Option<Matrix4<f64>>,
    /// joint origins given verbatim (mm, last row 0 0 0 1), replacing the URDF's xyz/rpy: a
    /// calibration matrix that is not exactly rigid (a URDF origin is)
    pub origins: Vec<(String, Matrix4<f64>)>,
    /// coupling tables, overriding mimic: (joint, motor name, segments `q = slope · m + b` on
    /// `xmin < m < xmax`, none → 0); their mimic joints follow them
    pub tables: Vec<(String, String, Vec<Segment>)>,
    /// SPEC §2's virtual wrist as joint 0 (a reference hand written as URDF)
    pub wrist: bool,
    /// link radius for contact detection (mm) of every finger, and per tip link
    pub radius: f64,
    pub radii: Vec<(String, f64)>,
    /// per tip link, the end of its finger's last link in the link's frame (mm): the length a
    /// distal link without a frame after it lacks
    pub tip_points: Vec<(String, [f64; 3])>,
    /// links take their geometry from the URDF's `<collision>` primitives (box, cylinder,
    /// capsule, sphere) instead of the capsule of `radius`
    pub collision: bool,
    /// with `collision`: per collision mesh file name (as the URDF spells it), its vertices in
    /// the file's units (the URDF's `scale` and m → mm are applied here)
    pub meshes: Vec<(String, Vec<[f64; 3]>)>,
}

/// A tree hand and the names a hand file and `pgr hand show` need.
#[derive(Clone, Debug)]
pub struct UrdfHand {
    pub hand: Hand,
    pub motor_names: Vec<String>,
    /// per joint (column): the joint it mimics directly, with multiplier and offset (hand units)
    pub mimic: Vec<Option<(String, f64, f64)>>,
    /// per joint: "revolute", "continuous" or "prismatic"
    pub kinds: Vec<&'static str>,
    /// whether the file has visual or collision geometry
    pub has_geometry: bool,
    /// with `collision`: the (finger link, mesh file) pairs whose vertices the spec lacks (left
    /// out: a link without another shape is its capsule)
    pub ignored_meshes: Vec<(String, String)>,
}
