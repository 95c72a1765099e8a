//! The metrics' samples of the last few points, handed to their accumulators a block at a time
//! ([`Accumulator::push_block`](crate::metrics::Accumulator::push_block)).
//!
//! Why: fed point by point, each metric's accumulator was matched on its kind and had its state
//! loaded and stored at every point, ~90 instructions per metric per step (the paper's six
//! metrics: ~550, a twelfth of the whole closed-loop step). The loop now only copies the signals
//! the metrics read into this block; every [`BLOCK`] points, and once when the run ends however
//! it ends, each accumulator takes the block in one tight loop. Same samples in the same order:
//! the same values, bit for bit.

use super::{IoBuf, MetricTrace};

/// Points per block: long enough that a block's dispatch costs nothing per point, short enough
/// that the block (8 bytes per point per signal, and the times) stays in the L1 cache.
pub(super) const BLOCK: usize = 256;

pub(super) struct MetricBlock {
    /// The Real outputs the metrics read, each once: (instance, `r_val` slot).
    signals: Vec<(usize, usize)>,
    /// Points in the block.
    len: usize,
    t: Box<[f64; BLOCK]>,
    /// Per signal, its values at the block's points.
    y: Vec<[f64; BLOCK]>,
}

impl MetricBlock {
    pub(super) fn new() -> MetricBlock {
        MetricBlock {
            signals: Vec::new(),
            len: 0,
            t: Box::new([0.0; BLOCK]),
            y: Vec::new(),
        }
    }

    /// The index of the signal at (instance, `r_val` slot), added if new. Before the first point.
    pub(super) fn signal(&mut self, inst: usize, idx: usize) -> usize {
        debug_assert!(self.y.is_empty(), "signals are added before the run");
        match self.signals.iter().position(|&s| s == (inst, idx)) {
            Some(s) => s,
            None => {
                self.signals.push((inst, idx));
                self.signals.len() - 1
            }
        }
    }

    /// Allocate the block, once every signal is known.
    pub(super) fn allocate(&mut self) {
        self.y = vec![[0.0; BLOCK]; self.signals.len()];
    }

    /// Keep the metrics' signals at time `t` from `outs`; a full block goes to `metrics`.
    #[inline]
    pub(super) fn record(&mut self, t: f64, outs: &[IoBuf], metrics: &mut [MetricTrace]) {
        if self.signals.is_empty() {
            return;
        }
        // (`% BLOCK`: no bounds check; `len` is below BLOCK here.)
        let j = self.len % BLOCK;
        self.t[j] = t;
        for (y, &(inst, idx)) in self.y.iter_mut().zip(&self.signals) {
            y[j] = outs[inst].r_val[idx];
        }
        self.len = j + 1;
        if self.len == BLOCK {
            self.flush(metrics);
        }
    }

    /// Hand the points kept so far to the accumulators (at the end of a run: before anything
    /// reads a metric).
    #[inline(never)]
    pub(super) fn flush(&mut self, metrics: &mut [MetricTrace]) {
        let n = self.len;
        if n == 0 {
            return;
        }
        let t = &self.t[..n];
        let y = |s: usize| &self.y[s][..n];
        for m in metrics {
            m.accumulator.push_block(t, y(m.signal));
            for b in &mut m.bounds {
                b.accumulator.push_block(t, y(b.signal));
            }
        }
        self.len = 0;
    }
}
