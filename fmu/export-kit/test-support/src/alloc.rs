//! A counting global allocator for the FMUs' no-allocation tests.
//!
//! Each test binary declares it once:
//! `#[global_allocator] static A: fmi2_test_support::alloc::Counting = fmi2_test_support::alloc::Counting;`
//! then wraps the path under test in [`counting`]`(true)` … [`counting`]`(false)` and checks
//! [`allocs`]. Counting is per thread, so tests running in parallel do not count each other's
//! allocations. Deallocations are not counted; `alloc` and `realloc` are.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting the current thread's allocations while [`counting`] is on.
pub struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCS.with(|a| a.set(a.get() + 1));
    }
}

/// Turn counting on or off for the current thread.
pub fn counting(on: bool) {
    COUNTING.with(|c| c.set(on));
}

/// Allocations counted so far on the current thread.
pub fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
}
