//! From a combination of contact states to its controllable contact forces (SPEC §3).
//!
//! [`GraspTerms`] are built once per grasp (for one state-2 frame): for every contact and kept
//! state, the contact's additive share of the combination matrices `A = Gc Kc Gcᵀ` (6x6),
//! `B = Gc Kc Jc` (6 x nq) and `C = Jcᵀ Kc Jc` (nq x nq). A [`Workspace`] (one per thread,
//! `workspace`) keeps prefix sums of these shares over the contacts in index order,
//! recomputed only from the first contact whose state changed since the previous combination.
//! Sums are always formed in the same order, so every combination's numbers are bit-identical
//! whatever path the enumeration took (thread count, chunking). Nothing is allocated per
//! combination.
//!
//! A workspace is bound to the terms it last served (by their id): handed other terms, it drops
//! its cached prefix sums (and resizes when the shapes differ) before it computes anything, so
//! reusing one workspace across grasps is safe.

mod lanes;
mod range;
mod terms;
mod workspace;

pub use lanes::LANES;
pub use range::{Refusal, DETERMINED_TOL, FORCE_RANK_TOL, RANK_TOL};
pub use terms::{GraspTerms, StateTwoFrame};
pub use workspace::{ForceMap, Forces, Kept, Workspace};
