//! The per-sample path does not allocate: counted by a global allocator in this test binary.

use dipc_model::control::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn update_and_state_round_trip_do_not_allocate() {
    for law in [Law::Lqr, Law::Flqr] {
        for estimator in [
            Estimator::None,
            Estimator::Kalman,
            Estimator::Hgo,
            Estimator::HgoKalman,
        ] {
            let mut c = Controller::new(&ControllerConfig {
                law,
                estimator,
                ..Default::default()
            })
            .unwrap();
            let m = Measurement {
                y: [0.01, 0.2, 0.1, 0.0, 0.1, 0.0],
                ref_theta0: 0.0,
            };
            c.initialize(&m);
            let before = ALLOCS.load(Ordering::SeqCst);
            let mut acc = 0.0;
            for k in 0..100 {
                let mut mk = m;
                mk.y[1] -= 0.001 * k as f64;
                acc += c.update(&mk).u;
                acc += c.update_steps(&mk, 3).u;
            }
            let s = c.state();
            c.restore(&s);
            let after = ALLOCS.load(Ordering::SeqCst);
            assert!(acc.is_finite());
            assert_eq!(
                after,
                before,
                "{law:?}/{estimator:?} allocated {} times",
                after - before
            );
        }
    }
}
