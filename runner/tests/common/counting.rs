//! The counting global allocator of the no-allocation tests (`no_alloc*.rs`), written once.
//!
//! It counts every allocation and reallocation of the whole process while counting is on, from
//! any thread, unlike `fmi2_test_support::alloc::Counting`, which counts per thread: the master
//! must not allocate, and neither may anything it hands work to during the loop. A test binary
//! opts in with one line, `#[global_allocator] static GLOBAL: Counting = Counting;`, and brackets
//! the code under test with [`start`] and [`stop`]. The counter is global, so each such binary
//! runs its measurements from one `#[test]` function.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

pub struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::SeqCst) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::SeqCst) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Reset the count and start counting.
pub fn start() {
    ALLOCS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
}

/// Stop counting (what is allocated afterwards, e.g. by assertions, is not counted).
pub fn stop() {
    COUNTING.store(false, Ordering::SeqCst);
}

/// Allocations counted between the last [`start`] and [`stop`].
pub fn count() -> usize {
    ALLOCS.load(Ordering::SeqCst)
}

/// Run the plan's first run from freshly loaded FMUs and count the allocations of
/// `master::simulate` alone (loading the FMUs is not counted); the run must not fail.
pub fn simulate_counted(plan: &dipc_plan::Plan) -> (dipc_runner::master::RunResult, usize) {
    let fmus = dipc_runner::exec::load_fmus(plan).unwrap();
    let ctx = dipc_runner::master::RunContext::new(&fmus);
    start();
    let r = dipc_runner::master::simulate(plan, &plan.runs[0], &ctx).unwrap();
    stop();
    assert!(r.failure.is_none(), "{:?}", r.failure);
    (r, count())
}
