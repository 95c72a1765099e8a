//! A counting global allocator: wraps the system allocator and counts, per thread, how many
//! allocations (alloc, alloc_zeroed, realloc) that thread made. Install it in a binary with
//! `#[global_allocator] static A: CountingAlloc = CountingAlloc;`.
//!
//! Per-thread counts let the bench attribute allocations to the master loop alone even if other
//! threads exist. Only Rust code of the binary goes through it: an FMU's shared library has its own
//! allocator (plain `malloc`), which this cannot see.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    // const-initialized, no destructor: touching it never allocates (no TLS registration).
    static COUNT: Cell<u64> = const { Cell::new(0) };
}

pub struct CountingAlloc;

fn note() {
    // try_with: the thread may be tearing down its TLS.
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is forwarded unchanged to `System`; counting touches only thread-locals.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded contract.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded contract.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: forwarded contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded contract.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations made so far by the calling thread (0 forever if [`CountingAlloc`] is not the
/// global allocator).
pub fn thread_allocations() -> u64 {
    COUNT.with(|c| c.get())
}

/// Allocations `f` made on this thread, with its result.
pub fn count<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = thread_allocations();
    let r = f();
    (thread_allocations() - before, r)
}

/// `(a(2N) − a(N)) / N`: the allocations per step once the per-run setup is taken out, from the
/// allocation counts of a run of N steps and one of 2N steps.
pub fn per_step(allocs_n: u64, allocs_2n: u64, n: u64) -> f64 {
    (allocs_2n as f64 - allocs_n as f64) / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[global_allocator]
    static A: CountingAlloc = CountingAlloc;

    #[test]
    fn a_boxed_value_counts_as_one_allocation() {
        let (n, b) = count(|| std::hint::black_box(Box::new(7u64)));
        assert_eq!(n, 1);
        assert_eq!(*b, 7);
    }

    #[test]
    fn arithmetic_on_the_stack_counts_nothing() {
        let (n, s) = count(|| (0..1000u64).map(std::hint::black_box).sum::<u64>());
        assert_eq!(n, 0);
        assert_eq!(s, 499_500);
    }

    #[test]
    fn a_growing_vector_counts_its_reallocations() {
        let (n, v) = count(|| {
            let mut v = Vec::new();
            for i in 0..1000u32 {
                v.push(std::hint::black_box(i));
            }
            v
        });
        assert!(n > 3, "{n} allocations for 1000 pushes without reserve");
        assert_eq!(v.len(), 1000);
    }

    #[test]
    fn allocations_of_another_thread_are_not_counted_on_this_one() {
        let (here, in_child) = count(|| {
            std::thread::scope(|s| {
                s.spawn(|| {
                    count(|| {
                        for i in 0..1000u64 {
                            drop(std::hint::black_box(Box::new(i)));
                        }
                    })
                    .0
                })
                .join()
                .unwrap()
            })
        });
        assert_eq!(in_child, 1000);
        // Spawning a thread allocates a little on this one, far less than the child's 1000.
        assert!(here < 100, "{here}");
    }

    #[test]
    fn per_step_is_the_slope_between_the_two_runs() {
        assert_eq!(per_step(120, 120, 1000), 0.0);
        assert_eq!(per_step(100, 1100, 1000), 1.0);
    }
}
