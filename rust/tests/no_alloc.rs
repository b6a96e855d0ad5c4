//! The combination loop allocates nothing: a counting global allocator (this test binary only)
//! around every combination of BF, H3 and H4.

mod common;

use common::six_contacts;
use pgr::quasistatic::{GraspTerms, StateTwoFrame};
use pgr::search::{evaluate_combination, Eval, Scratch};
use pgr::settings::Settings;
use pgr::states::CombinationSet;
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

fn allocations() -> u64 {
    COUNT.with(|c| c.get())
}

#[test]
fn the_hot_loop_allocates_nothing() {
    let g = six_contacts();
    for frame in StateTwoFrame::ALL {
        let st = Settings { frame, ..Settings::default() };
        let terms = GraspTerms::new(&g, frame);
        for set in [CombinationSet::bf(g.nc), CombinationSet::h3(g.nc, 3), CombinationSet::h4(g.nc)] {
            let mut scratch = Scratch::new(&terms);
            let mut cur = set.cursor(0);
            let before = allocations();
            let mut admissible = 0;
            loop {
                if let Eval::Value(_) = evaluate_combination(&terms, cur.states(), &st, &mut scratch) {
                    admissible += 1;
                }
                if !cur.advance() {
                    break;
                }
            }
            assert_eq!(allocations(), before, "allocations in the combination loop");
            assert!(admissible > 0);
        }
    }
}

/// A search allocates per span (its scratch pool, a scratch per thread) and per chunk only the
/// chunk's cursor (its states and odometer digits: at most 2), never per combination: on one
/// thread, twelve chunks of 64 BF combinations allocate at most 2 x 11 more than one chunk.
#[test]
fn a_search_allocates_per_span_not_per_chunk() {
    let g = six_contacts();
    let st = Settings::default();
    let terms = GraspTerms::new(&g, st.frame);
    let set = CombinationSet::bf(g.nc);
    let control = pgr::control::Control::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    // the counter is per thread: count on the pool's one worker, where the search runs
    let count = |stop: u64| {
        pool.install(|| {
            let before = allocations();
            let p = pgr::search::search_span(&terms, &set, 0, stop, &st, &control).unwrap();
            (allocations() - before, p.admissible)
        })
    };
    count(set.count());
    let (one, adm_one) = count(64);
    let (all, adm_all) = count(set.count());
    assert_eq!(set.count(), 729);
    assert!(adm_all > adm_one && adm_one > 0);
    assert!(all <= one + 2 * 11, "allocations of 12 chunks ({all}) against 1 ({one})");
}
