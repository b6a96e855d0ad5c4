//! Progress and cancellation shared by a running call and its workers.
//!
//! Every long path of the core (the combination search, the batch, grasp closing, the pose
//! grid) reads the same [`Control::cancelled`] flag often enough to stop within milliseconds,
//! and counts its work in `done` against `total`.

use crate::error::FieldError;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// A call may ask for at most this many worker threads per core (more only adds overhead and
/// slows cancellation).
pub const MAX_THREADS_PER_CORE: usize = 8;

/// The cores of this machine (1 when unknown).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The most worker threads a call may ask for on this machine.
pub fn thread_limit() -> usize {
    MAX_THREADS_PER_CORE * cores()
}

/// The range of a thread count, for messages.
pub fn thread_range() -> String {
    format!("0 (one per core) and {} ({} per core on this machine's {} cores)", thread_limit(), MAX_THREADS_PER_CORE, cores())
}

/// A requested worker-thread count: 0 = one per core; at most [`MAX_THREADS_PER_CORE`] per core.
pub fn thread_count(requested: usize) -> Result<usize, FieldError> {
    if requested > thread_limit() {
        return Err(FieldError::new("threads", format!("must be between {}, got {}", thread_range(), requested)));
    }
    Ok(requested)
}

/// Shared progress and cancellation of a running call.
#[derive(Default)]
pub struct Control {
    pub cancel: AtomicBool,
    pub done: AtomicU64,
    pub total: AtomicU64,
    /// `done` and `total` count items (cells, poses, grasps) instead of combinations: the
    /// searches inside an item leave them alone
    pub per_item: bool,
    /// Fault injection for the tests of the failure path (cargo feature `fault-injection`,
    /// which release wheels do not enable): every search of the batch's grasp with this index
    /// panics, as an internal error would.
    #[cfg(feature = "fault-injection")]
    pub inject_panic: Option<usize>,
}

impl Control {
    /// A control whose fault injection (with the `fault-injection` feature) is read from
    /// `PGR_INJECT_PANIC=<k>` (k counts the grasps of a batch from 0).
    pub fn from_env() -> Self {
        #[cfg(feature = "fault-injection")]
        {
            let inject_panic = std::env::var("PGR_INJECT_PANIC").ok().and_then(|v| v.trim().parse().ok());
            Control { inject_panic, ..Control::default() }
        }
        #[cfg(not(feature = "fault-injection"))]
        Control::default()
    }

    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Ask every worker to stop.
    pub fn stop(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    pub fn add_done(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }

    pub fn add_total(&self, n: u64) {
        self.total.fetch_add(n, Ordering::Relaxed);
    }

    /// Combinations enumerated: counted unless the call counts items ([`Control::per_item`]).
    pub fn add_combinations(&self, n: u64) {
        if !self.per_item {
            self.add_done(n);
        }
    }

    /// Combinations planned: counted unless the call counts items.
    pub fn plan_combinations(&self, n: u64) {
        if !self.per_item {
            self.add_total(n);
        }
    }

    /// A control whose progress counts items (cells, poses, grasps).
    pub fn per_item() -> Self {
        Control { per_item: true, ..Control::from_env() }
    }

    /// (done, total) so far.
    pub fn progress(&self) -> (u64, u64) {
        (self.done.load(Ordering::Relaxed), self.total.load(Ordering::Relaxed))
    }

    /// Whether the fault injection targets grasp `index` of the batch.
    pub fn fault_at(&self, index: usize) -> bool {
        #[cfg(feature = "fault-injection")]
        {
            self.inject_panic == Some(index)
        }
        #[cfg(not(feature = "fault-injection"))]
        {
            let _ = index;
            false
        }
    }

    /// Whether this build can inject faults (the `fault-injection` feature).
    pub const FAULT_INJECTION: bool = cfg!(feature = "fault-injection");
}
