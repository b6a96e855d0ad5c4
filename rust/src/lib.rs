//! pgr — Potential Grasp Robustness of robot grasps.
//!
//! The crate holds all numerical work of the `pgr` tool (SPEC.md is the contract):
//!
//! * [`grasp`] — the immutable grasp model (contacts, normals, Jacobian, synergies, stiffness)
//!   and its validation;
//! * [`kinematics`] — Denavit–Hartenberg chains, link points and the hand Jacobian (SPEC §2);
//! * [`states`] — the combination sets of the heuristics (SPEC §5) as lazy, indexable
//!   enumerations;
//! * [`quasistatic`] — per-grasp precomputed terms and the per-thread workspace that turns one
//!   combination of contact states into its controllable contact forces (SPEC §3);
//! * [`objective`] — the quality of one combination: the SynGrasp index (SPEC §4a) and the
//!   conic margin index (SPEC §4b);
//! * [`search`] — PGR, PCR and the arg-max over a combination set, parallel with rayon;
//! * [`hand`] — hand models as data (DH fingers, bases, motor → joint coupling, SPEC §7);
//! * [`objects`] — cube, sphere, cylinder with a pose; inflated entry and normals (SPEC §8);
//! * [`execution`] — closing a hand on an object: contacts, normals, Jacobian, S (SPEC §8);
//! * [`posevar`] — pose variation: PosVar, RotVar, PGRPoseVar over a grid of poses (SPEC §9);
//! * `bindings` — the thin pyo3 layer (feature `python`).

pub mod execution;
pub mod grasp;
pub mod hand;
pub mod kinematics;
pub mod linalg;
pub mod objective;
pub mod objects;
pub mod posevar;
pub mod quasistatic;
pub mod search;
pub mod states;

#[cfg(feature = "python")]
mod bindings;

#[cfg(test)]
pub(crate) mod fixtures;

#[cfg(test)]
mod fuzz;

/// Counts heap allocations of the current thread (tests only), to prove the hot loop
/// allocates nothing.
#[cfg(test)]
pub(crate) mod alloc_counter {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local!(static COUNT: Cell<u64> = const { Cell::new(0) });

    struct Counting;

    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, l: Layout) -> *mut u8 {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
            unsafe { System.alloc(l) }
        }
        unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
            unsafe { System.dealloc(p, l) }
        }
    }

    #[global_allocator]
    static ALLOC: Counting = Counting;

    pub fn allocations() -> u64 {
        COUNT.with(|c| c.get())
    }
}
