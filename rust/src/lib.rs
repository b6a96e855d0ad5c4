//! pgr — Potential Grasp Robustness of robot grasps.
//!
//! The crate holds all numerical work of the `pgr` tool (SPEC.md is the contract). Modules, with
//! the SPEC section each holds:
//!
//! * [`grasp`] — the immutable grasp model and its validation (§2);
//! * [`error`] — input errors with a structured location (which input, item and field);
//! * [`kinematics`] — Denavit–Hartenberg chains and origin/axis trees, link points and the hand
//!   Jacobian (§2);
//! * [`states`] — the combination sets of the heuristics (and the pattern sets of a learned one)
//!   as lazy, seekable enumerations, and H1's rule (§5);
//! * [`quasistatic`] — per-grasp precomputed terms and the per-thread workspace, bound to its
//!   terms, that turns one combination of contact states into its reachable forces (§3);
//! * [`objective`] — the quality of one combination: the SynGrasp index (§4a), its minimisers,
//!   and the conic margin index (§4b);
//! * [`load`] — the external wrench on the object and the weight of a mass (§2, §3 step 6);
//! * [`capacity`] — the largest mass a grasp holds (`--max-mass`);
//! * [`settings`] — how combinations are scored, with the defaults;
//! * [`search`] — the parallel maximum over a combination set (§4c);
//! * [`score`] — one grasp: PCR, the heuristic's set, the combination limit, the search;
//! * [`batch`] — the batch service of `pgr evaluate` (rows, limits, progress, error rows);
//! * [`control`] — progress and cancellation shared by every long call;
//! * [`hand`] — hand models as data (DH fingers, bases, motor → joint coupling, §7);
//! * [`urdf`] — URDF hands: a URDF (urdf-rs) and the hand file's palm, tips and motors as a tree
//!   hand; mimic chains as S;
//! * [`objects`] — cube, sphere, cylinder with a pose; inflated entry and normals (§8);
//! * [`execution`] — closing a hand on an object: contacts, normals, Jacobian, S (§8);
//! * [`posevar`] — pose variation: PosVar, RotVar, PGRPoseVar over a grid of poses (§9);
//! * [`noise`] — Monte Carlo pose noise: sample statistics and Wilson intervals;
//! * `bindings` — the thin pyo3 layer (feature `python`): conversions and error mapping only.

// `!(x > tol)` is used deliberately throughout the numeric kernels: unlike `x <= tol` it is
// also true for NaN, so a NaN never passes a check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// The dense kernels index rows and columns of several arrays at once, as the formulas do.
#![allow(clippy::needless_range_loop)]

pub mod batch;
pub mod capacity;
pub mod control;
pub mod error;
pub mod execution;
pub mod geometry;
pub mod grasp;
pub mod hand;
pub mod kinematics;
pub mod linalg;
pub mod load;
pub mod local;
pub mod mesh;
pub mod noise;
pub mod objective;
pub mod objects;
pub mod posevar;
pub mod quasistatic;
pub mod score;
pub mod search;
pub mod settings;
mod simd;
pub mod states;
pub mod urdf;

#[cfg(feature = "python")]
mod bindings;
