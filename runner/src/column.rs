//! [`Column`]: a fixed-capacity, append-only buffer of `f64` that one thread fills while others
//! read what is already there: the storage of the logged rows and stimulus samples of a trace,
//! so that the MCAP writer thread can encode them while the master loop is still running.
//!
//! Lock-free and allocation-free after creation: each value is an `AtomicU64` (a plain store
//! on x86-64 and AArch64 with `Relaxed`) and the length is published with `Release`, so a reader
//! that loads the length with `Acquire` sees every value before it. Values are never changed
//! once pushed. A full column refuses further values (the master sizes it for the whole run).
//! Safe code only: a second, misbehaving writer could garble values but never cause UB.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

#[derive(Debug, Default)]
pub struct Column {
    values: Box<[AtomicU64]>,
    len: AtomicUsize,
}

impl Column {
    /// An empty column for up to `capacity` values; `None` if the memory is not available.
    pub fn with_capacity(capacity: usize) -> Option<Column> {
        let mut v: Vec<AtomicU64> = Vec::new();
        v.try_reserve_exact(capacity).ok()?;
        v.resize_with(capacity, || AtomicU64::new(0));
        Some(Column {
            values: v.into_boxed_slice(),
            len: AtomicUsize::new(0),
        })
    }

    /// Append `x` (the single writer); `false` when the column is full.
    #[inline]
    #[must_use = "a full column drops the value"]
    pub fn push(&self, x: f64) -> bool {
        let n = self.len.load(Ordering::Relaxed);
        let Some(slot) = self.values.get(n) else {
            return false;
        };
        slot.store(x.to_bits(), Ordering::Relaxed);
        self.len.store(n + 1, Ordering::Release);
        true
    }

    /// Values published so far.
    #[inline]
    pub fn len(&self) -> usize {
        self.len.load(Ordering::Acquire)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn capacity(&self) -> usize {
        self.values.len()
    }

    /// Value `i`; call only for `i < len()` (else whatever the slot holds, 0.0 if never written).
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        f64::from_bits(self.values[i].load(Ordering::Relaxed))
    }

    /// Values `range` (within `len()`), in order.
    pub fn range(&self, range: std::ops::Range<usize>) -> impl Iterator<Item = f64> + '_ {
        self.values[range]
            .iter()
            .map(|v| f64::from_bits(v.load(Ordering::Relaxed)))
    }

    /// The published values, copied.
    pub fn to_vec(&self) -> Vec<f64> {
        self.range(0..self.len()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn push_until_full_then_refuse() {
        let c = Column::with_capacity(3).unwrap();
        assert!(c.is_empty());
        for x in [1.5, -0.0, f64::INFINITY] {
            assert!(c.push(x));
        }
        assert!(!c.push(7.0), "a full column refuses");
        assert_eq!(c.len(), 3);
        let v = c.to_vec();
        assert_eq!(v[0], 1.5);
        assert!(v[1] == 0.0 && v[1].is_sign_negative(), "bits are kept");
        assert_eq!(v[2], f64::INFINITY);
        assert_eq!(c.range(1..3).collect::<Vec<_>>()[1], f64::INFINITY);
    }

    #[test]
    fn a_reader_thread_sees_every_published_value_in_order() {
        const N: usize = 200_000;
        let c = Arc::new(Column::with_capacity(N).unwrap());
        let reader = {
            let c = Arc::clone(&c);
            std::thread::spawn(move || {
                let mut seen = 0;
                while seen < N {
                    let n = c.len();
                    for (i, x) in c.range(seen..n).enumerate() {
                        assert_eq!(x, (seen + i) as f64 * 0.5, "value {}", seen + i);
                    }
                    seen = n;
                    std::hint::spin_loop();
                }
                seen
            })
        };
        for i in 0..N {
            assert!(c.push(i as f64 * 0.5));
        }
        assert_eq!(reader.join().unwrap(), N);
    }
}
