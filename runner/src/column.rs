//! [`Column`]: a fixed-capacity buffer of `f64` that one thread fills while another reads what
//! is already there: the storage of the logged rows and stimulus samples of a trace, so that the
//! MCAP writer thread can encode them while the master loop is still running.
//!
//! Lock-free and allocation-free after creation: each value is an `AtomicU64` (a plain store
//! on x86-64 and AArch64 with `Relaxed`) and the length is published with `Release`, so a reader
//! that loads the length with `Acquire` sees every value before it. Values are never changed
//! while a reader may still need them. [`Column::push_row`] appends several values and
//! publishes them once (a logged row). The writer's length and the reader's release mark sit on
//! cache lines of their own, and the writer looks at the reader's mark only when its last look
//! says the ring is full: a push touches no line the other core writes. Three kinds
//! ([`Retention`]):
//! - [`Column::with_capacity`] keeps every value of the run (a full column refuses more);
//! - [`Column::ring`] keeps a window of `capacity` values that slides as the reader
//!   [`Column::release`]s them: memory independent of the run length. When the reader is a
//!   whole ring behind, [`Column::push`] and [`Column::push_row`] wait for it (spins, then yields the CPU) — the writer
//!   sets the pace then anyway, and neither dropping values (holes in the MCAP) nor growing
//!   (memory that follows the lag, allocation in the loop) is acceptable. A reader that stops
//!   ([`Column::close`], e.g. on an I/O error) ends every wait; values are then overwritten;
//! - [`Column::discard`] keeps nothing (no reader: a run without MCAP that keeps no trace).
//!
//! Safe code only: a second, misbehaving writer could garble values but never cause UB.
//! [`StringColumn`] does the same for String values of any length, in a fixed byte arena.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, AtomicUsize, Ordering};

use crossbeam_utils::CachePadded;

/// What a run keeps of its logged rows and stimulus samples (the master's choice, by caller).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Retention {
    /// Everything, for the whole run (callers that read the trace afterwards: tests, exports).
    Whole,
    /// A ring of this many points per column, released by the MCAP writer thread as it writes
    /// them (the run's memory no longer depends on its length).
    Stream { points: usize },
    /// Nothing (no MCAP file, no trace kept).
    Discard,
}

/// Points a [`Retention::Stream`] ring holds by default: ~33 ms of loop at 1 µs per step
/// ahead of the writer before the loop waits, a few MiB for the paper's channels.
pub const STREAM_POINTS: usize = 1 << 15;

#[derive(Debug, Default)]
pub struct Column {
    values: Box<[AtomicU64]>,
    /// Index mask: `capacity − 1` for a ring (a power of two), all ones otherwise.
    mask: usize,
    ring: bool,
    discard: bool,
    /// Written by the writer only.
    writer: CachePadded<WriterSide>,
    /// Ring: values the reader is done with (published by the reader with `Release`).
    released: CachePadded<AtomicUsize>,
    /// Ring: the reader has stopped; pushes no longer wait.
    closed: AtomicBool,
    /// Ring: pushes that found the ring full and waited.
    waits: AtomicU64,
}

/// The writer's cache line of a [`Column`].
#[derive(Debug, Default)]
struct WriterSide {
    /// Values published so far.
    len: AtomicUsize,
    /// Ring: `released` as the writer last loaded it (it only grows, so room seen is room).
    released_seen: AtomicUsize,
}

impl Column {
    /// An empty column for up to `capacity` values; `None` if the memory is not available.
    pub fn with_capacity(capacity: usize) -> Option<Column> {
        Some(Column {
            values: atomic_zeros(capacity)?,
            mask: usize::MAX,
            ..Column::default()
        })
    }

    /// A ring of at least `capacity` values (rounded up to a power of two) that the reader
    /// frees with [`Column::release`]; `None` if the memory is not available.
    pub fn ring(capacity: usize) -> Option<Column> {
        let capacity = capacity.max(1).checked_next_power_of_two()?;
        Some(Column {
            values: atomic_zeros(capacity)?,
            mask: capacity - 1,
            ring: true,
            ..Column::default()
        })
    }

    /// A column that keeps nothing (pushes succeed, the length stays 0).
    pub fn discard() -> Column {
        Column {
            discard: true,
            ..Column::default()
        }
    }

    /// Append `x` (the single writer); `false` when a whole-run column is full. A full ring
    /// waits for the reader (see the module documentation).
    #[inline]
    #[must_use = "a full column drops the value"]
    pub fn push(&self, x: f64) -> bool {
        self.push_row(1, |_| x)
    }

    /// Append `value(0) .. value(n − 1)` and publish them together (the single writer): a
    /// reader sees all of them or none. `false`, and nothing appended, when a whole-run column
    /// has no room for all `n`, or `n` exceeds a ring's capacity. A ring without room for them
    /// waits for the reader.
    #[inline]
    #[must_use = "a full column drops the values"]
    pub fn push_row(&self, n: usize, value: impl Fn(usize) -> f64) -> bool {
        if self.discard {
            return true;
        }
        let start = self.writer.len.load(Ordering::Relaxed);
        let end = start + n;
        let capacity = self.values.len();
        if self.ring {
            if n > capacity {
                return false;
            }
            if end - self.writer.released_seen.load(Ordering::Relaxed) > capacity {
                self.wait_for_room(end);
            }
        } else if end > capacity {
            return false;
        }
        for j in 0..n {
            self.values[(start + j) & self.mask].store(value(j).to_bits(), Ordering::Relaxed);
        }
        self.writer.len.store(end, Ordering::Release);
        true
    }

    /// Reload the reader's mark; if there is still no room for values up to `end`, wait for it
    /// (spin, then yield), or until the reader closes the column.
    #[cold]
    fn wait_for_room(&self, end: usize) {
        let capacity = self.values.len();
        let mut released = self.released.load(Ordering::Acquire);
        if end - released > capacity {
            self.waits.fetch_add(1, Ordering::Relaxed);
            let mut spins = 0u32;
            while end - released > capacity && !self.closed.load(Ordering::Acquire) {
                if spins < 64 {
                    std::hint::spin_loop();
                    spins += 1;
                } else {
                    std::thread::yield_now();
                }
                released = self.released.load(Ordering::Acquire);
            }
        }
        self.writer.released_seen.store(released, Ordering::Relaxed);
    }

    /// Values published so far (for a ring: ever, including the released ones).
    #[inline]
    pub fn len(&self) -> usize {
        self.writer.len.load(Ordering::Acquire)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Values it can hold at once.
    pub fn capacity(&self) -> usize {
        self.values.len()
    }

    /// Whether this is a ring (older values are gone once released).
    pub fn is_ring(&self) -> bool {
        self.ring
    }

    /// Value `i`; call only for `i < len()` (and, for a ring, not yet released); else whatever
    /// the slot holds, 0.0 if never written.
    #[inline]
    pub fn get(&self, i: usize) -> f64 {
        f64::from_bits(self.values[i & self.mask].load(Ordering::Relaxed))
    }

    /// Values `range` (within `len()`, not released), in order.
    pub fn range(&self, range: std::ops::Range<usize>) -> impl Iterator<Item = f64> + '_ {
        range.map(|i| self.get(i))
    }

    /// The published values, copied (a ring: those not released yet).
    pub fn to_vec(&self) -> Vec<f64> {
        let n = self.len();
        let from = if self.ring {
            self.released.load(Ordering::Acquire)
        } else {
            0
        };
        self.range(from..n).collect()
    }

    /// The reader is done with values `0..upto` (a ring reuses their slots; otherwise a no-op).
    pub fn release(&self, upto: usize) {
        if self.ring {
            self.released.fetch_max(upto, Ordering::Release);
        }
    }

    /// The reader stops reading: pushes into a full ring no longer wait.
    pub fn close(&self) {
        self.closed.store(true, Ordering::Release);
    }

    /// How many pushes found the ring full and waited for the reader.
    pub fn waits(&self) -> u64 {
        self.waits.load(Ordering::Relaxed)
    }
}

fn atomic_zeros(n: usize) -> Option<Box<[AtomicU64]>> {
    let mut v: Vec<AtomicU64> = Vec::new();
    v.try_reserve_exact(n).ok()?;
    v.resize_with(n, || AtomicU64::new(0));
    Some(v.into_boxed_slice())
}

/// [`StringColumn`]: the String counterpart of [`Column`], for String outputs logged on change.
/// A fixed arena of bytes plus a [`Column`] of (offset, length) entries; one writer appends a
/// value (bytes first, then its entry, published with `Release`), readers read entries below the
/// published count. Values are never changed once pushed; a full arena refuses further values.
#[derive(Debug, Default)]
pub struct StringColumn {
    bytes: Box<[AtomicU8]>,
    used: AtomicUsize,
    /// Two values per entry: byte offset, byte length (exact as f64 below 2^53).
    entries: Column,
    /// Index of the first value refused for lack of room (`usize::MAX`: none).
    refused_at: AtomicUsize,
    /// The communication point of the first row that could not keep its value (`u64::MAX`:
    /// none); set by the master, so the note needs no row history.
    refused_point: AtomicU64,
}

impl StringColumn {
    /// Room for `bytes` bytes in at most `entries` values; `None` if the memory is not available.
    pub fn with_capacity(bytes: usize, entries: usize) -> Option<StringColumn> {
        let mut v: Vec<AtomicU8> = Vec::new();
        v.try_reserve_exact(bytes).ok()?;
        v.resize_with(bytes, || AtomicU8::new(0));
        Some(StringColumn {
            bytes: v.into_boxed_slice(),
            used: AtomicUsize::new(0),
            entries: Column::with_capacity(entries.checked_mul(2)?)?,
            refused_at: AtomicUsize::new(usize::MAX),
            refused_point: AtomicU64::new(u64::MAX),
        })
    }

    /// Append `s` (the single writer); its entry index, or `None` when there is no room.
    pub fn push(&self, s: &[u8]) -> Option<usize> {
        let start = self.used.load(Ordering::Relaxed);
        let n = self.len();
        let fits = start
            .checked_add(s.len())
            .is_some_and(|end| end <= self.bytes.len())
            && 2 * n + 2 <= self.entries.capacity();
        if !fits {
            let _ = self.refused_at.compare_exchange(
                usize::MAX,
                n,
                Ordering::Relaxed,
                Ordering::Relaxed,
            );
            return None;
        }
        for (slot, &b) in self.bytes[start..start + s.len()].iter().zip(s) {
            slot.store(b, Ordering::Relaxed);
        }
        self.used.store(start + s.len(), Ordering::Relaxed);
        let pushed = self.entries.push(start as f64) & self.entries.push(s.len() as f64);
        debug_assert!(pushed, "checked above");
        Some(n)
    }

    /// Values published so far.
    pub fn len(&self) -> usize {
        self.entries.len() / 2
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether value `e` (< `len()`) equals `s`, without copying.
    pub fn equals(&self, e: usize, s: &[u8]) -> bool {
        let (off, len) = self.span(e);
        len == s.len()
            && self.bytes[off..off + len]
                .iter()
                .zip(s)
                .all(|(a, &b)| a.load(Ordering::Relaxed) == b)
    }

    /// Value `e` (< `len()`), copied into `out` (cleared first).
    pub fn read_into(&self, e: usize, out: &mut Vec<u8>) {
        let (off, len) = self.span(e);
        out.clear();
        out.extend(
            self.bytes[off..off + len]
                .iter()
                .map(|b| b.load(Ordering::Relaxed)),
        );
    }

    /// The number of values stored before the first one refused, if one was.
    pub fn refused_at(&self) -> Option<usize> {
        let r = self.refused_at.load(Ordering::Relaxed);
        (r != usize::MAX).then_some(r)
    }

    /// Remember point `k` as the first whose value was not kept (later calls keep the first).
    pub fn note_refused_point(&self, k: u64) {
        let _ =
            self.refused_point
                .compare_exchange(u64::MAX, k, Ordering::Relaxed, Ordering::Relaxed);
    }

    /// The first point noted by [`StringColumn::note_refused_point`].
    pub fn refused_point(&self) -> Option<u64> {
        let k = self.refused_point.load(Ordering::Relaxed);
        (k != u64::MAX).then_some(k)
    }

    /// Bytes of the arena.
    pub fn byte_capacity(&self) -> usize {
        self.bytes.len()
    }

    fn span(&self, e: usize) -> (usize, usize) {
        (
            self.entries.get(2 * e) as usize,
            self.entries.get(2 * e + 1) as usize,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    /// Closes the column when the reader thread ends, also by a failed assertion: a ring's
    /// writer waiting for room then stops waiting, and the test fails instead of hanging.
    struct CloseOnDrop(Arc<Column>);

    impl Drop for CloseOnDrop {
        fn drop(&mut self) {
            self.0.close();
        }
    }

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

    #[test]
    fn a_ring_keeps_a_sliding_window_and_its_reader_sees_every_value_in_order() {
        const N: usize = 300_000;
        let c = Arc::new(Column::ring(1000).unwrap());
        assert_eq!(c.capacity(), 1024, "rounded up to a power of two");
        let reader = {
            let c = Arc::clone(&c);
            std::thread::spawn(move || {
                let _close = CloseOnDrop(Arc::clone(&c));
                let mut seen = 0;
                while seen < N {
                    let n = c.len();
                    assert!(n - seen <= 1024, "never more than a ring ahead");
                    for (i, x) in c.range(seen..n).enumerate() {
                        assert_eq!(x, (seen + i) as f64, "value {}", seen + i);
                    }
                    seen = n;
                    c.release(seen);
                    if seen % 7 == 0 {
                        std::thread::sleep(std::time::Duration::from_micros(50));
                    }
                }
                seen
            })
        };
        for i in 0..N {
            assert!(c.push(i as f64));
        }
        assert_eq!(reader.join().unwrap(), N);
        assert_eq!(c.len(), N);
        assert!(c.waits() > 0, "the slow reader made the writer wait");
    }

    #[test]
    fn a_row_is_published_whole_and_one_that_does_not_fit_is_refused_whole() {
        const ROWS: usize = 50_000;
        const W: usize = 3;
        let c = Arc::new(Column::ring(64).unwrap());
        let reader = {
            let c = Arc::clone(&c);
            std::thread::spawn(move || {
                let _close = CloseOnDrop(Arc::clone(&c));
                let mut seen = 0;
                while seen < ROWS * W {
                    let n = c.len();
                    assert_eq!(n % W, 0, "a reader never sees part of a row");
                    assert!(n - seen <= c.capacity(), "never more than a ring ahead");
                    for (i, x) in c.range(seen..n).enumerate() {
                        assert_eq!(x, (seen + i) as f64);
                    }
                    seen = n;
                    c.release(seen);
                }
            })
        };
        for r in 0..ROWS {
            assert!(c.push_row(W, |j| (r * W + j) as f64));
        }
        reader.join().unwrap();
        assert!(!c.push_row(65, |_| 0.0), "more than the ring holds");
        assert_eq!(c.len(), ROWS * W);

        let whole = Column::with_capacity(5).unwrap();
        assert!(whole.push_row(3, |j| j as f64));
        assert!(!whole.push_row(3, |_| 9.0), "no room for the whole row");
        assert_eq!(whole.to_vec(), [0.0, 1.0, 2.0]);
        assert!(whole.push_row(2, |j| 3.0 + j as f64));
        assert_eq!(whole.to_vec(), [0.0, 1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn a_closed_ring_no_longer_waits_and_a_discarding_column_keeps_nothing() {
        let c = Column::ring(4).unwrap();
        for i in 0..4 {
            assert!(c.push(i as f64));
        }
        c.close();
        assert!(c.push(4.0), "full, but the reader is gone: no wait");
        assert_eq!(c.len(), 5);
        let d = Column::discard();
        assert!(d.push(1.0) && d.is_empty() && d.to_vec().is_empty());
    }

    #[test]
    fn a_string_column_keeps_values_of_any_length_until_its_arena_is_full() {
        let c = StringColumn::with_capacity(10, 8).unwrap();
        assert_eq!(c.push(b"abc"), Some(0));
        assert_eq!(c.push(b""), Some(1));
        assert_eq!(c.push("é+é".as_bytes()), Some(2));
        assert!(c.equals(0, b"abc") && !c.equals(0, b"abd") && !c.equals(0, b"ab"));
        assert!(c.equals(1, b""));
        let mut out = Vec::new();
        c.read_into(2, &mut out);
        assert_eq!(out, "é+é".as_bytes());
        assert_eq!(c.refused_at(), None);
        assert_eq!(c.push(b"toolong"), None, "3 + 0 + 5 + 7 bytes exceed 10");
        assert_eq!(c.refused_at(), Some(3));
        assert_eq!(c.push(b"xy"), Some(3), "a shorter value still fits");
        assert_eq!(c.refused_at(), Some(3), "the first refusal is kept");
        assert_eq!(c.len(), 4);
    }
}
